#include "io_thread.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>

#include "rhr/sdk/transport.hpp"

namespace rhr::plugins::tcp {

namespace {

// One step of a connection's flush or close, with its mutex held; false when nothing is
// left for the I/O thread to do.
bool advance(Conn& c, short revents) {
  if (c.state != Conn::State::Open) return false;  // lost links are driven by their caller
  // POLLIN too: a TLS write may wait for the socket to be readable.
  if (!c.out.empty() && (revents & (POLLOUT | POLLIN | POLLERR | POLLHUP))) {
    if (!c.flush_locked()) {
      c.lost_locked();
      return false;
    }
  }
  if (!c.local_closed) return !c.out.empty();
  if (Clock::now() > c.linger_deadline) return false;  // the peer never drained or closed
  if (!c.out.empty()) return true;
  if (!c.write_shut) {
    if (!c.tls_shutdown_locked()) return true;  // TLS: close_notify before the FIN
    ::shutdown(c.fd, SHUT_WR);
    c.write_shut = true;
  }
  if (!c.draining) {
    c.draining = true;
    return true;
  }
  if (revents & (POLLIN | POLLHUP | POLLERR)) {
    // Read and drop what the peer still sends, so that our close never resets the link
    // and takes our last messages with it.
    char scratch[16384];
    for (;;) {
      const ssize_t n = ::recv(c.fd, scratch, sizeof scratch, MSG_DONTWAIT);
      if (n > 0) continue;
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return true;
      return false;  // EOF or error: the peer has closed too
    }
  }
  return true;
}

// Advances one connection; false when the I/O thread is done with it.
bool service(Conn& c, short revents) {
  std::lock_guard<std::mutex> lock(c.mutex);
  const bool keep = advance(c, revents);
  c.registered = keep;
  return keep;
}

}  // namespace

IoThread::IoThread() {
  wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) throw sdk::TransportError("tcp: eventfd: " + errno_text(errno));
}

IoThread::~IoThread() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake();
  if (thread_.joinable()) thread_.join();
  ::close(wake_fd_);
}

void IoThread::watch(const std::shared_ptr<Conn>& c) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    conns_.push_back(c);
    if (!thread_.joinable()) thread_ = std::thread([this] { run(); });
  }
  wake();
}

void IoThread::wake() {
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof one);
}

void IoThread::run() {
  std::vector<std::shared_ptr<Conn>> conns;
  std::vector<pollfd> fds;
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stop_) return;
      for (auto& c : conns_) conns.push_back(std::move(c));
      conns_.clear();
    }
    fds.assign(1, pollfd{wake_fd_, POLLIN, 0});
    for (auto& c : conns) {
      std::lock_guard<std::mutex> lock(c->mutex);
      short ev = 0;
      if (!c->out.empty()) ev |= c->tls ? c->tls_link->write_wait : POLLOUT;
      if (c->local_closed && c->out.empty()) {
        ev |= c->tls && !c->tls_link->shutdown_sent ? POLLOUT : POLLIN;
      }
      fds.push_back(pollfd{c->fd, ev, 0});
    }
    const int timeout = conns.empty() ? 1000 : 100;  // linger deadlines are coarse
    const int n = ::poll(fds.data(), fds.size(), timeout);
    if (n < 0 && errno != EINTR) return;
    if (fds[0].revents & POLLIN) {
      std::uint64_t v;
      [[maybe_unused]] const ssize_t r = ::read(wake_fd_, &v, sizeof v);
    }
    std::vector<std::shared_ptr<Conn>> keep;
    for (std::size_t i = 0; i < conns.size(); ++i) {
      if (service(*conns[i], fds[i + 1].revents)) keep.push_back(std::move(conns[i]));
    }
    conns.swap(keep);
  }
}

}  // namespace rhr::plugins::tcp
