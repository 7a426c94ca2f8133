#include "listener.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <utility>
#include <vector>

#include <openssl/err.h>

#include "address.hpp"
#include "channel.hpp"
#include "connection.hpp"
#include "sockets.hpp"

namespace rhr::plugins::tcp {

namespace {

constexpr std::size_t kMaxPendingHandshakes = 256;  // per listener, beyond: left in backlog

std::string plaintext_hint(const std::string& why) {
  for (const char* r :
       {"wrong version number", "http request", "packet length too long", "record layer failure",
        "unexpected eof", "closed the connection", "unknown protocol"}) {
    if (why.find(r) != std::string::npos) return " (not a TLS client? both ends need tls)";
  }
  return "";
}

}  // namespace

// A TLS connection accepted, its handshake under way.
struct TcpListener::Handshake {
  Handshake(int socket_fd, SslPtr s, std::string peer_name, Clock::time_point end)
      : fd(socket_fd), ssl(std::move(s)), peer(std::move(peer_name)), deadline(end) {}
  Handshake(Handshake&& o) noexcept
      : fd(std::exchange(o.fd, -1)),
        ssl(std::move(o.ssl)),
        peer(std::move(o.peer)),
        deadline(o.deadline),
        wait(o.wait),
        ready(o.ready) {}
  Handshake& operator=(Handshake&& o) noexcept {
    if (this != &o) {
      ssl.reset();
      if (fd >= 0) ::close(fd);
      fd = std::exchange(o.fd, -1);
      ssl = std::move(o.ssl);
      peer = std::move(o.peer);
      deadline = o.deadline;
      wait = o.wait;
      ready = o.ready;
    }
    return *this;
  }
  ~Handshake() {
    ssl.reset();
    if (fd >= 0) ::close(fd);
  }
  int fd;
  SslPtr ssl;
  std::string peer;
  Clock::time_point deadline;
  short wait = POLLIN;
  bool ready = true;  // the socket polled ready since the last step
};

TcpListener::TcpListener(int fd, std::string address, Options opts, std::shared_ptr<IoThread> io,
                         SslCtxPtr tls_ctx)
    : fd_(fd),
      address_(std::move(address)),
      opts_(std::move(opts)),
      io_(std::move(io)),
      tls_ctx_(std::move(tls_ctx)) {
  if (tls_ctx_) handshaker_ = std::thread([this] { handshake_loop(); });
}

TcpListener::~TcpListener() {
  close();
  ::close(fd_);
}

std::unique_ptr<sdk::Channel> TcpListener::accept(std::chrono::milliseconds timeout) {
  if (tls_ctx_) return accept_tls(timeout);
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    if (closed_.load()) return nullptr;
    sockaddr_storage peer{};
    socklen_t len = sizeof peer;
    const int fd = ::accept4(fd_, reinterpret_cast<sockaddr*>(&peer), &len, SOCK_CLOEXEC);
    if (fd >= 0) {
      tune(fd, opts_);
      block_in_slices(fd);
      auto conn = std::make_shared<Conn>(fd, opts_, describe(reinterpret_cast<sockaddr*>(&peer)),
                                         std::string(), false);
      return std::make_unique<TcpChannel>(std::move(conn), io_);
    }
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR && errno != ECONNABORTED) {
      return nullptr;  // closed under us, or out of descriptors: try again later
    }
    const int wait = std::min(remaining_ms(deadline), static_cast<int>(kWakeSlice.count()));
    if (wait <= 0 && Clock::now() >= deadline) return nullptr;
    pollfd p{fd_, POLLIN, 0};
    ::poll(&p, 1, wait);
  }
}

std::string TcpListener::address() const { return address_; }

void TcpListener::close() {
  if (closed_.exchange(true)) return;
  ::shutdown(fd_, SHUT_RDWR);  // wakes an accept() waiting in another thread
  if (tls_ctx_) {
    ready_cv_.notify_all();
    // The handshake thread sees closed_ within kWakeSlice (the listening socket, shut
    // down, polls at once).
    if (handshaker_.joinable() && handshaker_.get_id() != std::this_thread::get_id()) {
      handshaker_.join();
    }
    // After the join, so that a handshake finishing meanwhile is not left open.
    std::lock_guard<std::mutex> lock(pending_mutex_);
    ready_.clear();  // accepted, never taken: closed (each says goodbye)
  }
}

// TLS: a thread of the listener's own accepts connections and runs their handshakes,
// many at once and none blocking, so that a handshake completes even while nobody waits
// in accept() (a client in the same thread as the accepting host, a host that polls
// accept between ticks). A failed handshake, or none within tls_handshake_ms, drops that
// connection (logged); the others go on. Finished ones wait for accept(), at most
// kMaxPendingHandshakes of them; beyond that, new connections wait in the backlog.
std::unique_ptr<sdk::Channel> TcpListener::accept_tls(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(pending_mutex_);
  ready_cv_.wait_for(lock, timeout, [this] { return !ready_.empty() || closed_.load(); });
  if (closed_.load() || ready_.empty()) return nullptr;
  std::unique_ptr<sdk::Channel> ch = std::move(ready_.front());
  ready_.pop_front();
  return ch;
}

void TcpListener::handshake_loop() {
  std::vector<Handshake> pending;
  std::vector<pollfd> fds;
  while (!closed_.load()) {
    std::size_t waiting;
    {
      std::lock_guard<std::mutex> lock(pending_mutex_);
      waiting = ready_.size();
    }
    bool take_new = pending.size() + waiting < kMaxPendingHandshakes;
    while (take_new && pending.size() + waiting < kMaxPendingHandshakes) {
      sockaddr_storage peer{};
      socklen_t len = sizeof peer;
      const int fd =
          ::accept4(fd_, reinterpret_cast<sockaddr*>(&peer), &len, SOCK_CLOEXEC | SOCK_NONBLOCK);
      if (fd < 0) {
        // None waiting; or out of descriptors: then try again in kWakeSlice.
        if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR && errno != ECONNABORTED) {
          take_new = false;
        }
        break;
      }
      tune(fd, opts_);
      const std::string name = describe(reinterpret_cast<sockaddr*>(&peer), true);
      ERR_clear_error();
      SslPtr ssl = new_session(*tls_ctx_, fd);
      if (!ssl) {
        warn(name + ": TLS: SSL_new: " + ssl_reasons() + "; connection dropped");
        ::close(fd);
        continue;
      }
      SSL_set_accept_state(ssl.get());
      pending.emplace_back(fd, std::move(ssl), name, Clock::now() + opts_.tls->handshake);
    }
    const auto now = Clock::now();
    auto soonest = now + kWakeSlice;
    for (std::size_t i = 0; i < pending.size();) {
      Handshake& h = pending[i];
      std::string why;
      const Step step = h.ready ? handshake_step(h.ssl.get(), &why) : Step::WantRead;
      if (h.ready && step != Step::Failed) {
        h.wait = step == Step::WantWrite ? POLLOUT : POLLIN;
        h.ready = false;
      }
      if (step == Step::Done) {
        if (opts_.log) opts_.log->debug("{}: TLS {}", h.peer, tls_summary(h.ssl.get()));
        auto conn =
            std::make_shared<Conn>(h.fd, opts_, h.peer, std::string(), false, std::move(h.ssl));
        conn->tls_link->ctx = tls_ctx_;  // its BIO method lives there
        h.fd = -1;                       // the connection owns the socket now
        pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(i));
        {
          std::lock_guard<std::mutex> lock(pending_mutex_);
          ready_.push_back(std::make_unique<TcpChannel>(std::move(conn), io_));
        }
        ready_cv_.notify_one();
        continue;
      }
      if (step == Step::Failed || now >= h.deadline) {
        if (step == Step::Failed) {
          warn(h.peer + ": TLS handshake failed: " + why + plaintext_hint(why) +
               "; connection dropped");
        } else {
          warn(h.peer + ": no TLS handshake within " +
               std::to_string(opts_.tls->handshake.count()) +
               " ms (tls_handshake_ms); connection dropped");
        }
        pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(i));
        continue;
      }
      soonest = std::min(soonest, h.deadline);
      ++i;
    }
    fds.assign(1, pollfd{fd_, static_cast<short>(take_new ? POLLIN : 0), 0});
    for (const Handshake& h : pending) fds.push_back(pollfd{h.fd, h.wait, 0});
    const int wait = std::max(1, remaining_ms(soonest) + 1);
    if (::poll(fds.data(), fds.size(), wait) <= 0) continue;
    for (std::size_t k = 1; k < fds.size(); ++k) {
      if (fds[k].revents) pending[k - 1].ready = true;
    }
  }
}

void TcpListener::warn(const std::string& what) {
  if (opts_.log) opts_.log->warn("{}", what);
}

}  // namespace rhr::plugins::tcp
