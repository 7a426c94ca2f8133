#include "channel.hpp"

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <stdexcept>
#include <thread>
#include <utility>

#include "sockets.hpp"
#include "tls.hpp"

namespace rhr::plugins::tcp {

using namespace std::chrono_literals;

namespace {

// A zero-timeout receive this soon after a recv that emptied the kernel's queue takes that
// recv's word for it instead of asking again (a host draining a channel after a poll).
constexpr auto kFreshDrain = std::chrono::microseconds(20);

}  // namespace

TcpChannel::TcpChannel(std::shared_ptr<Conn> conn, std::shared_ptr<IoThread> io)
    : c_(std::move(conn)), io_(std::move(io)) {}

TcpChannel::~TcpChannel() { close(); }

sdk::SendStatus TcpChannel::send(const std::string& message) {
  return send_frames(&message, 1).status;
}

sdk::BatchSent TcpChannel::send_batch(const std::vector<std::string>& messages) {
  return send_frames(messages.data(), messages.size());
}

sdk::Received TcpChannel::receive(std::chrono::milliseconds timeout) {
  const auto start = Clock::now();
  const auto deadline = start + timeout;
  sdk::Received r;
  bool found_empty = false;  // a recv found nothing since the last poll
  for (;;) {
    if (c_->take_message(&r.message)) {
      r.status = sdk::Received::Message;
      return r;
    }
    Conn::State state;
    int fd;
    {
      std::lock_guard<std::mutex> lock(c_->mutex);
      if (c_->in_reset) {
        c_->in_reset = false;
        c_->in_pos = c_->in_end = 0;
        c_->discarding_line = false;
        c_->read_filled = c_->tls;  // a new handshake may have read ahead (see Conn::Conn)
      }
      if (c_->local_closed || c_->peer_closed || c_->state == Conn::State::Closed) {
        r.status = sdk::Received::Closed;
        return r;
      }
      state = c_->state;
      fd = c_->fd;
    }
    if (state == Conn::State::Lost) {
      if (!drive_reconnect(std::chrono::milliseconds(remaining_ms(deadline)))) {
        r.status = sdk::Received::Timeout;
        if (Clock::now() >= deadline) return r;
      }
      continue;
    }
    // Read first when waiting is not wanted or more is likely there (a pipelining peer):
    // one recv instead of a poll and a recv. Otherwise poll, then read all there is.
    const int wait = std::min(remaining_ms(deadline), static_cast<int>(kWakeSlice.count()));
    if (timeout.count() == 0 && start - c_->drained_at < kFreshDrain) {
      c_->drained_at = {};  // once: the next poll asks the kernel
      r.status = sdk::Received::Timeout;
      return r;
    }
    if ((wait == 0 || c_->read_filled) && !found_empty) {
      if (!c_->read_some(fd)) found_empty = true;  // nothing there, or EOF (the state says)
      continue;
    }
    if (wait == 0) {
      r.status = sdk::Received::Timeout;
      return r;
    }
    found_empty = false;
    if (wait == static_cast<int>(kWakeSlice.count()) && !c_->tls) {
      c_->read_some(fd, true);  // waits up to kWakeSlice in recv; then the loop looks again
      continue;
    }
    pollfd p{fd, c_->read_wait, 0};
    const int n = ::poll(&p, 1, wait);
    if (n < 0 && errno != EINTR) {
      r.status = sdk::Received::Closed;
      return r;
    }
    if (n > 0) {
      c_->read_some(fd);
      continue;
    }
    if (Clock::now() >= deadline) {
      r.status = sdk::Received::Timeout;
      return r;
    }
  }
}

void TcpChannel::close() {
  std::unique_lock<std::mutex> lock(c_->mutex);
  if (c_->local_closed) return;
  c_->local_closed = true;
  if (c_->state != Conn::State::Open) {
    c_->state = Conn::State::Closed;
    return;
  }
  if (c_->opts.framing == Framing::Length && !c_->peer_closed) {
    c_->out.emplace_back(4, static_cast<char>(0xFF));  // the goodbye frame
    c_->out_bytes += 4;
  }
  if (!c_->flush_locked()) c_->lost_locked();  // the goodbye goes out at once if it can
  c_->linger_deadline = Clock::now() + c_->opts.linger;
  // The I/O thread finishes the close: the rest of the output, our FIN, the peer's.
  const bool hand_over = !c_->registered;
  c_->registered = true;
  lock.unlock();
  if (hand_over) io_->watch(c_);
}

bool TcpChannel::is_open() const {
  std::lock_guard<std::mutex> lock(c_->mutex);
  if (!c_->open_for_send()) return false;
  if (c_->state == Conn::State::Lost) return true;
  pollfd p{c_->fd, POLLRDHUP, 0};
  const bool hung_up = ::poll(&p, 1, 0) == 1 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR));
  // A client that reconnects is still open after a drop.
  return !hung_up || (c_->is_client && c_->opts.reconnect.count() > 0);
}

std::string TcpChannel::peer() const { return c_->peer; }

int TcpChannel::wait_handle() const {
  std::lock_guard<std::mutex> lock(c_->mutex);
  return c_->state == Conn::State::Open && !c_->local_closed ? c_->fd : -1;
}

// Sends `count` messages from `msgs`: straight to the kernel, as many as it takes in one
// sendmsg per kMaxIov / 2 of them, the rest queued for the I/O thread (bounded).
sdk::BatchSent TcpChannel::send_frames(const std::string* msgs, std::size_t count) {
  const Options& o = c_->opts;
  for (std::size_t k = 0; k < count; ++k) {
    if (o.framing == Framing::Line && msgs[k].find('\n') != std::string::npos) {
      throw std::invalid_argument("tcp (line framing): a message cannot hold a line break");
    }
    if (msgs[k].size() > o.max_message) {
      throw std::invalid_argument("tcp: message of " + std::to_string(msgs[k].size()) +
                                  " bytes exceeds max_message_bytes");
    }
  }
  sdk::BatchSent r;
  std::unique_lock<std::mutex> lock(c_->mutex);
  if (!c_->open_for_send()) {
    r.status = sdk::SendStatus::Closed;
    return r;
  }
  if (c_->state == Conn::State::Lost) {
    lock.unlock();
    drive_reconnect(0ms);
    lock.lock();
    if (!c_->open_for_send()) {
      r.status = sdk::SendStatus::Closed;
      return r;
    }
  }
  if (count == 0) return r;
  const std::size_t extra = o.framing == Framing::Length ? 4 : 1;
  if (c_->tls) return send_tls(msgs, count, extra, std::move(lock));
  std::size_t next = 0;     // the first message not wholly written
  std::size_t written = 0;  // bytes of its frame the kernel took
  if (c_->out.empty() && c_->state == Conn::State::Open) {
    if (!c_->write_direct(msgs, count, &next, &written)) {
      c_->lost_locked();
      if (c_->state == Conn::State::Closed) {
        r.sent = next;
        r.status = sdk::SendStatus::Closed;
        return r;
      }
      written = 0;  // reconnecting: the cut frame goes again whole
    }
    if (next == count) {
      r.sent = count;
      return r;
    }
  }
  // Queue the rest: whole frames only, so that a reconnect can send a cut one again from
  // its start; the kernel already took `written` bytes of the first (the queue's head).
  for (std::size_t k = next; k < count; ++k) {
    const std::size_t total = msgs[k].size() + extra;
    const bool head_cut = k == next && written > 0;
    if (!head_cut && !c_->out.empty() && c_->out_bytes + total > o.send_queue) {
      r.sent = k;
      r.status = sdk::SendStatus::Full;  // bounded: the peer does not read fast enough
      break;
    }
    if (c_->out.empty()) c_->out_offset = k == next ? written : 0;
    c_->out_bytes += total;
    c_->out.push_back(c_->frame_of(msgs[k]));
    r.sent = k + 1;
  }
  const bool hand_over = r.sent > next && !c_->registered && c_->state == Conn::State::Open;
  if (hand_over) c_->registered = true;
  lock.unlock();
  if (hand_over) io_->watch(c_);
  return r;
}

// TLS: every frame is copied into the queue (TLS copies what it encrypts anyway) and
// handed to TLS at once, as far as the socket takes it; the queue's bound applies to what

sdk::BatchSent TcpChannel::send_tls(const std::string* msgs, std::size_t count, std::size_t extra,
                                    std::unique_lock<std::mutex> lock) {
  Conn& c = *c_;
  sdk::BatchSent r;
  bool broken = false;
  std::size_t k = 0;
  for (; k < count; ++k) {
    const std::size_t total = msgs[k].size() + extra;
    if (!c.out.empty() && c.out_bytes + total > c.opts.send_queue) {
      if (c.state == Conn::State::Open && !c.flush_locked()) {
        broken = true;
        break;
      }
      if (!c.out.empty() && c.out_bytes + total > c.opts.send_queue) {
        r.status = sdk::SendStatus::Full;  // bounded: the peer does not read fast enough
        break;
      }
    }
    c.out_bytes += total;
    c.out.push_back(c.frame_of(msgs[k]));
  }
  r.sent = k;
  if (!broken && c.state == Conn::State::Open && !c.flush_locked()) broken = true;
  if (broken) {
    c.lost_locked();
    if (c.state == Conn::State::Closed) {
      r.sent = k - std::min(k, c.out.size());  // those wholly handed to TLS
      r.status = sdk::SendStatus::Closed;
      return r;
    }
  }
  const bool hand_over = !c.out.empty() && !c.registered && c.state == Conn::State::Open;
  if (hand_over) c.registered = true;
  lock.unlock();
  if (hand_over) io_->watch(c_);
  return r;
}

// One step of reconnecting a lost client link, waiting at most `budget`. True once the
// link is open again (or closed for good).
bool TcpChannel::drive_reconnect(std::chrono::milliseconds budget) {
  std::unique_lock<std::mutex> lock(c_->mutex);
  if (c_->state != Conn::State::Lost) return true;
  const auto now = Clock::now();
  if (now - c_->lost_at > c_->opts.reconnect) {
    c_->state = Conn::State::Closed;
    c_->peer_closed = true;
    return true;
  }
  if (now < c_->next_attempt) {
    lock.unlock();
    std::this_thread::sleep_for(std::min(
        budget, std::chrono::duration_cast<std::chrono::milliseconds>(c_->next_attempt - now)));
    return false;
  }
  const std::string target = c_->target;
  const Options& opts = c_->opts;  // const: safe to read without the lock
  const bool tls = c_->tls;
  const SslCtxPtr tls_ctx = tls ? c_->tls_link->ctx : nullptr;
  const std::string tls_name = tls ? c_->tls_link->name : std::string();
  const TlsOptions& tls_opts = *opts.tls;
  lock.unlock();
  std::pair<int, std::string> fresh{-1, ""};
  SslPtr session;
  try {
    fresh = connect_socket(target, opts, Clock::now() + std::min(budget, 200ms), tls);
    if (tls) {
      // A new handshake: blocks this call for at most tls_handshake_ms.
      try {
        session = client_handshake(fresh.first, *tls_ctx, tls_opts, tls_name, fresh.second,
                                   Clock::now() + tls_opts.handshake, tls_opts.handshake);
      } catch (const sdk::TransportError& e) {
        ::close(fresh.first);
        if (opts.log) opts.log->warn("reconnecting: {}", e.what());
        throw;
      }
    }
  } catch (const sdk::TransportError&) {
    lock.lock();
    c_->next_attempt = Clock::now() + c_->backoff;
    c_->backoff = std::min<std::chrono::milliseconds>(c_->backoff * 2, 1000ms);
    return false;
  }
  lock.lock();
  if (c_->local_closed) {
    session.reset();
    ::close(fresh.first);
    return true;
  }
  ::close(c_->fd);
  c_->fd = fresh.first;
  if (tls) {
    Conn::TlsLink& t = *c_->tls_link;
    t.ssl = std::move(session);
    t.stage.clear();
    t.stage_off = 0;
    t.write_wait = POLLOUT;
    t.shutdown_sent = false;
    c_->read_wait = POLLIN;
  }
  c_->state = Conn::State::Open;
  c_->write_shut = false;
  const bool flush = !c_->out.empty() && !c_->registered;
  if (flush) c_->registered = true;
  lock.unlock();
  if (flush) io_->watch(c_);
  return true;
}

std::shared_ptr<Conn> c_;

}  // namespace rhr::plugins::tcp
