// The tcp transport: links between processes over POSIX sockets. See README.md for the
// wire format, the parameters and the close and reconnect semantics.
//
// Threads: the caller's thread does the fast path itself — send() writes straight to the
// socket when nothing is queued, receive() polls and reads the socket — so a round trip
// costs what a blocking echo does. One background thread per transport instance takes over
// only what must go on without the caller: flushing queued output when the kernel buffer
// was full, and the orderly close (goodbye, FIN, draining the peer until it closes too).
#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "rhr/sdk/plugin.hpp"
#include "rhr/sdk/transport.hpp"

namespace rhr::plugins {

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr std::uint32_t kGoodbye = 0xFFFFFFFFu;  // length-mode frame header: orderly close
constexpr std::size_t kReadChunk = 64 * 1024;    // the inbound buffer's size and growth step
constexpr std::size_t kMaxIov = 1024;            // iovecs per sendmsg (Linux's IOV_MAX)
constexpr auto kWakeSlice = 50ms;  // a blocked wait re-checks close() at least this often
// A zero-timeout receive this soon after a recv that emptied the kernel's queue takes that
// recv's word for it instead of asking again (a host draining a channel after a poll).
constexpr auto kFreshDrain = std::chrono::microseconds(20);

enum class Framing { Length, Line };

struct Options {
  std::shared_ptr<spdlog::logger> log;  // the transport's own logger
  Framing framing = Framing::Length;
  std::size_t max_message = 16u << 20;
  std::size_t send_queue = 4u << 20;
  bool nodelay = true;
  std::chrono::milliseconds reconnect{0};
  std::chrono::milliseconds linger{5000};
  int backlog = 4096;
  int keepalive_s = 10;  // 0: no keepalive
};

std::string errno_text(int e) { return std::strerror(e); }

int remaining_ms(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return static_cast<int>(std::max<std::int64_t>(0, left.count()));
}

// "tcp:HOST:PORT", "tcp://HOST:PORT" or "HOST:PORT"; HOST may be [v6].
struct Address {
  std::string host;
  std::string port;
};

Address parse_address(const std::string& given) {
  std::string a = given;
  for (const char* prefix : {"tcp://", "tcp:"}) {
    if (a.rfind(prefix, 0) == 0) {
      a = a.substr(std::strlen(prefix));
      break;
    }
  }
  const auto colon = a.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == a.size()) {
    throw sdk::TransportError("tcp address '" + given + "' is not tcp:HOST:PORT");
  }
  Address out{a.substr(0, colon), a.substr(colon + 1)};
  if (out.host.size() > 2 && out.host.front() == '[' && out.host.back() == ']') {
    out.host = out.host.substr(1, out.host.size() - 2);
  }
  for (char c : out.port) {
    if (c < '0' || c > '9') throw sdk::TransportError("tcp address '" + given + "': bad port");
  }
  if (out.port.size() > 5 || std::stoi(out.port) > 65535) {
    throw sdk::TransportError("tcp address '" + given + "': port out of range");
  }
  return out;
}

std::vector<sockaddr_storage> resolve(const Address& a, bool passive, const std::string& given,
                                      std::vector<socklen_t>* lengths) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = passive ? AI_PASSIVE : 0;
  addrinfo* res = nullptr;
  const bool any = a.host == "*" || a.host.empty();
  const int rc = getaddrinfo(any ? nullptr : a.host.c_str(), a.port.c_str(), &hints, &res);
  if (rc != 0) {
    throw sdk::TransportError("tcp address '" + given + "': " + gai_strerror(rc));
  }
  std::vector<sockaddr_storage> out;
  for (addrinfo* p = res; p; p = p->ai_next) {
    sockaddr_storage s{};
    std::memcpy(&s, p->ai_addr, p->ai_addrlen);
    out.push_back(s);
    lengths->push_back(p->ai_addrlen);
  }
  freeaddrinfo(res);
  return out;
}

std::string describe(const sockaddr* sa) {
  char host[INET6_ADDRSTRLEN] = "?";
  int port = 0;
  if (sa->sa_family == AF_INET) {
    const auto* in = reinterpret_cast<const sockaddr_in*>(sa);
    inet_ntop(AF_INET, &in->sin_addr, host, sizeof host);
    port = ntohs(in->sin_port);
    return "tcp:" + std::string(host) + ":" + std::to_string(port);
  }
  if (sa->sa_family == AF_INET6) {
    const auto* in6 = reinterpret_cast<const sockaddr_in6*>(sa);
    inet_ntop(AF_INET6, &in6->sin6_addr, host, sizeof host);
    port = ntohs(in6->sin6_port);
    return "tcp:[" + std::string(host) + "]:" + std::to_string(port);
  }
  return "tcp:?";
}

void tune(int fd, const Options& o) {
  const int one = 1;
  if (o.nodelay) setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  if (o.keepalive_s > 0) {
    // A half-open link (a cut cable, a peer host that vanished) is found within about
    // keepalive_s: an idle link is probed after keepalive_s / 2, then every keepalive_s / 6,
    // three times; a link whose sent data stays unacknowledged for keepalive_s is dropped.
    const int idle = std::max(1, o.keepalive_s / 2);
    const int interval = std::max(1, o.keepalive_s / 6);
    const int count = 3;
    const unsigned user_timeout = static_cast<unsigned>(o.keepalive_s) * 1000u;
    setsockopt(fd, SOL_SOCKET, SO_KEEPALIVE, &one, sizeof one);
    setsockopt(fd, IPPROTO_TCP, TCP_KEEPIDLE, &idle, sizeof idle);
    setsockopt(fd, IPPROTO_TCP, TCP_KEEPINTVL, &interval, sizeof interval);
    setsockopt(fd, IPPROTO_TCP, TCP_KEEPCNT, &count, sizeof count);
    setsockopt(fd, IPPROTO_TCP, TCP_USER_TIMEOUT, &user_timeout, sizeof user_timeout);
  }
}

// A link's socket blocks in recv for at most kWakeSlice, so a receive that waits long can
// wait in recv itself (one system call for the wait and the read) and still sees a close()
// from another thread within kWakeSlice; every other call on it passes MSG_DONTWAIT.
void block_in_slices(int fd) {
  const int flags = fcntl(fd, F_GETFL);
  if (flags >= 0 && (flags & O_NONBLOCK)) fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  timeval tv{};
  tv.tv_usec = static_cast<suseconds_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(kWakeSlice).count());
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
}

// ---- one connection --------------------------------------------------------------------

// The state both the caller's thread and the I/O thread touch, behind `mutex`. The socket
// is closed only when the last owner lets go, so neither thread ever sees its number
// reused.
struct Conn {
  Conn(int socket_fd, Options o, std::string peer_name, std::string address, bool client)
      : fd(socket_fd),
        opts(std::move(o)),
        peer(std::move(peer_name)),
        target(std::move(address)),
        is_client(client) {}
  ~Conn() {
    if (fd >= 0) ::close(fd);
    if (connecting_fd >= 0) ::close(connecting_fd);
  }

  enum class State { Open, Lost, Closed };

  std::mutex mutex;
  int fd;
  const Options opts;
  const std::string peer;
  const std::string target;  // what a client reconnects to
  const bool is_client;

  State state = State::Open;
  bool local_closed = false;  // close() was called
  bool peer_closed = false;   // goodbye or EOF seen: no more input
  bool write_shut = false;    // our FIN is out
  bool draining = false;      // after our FIN: reading until the peer's EOF
  Clock::time_point linger_deadline{};

  // Outbound: whole frames; the first one may be partly written.
  std::deque<std::string> out;
  std::size_t out_offset = 0;
  std::size_t out_bytes = 0;
  bool registered = false;  // on the I/O thread's list

  // Reconnect (client side, after a loss without goodbye).
  Clock::time_point lost_at{};
  Clock::time_point next_attempt{};
  int connecting_fd = -1;
  std::chrono::milliseconds backoff{50};

  // Inbound, touched by the caller's thread only: bytes [in_pos, in_end) of in_buf are
  // read and not yet handed on. Allocated at the first read.
  std::unique_ptr<char[]> in_buf;
  std::size_t in_cap = 0;
  std::size_t in_pos = 0;
  std::size_t in_end = 0;
  bool read_filled = false;        // the last recv filled the buffer: more is likely waiting
  Clock::time_point drained_at{};  // the last recv took all the kernel had, at this time
  bool discarding_line = false;
  bool in_reset = false;  // set under `mutex` on a loss: the caller drops what it holds

  bool open_for_send() const { return !local_closed && !peer_closed && state != State::Closed; }

  // Writes queued frames until done or the kernel is full. False on a broken link.
  bool flush_locked() {
    while (!out.empty() && state == State::Open) {
      const std::string& f = out.front();
      const ssize_t n =
          ::send(fd, f.data() + out_offset, f.size() - out_offset, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK) return true;
        if (errno == EINTR) continue;
        return false;
      }
      out_offset += static_cast<std::size_t>(n);
      if (out_offset == f.size()) {
        out_bytes -= f.size();
        out.pop_front();
        out_offset = 0;
      }
    }
    return true;
  }

  // The link broke without the peer's goodbye.
  void lost_locked() {
    if (state != State::Open) return;
    if (is_client && opts.reconnect.count() > 0 && !local_closed) {
      state = State::Lost;
      lost_at = Clock::now();
      next_attempt = lost_at;
      backoff = 50ms;
      out_offset = 0;   // a frame cut by the break goes again whole
      in_reset = true;  // a partly received message is dropped (by the caller's thread)
    } else {
      state = State::Closed;
      peer_closed = true;
    }
  }
};

// ---- the I/O thread --------------------------------------------------------------------

class IoThread {
 public:
  IoThread() {
    wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (wake_fd_ < 0) throw sdk::TransportError("tcp: eventfd: " + errno_text(errno));
  }
  ~IoThread() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake();
    if (thread_.joinable()) thread_.join();
    ::close(wake_fd_);
  }
  IoThread(const IoThread&) = delete;
  IoThread& operator=(const IoThread&) = delete;

  // Takes over a connection that has output to flush or a close to finish.
  void watch(const std::shared_ptr<Conn>& c) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      conns_.push_back(c);
      if (!thread_.joinable()) thread_ = std::thread([this] { run(); });
    }
    wake();
  }

 private:
  void wake() {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof one);
  }

  // Advances one connection; false when the I/O thread is done with it.
  static bool service(Conn& c, short revents) {
    std::lock_guard<std::mutex> lock(c.mutex);
    const bool keep = advance(c, revents);
    c.registered = keep;
    return keep;
  }

  static bool advance(Conn& c, short revents) {
    if (c.state != Conn::State::Open) return false;  // lost links are driven by their caller
    if (!c.out.empty() && (revents & (POLLOUT | POLLERR | POLLHUP))) {
      if (!c.flush_locked()) {
        c.lost_locked();
        return false;
      }
    }
    if (!c.local_closed) return !c.out.empty();
    if (Clock::now() > c.linger_deadline) return false;  // the peer never drained or closed
    if (!c.out.empty()) return true;
    if (!c.write_shut) {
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

  void run() {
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
        if (!c->out.empty()) ev |= POLLOUT;
        if (c->local_closed && c->out.empty()) ev |= POLLIN;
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

  int wake_fd_ = -1;
  std::mutex mutex_;
  bool stop_ = false;
  std::vector<std::shared_ptr<Conn>> conns_;  // handed over, not yet picked up
  std::thread thread_;
};

// ---- sockets ---------------------------------------------------------------------------

// Connects within the deadline, retrying while nobody listens yet. Returns the socket and
// the peer's description; throws TransportError when the deadline passes.
std::pair<int, std::string> connect_socket(const std::string& given, const Options& opts,
                                           Clock::time_point deadline) {
  const Address a = parse_address(given);
  std::vector<socklen_t> lengths;
  const auto addrs = resolve(a, false, given, &lengths);
  std::string last = "no address";
  do {
    for (std::size_t i = 0; i < addrs.size(); ++i) {
      const auto* sa = reinterpret_cast<const sockaddr*>(&addrs[i]);
      const int fd = ::socket(sa->sa_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
      if (fd < 0) {
        last = "socket: " + errno_text(errno);
        continue;
      }
      tune(fd, opts);
      int rc = ::connect(fd, sa, lengths[i]);
      if (rc < 0 && errno == EINPROGRESS) {
        pollfd p{fd, POLLOUT, 0};
        const int ready = ::poll(&p, 1, std::max(1, remaining_ms(deadline)));
        int err = ready == 0 ? ETIMEDOUT : errno;
        if (ready == 1) {
          socklen_t len = sizeof err;
          getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
        }
        rc = ready == 1 && err == 0 ? 0 : -1;
        errno = err;
      }
      if (rc == 0) {
        block_in_slices(fd);
        return {fd, describe(sa)};
      }
      last = errno_text(errno);
      ::close(fd);
    }
    if (Clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::min<std::chrono::milliseconds>(
        20ms, std::chrono::milliseconds(remaining_ms(deadline) + 1)));
  } while (Clock::now() < deadline);
  throw sdk::TransportError("cannot connect to tcp address '" + given + "': " + last);
}

class TcpChannel : public sdk::Channel {
 public:
  TcpChannel(std::shared_ptr<Conn> conn, std::shared_ptr<IoThread> io)
      : c_(std::move(conn)), io_(std::move(io)) {}
  ~TcpChannel() override { close(); }

  sdk::SendStatus send(const std::string& message) override {
    return send_frames(&message, 1).status;
  }

  sdk::BatchSent send_batch(const std::vector<std::string>& messages) override {
    return send_frames(messages.data(), messages.size());
  }

  sdk::Received receive(std::chrono::milliseconds timeout) override {
    const auto start = Clock::now();
    const auto deadline = start + timeout;
    sdk::Received r;
    bool found_empty = false;  // a recv found nothing since the last poll
    for (;;) {
      if (take_message(&r.message)) {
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
          c_->read_filled = false;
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
        if (!read_some(fd)) found_empty = true;  // nothing there, or EOF (the state says)
        continue;
      }
      if (wait == 0) {
        r.status = sdk::Received::Timeout;
        return r;
      }
      found_empty = false;
      if (wait == static_cast<int>(kWakeSlice.count())) {
        read_some(fd, true);  // waits up to kWakeSlice in recv; then the loop looks again
        continue;
      }
      pollfd p{fd, POLLIN, 0};
      const int n = ::poll(&p, 1, wait);
      if (n < 0 && errno != EINTR) {
        r.status = sdk::Received::Closed;
        return r;
      }
      if (n > 0) {
        read_some(fd);
        continue;
      }
      if (Clock::now() >= deadline) {
        r.status = sdk::Received::Timeout;
        return r;
      }
    }
  }

  void close() override {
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

  bool is_open() const override {
    std::lock_guard<std::mutex> lock(c_->mutex);
    if (!c_->open_for_send()) return false;
    if (c_->state == Conn::State::Lost) return true;
    pollfd p{c_->fd, POLLRDHUP, 0};
    const bool hung_up = ::poll(&p, 1, 0) == 1 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR));
    // A client that reconnects is still open after a drop.
    return !hung_up || (c_->is_client && c_->opts.reconnect.count() > 0);
  }

  std::string peer() const override { return c_->peer; }

  int wait_handle() const override {
    std::lock_guard<std::mutex> lock(c_->mutex);
    return c_->state == Conn::State::Open && !c_->local_closed ? c_->fd : -1;
  }

 private:
  // Cuts one message off the inbound buffer, if a whole one is there.
  bool take_message(std::string* message) {
    Conn& c = *c_;
    const Options& o = c.opts;
    const std::size_t avail = c.in_end - c.in_pos;
    const char* at = c.in_buf.get() + c.in_pos;
    if (o.framing == Framing::Length) {
      if (avail < 4) return false;
      const auto* h = reinterpret_cast<const unsigned char*>(at);
      const std::uint32_t n = (std::uint32_t{h[0]} << 24) | (std::uint32_t{h[1]} << 16) |
                              (std::uint32_t{h[2]} << 8) | std::uint32_t{h[3]};
      if (n == kGoodbye || n > o.max_message) {
        if (n != kGoodbye) {
          log_protocol_error("frame of " + std::to_string(n) + " bytes exceeds max_message_bytes");
        }
        peer_gone();
        return false;
      }
      if (avail < 4 + std::size_t{n}) return false;
      message->assign(at + 4, n);
      c.in_pos += 4 + n;
    } else {
      if (avail == 0) return false;
      const auto* nl = static_cast<const char*>(std::memchr(at, '\n', avail));
      if (!nl) {
        if (avail <= o.max_message) return false;
        // An over-long line: hand on its first max+1 bytes (so the reader sees that it is
        // too long) and drop the rest up to the next line break.
        message->assign(at, o.max_message + 1);
        c.in_pos = c.in_end = 0;
        c.discarding_line = true;
        return true;
      }
      const auto len = static_cast<std::size_t>(nl - at);
      message->assign(at, std::min(len, o.max_message + 1));
      c.in_pos += len + 1;
    }
    if (c.in_pos == c.in_end) c.in_pos = c.in_end = 0;
    return true;
  }

  // One recv of everything the kernel holds (up to the buffer's free space); `wait`: for up
  // to kWakeSlice when nothing is there. True when bytes came; false when none were there,
  // or on EOF or error (the state says which).
  bool read_some(int fd, bool wait = false) {
    Conn& c = *c_;
    if (c.discarding_line) c.in_pos = c.in_end = 0;  // nothing before the next LF is kept
    if (c.in_pos > 0 && (c.in_pos == c.in_end || c.in_cap - c.in_end < kReadChunk / 4)) {
      std::memmove(c.in_buf.get(), c.in_buf.get() + c.in_pos, c.in_end - c.in_pos);
      c.in_end -= c.in_pos;
      c.in_pos = 0;
    }
    if (c.in_cap - c.in_end < kReadChunk / 4) {
      // Grows only while a message larger than the buffer is coming in.
      const std::size_t cap = std::max(kReadChunk, std::max(c.in_cap * 2, c.in_end + kReadChunk));
      std::unique_ptr<char[]> bigger(new char[cap]);
      if (c.in_end > 0) std::memcpy(bigger.get(), c.in_buf.get(), c.in_end);
      c.in_buf = std::move(bigger);
      c.in_cap = cap;
    }
    const std::size_t room = c.in_cap - c.in_end;
    const ssize_t n = ::recv(fd, c.in_buf.get() + c.in_end, room, wait ? 0 : MSG_DONTWAIT);
    c.read_filled = n > 0 && static_cast<std::size_t>(n) == room;
    c.drained_at = n > 0 && !c.read_filled ? Clock::now() : Clock::time_point{};
    if (n > 0) {
      const std::size_t old = c.in_end;
      c.in_end += static_cast<std::size_t>(n);
      if (c.discarding_line) {
        const auto* nl =
            static_cast<const char*>(std::memchr(c.in_buf.get() + old, '\n', c.in_end - old));
        if (!nl) {
          c.in_pos = c.in_end = 0;
        } else {
          c.in_pos = static_cast<std::size_t>(nl - c.in_buf.get()) + 1;
          c.discarding_line = false;
          if (c.in_pos == c.in_end) c.in_pos = c.in_end = 0;
        }
      }
      return true;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return false;
    // EOF or error. In line framing, and for a peer that said goodbye, EOF is the orderly
    // end; in length framing without a goodbye the link was lost.
    std::lock_guard<std::mutex> lock(c.mutex);
    if (n == 0 && c.opts.framing == Framing::Line) {
      c.peer_closed = true;
      return false;
    }
    c.lost_locked();
    return false;
  }

  // Sends `count` messages from `msgs`: straight to the kernel, as many as it takes in one
  // sendmsg per kMaxIov / 2 of them, the rest queued for the I/O thread (bounded).
  sdk::BatchSent send_frames(const std::string* msgs, std::size_t count) {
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
    std::size_t next = 0;     // the first message not wholly written
    std::size_t written = 0;  // bytes of its frame the kernel took
    if (c_->out.empty() && c_->state == Conn::State::Open) {
      if (!write_direct(msgs, count, &next, &written)) {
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
      c_->out.push_back(frame_of(msgs[k]));
      r.sent = k + 1;
    }
    const bool hand_over = r.sent > next && !c_->registered && c_->state == Conn::State::Open;
    if (hand_over) c_->registered = true;
    lock.unlock();
    if (hand_over) io_->watch(c_);
    return r;
  }

  std::string frame_of(const std::string& message) const {
    std::string frame;
    if (c_->opts.framing == Framing::Length) {
      frame.reserve(message.size() + 4);
      const auto n = static_cast<std::uint32_t>(message.size());
      frame.push_back(static_cast<char>(n >> 24));
      frame.push_back(static_cast<char>(n >> 16));
      frame.push_back(static_cast<char>(n >> 8));
      frame.push_back(static_cast<char>(n));
      frame.append(message);
    } else {
      frame.reserve(message.size() + 1);
      frame.append(message);
      frame.push_back('\n');
    }
    return frame;
  }

  // Writes frames of msgs[0, count) to the socket until done or the kernel is full, with
  // `c_->mutex` held and nothing queued. On return msgs[0, *next) are wholly written and
  // *written bytes of the next one's frame. False on a broken link.
  bool write_direct(const std::string* msgs, std::size_t count, std::size_t* next,
                    std::size_t* written) {
    const bool length = c_->opts.framing == Framing::Length;
    static const char kNewline = '\n';
    std::size_t i = 0, off = 0;
    iovec iov[kMaxIov];
    char headers[kMaxIov / 2][4];
    while (i < count) {
      std::size_t n_iov = 0, bytes = 0;
      for (std::size_t k = i; k < count && n_iov + 2 <= kMaxIov; ++k) {
        const std::string& m = msgs[k];
        const std::size_t skip = k == i ? off : 0;  // already written of this frame
        char* payload = const_cast<char*>(m.data());
        if (length) {
          char* h = headers[n_iov / 2];
          const auto n = static_cast<std::uint32_t>(m.size());
          h[0] = static_cast<char>(n >> 24);
          h[1] = static_cast<char>(n >> 16);
          h[2] = static_cast<char>(n >> 8);
          h[3] = static_cast<char>(n);
          const std::size_t hs = std::min<std::size_t>(skip, 4);
          iov[n_iov++] = {h + hs, 4 - hs};
          const std::size_t ps = skip - hs;
          iov[n_iov++] = {payload + ps, m.size() - ps};
        } else {
          const std::size_t ps = std::min(skip, m.size());
          iov[n_iov++] = {payload + ps, m.size() - ps};
          iov[n_iov++] = {const_cast<char*>(&kNewline), skip > m.size() ? 0u : 1u};
        }
        bytes += m.size() + (length ? 4 : 1) - skip;
      }
      msghdr mh{};
      mh.msg_iov = iov;
      mh.msg_iovlen = n_iov;
      const ssize_t w = ::sendmsg(c_->fd, &mh, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (w < 0) {
        if (errno == EINTR) continue;
        *next = i;
        *written = off;
        return errno == EAGAIN || errno == EWOULDBLOCK;
      }
      // Advance over what the kernel took.
      auto left = static_cast<std::size_t>(w);
      while (left > 0) {
        const std::size_t rest = msgs[i].size() + (length ? 4 : 1) - off;
        if (left >= rest) {
          left -= rest;
          ++i;
          off = 0;
        } else {
          off += left;
          left = 0;
        }
      }
      if (static_cast<std::size_t>(w) < bytes) break;  // the kernel is full
    }
    *next = i;
    *written = off;
    return true;
  }

  void peer_gone() {
    std::lock_guard<std::mutex> lock(c_->mutex);
    c_->peer_closed = true;
    c_->in_pos = c_->in_end = 0;
    if (c_->state == Conn::State::Open && !c_->write_shut) {
      ::shutdown(c_->fd, SHUT_WR);  // answer the peer's goodbye with our FIN
      c_->write_shut = true;
    }
  }

  void log_protocol_error(const std::string& what) {
    if (c_->opts.log) c_->opts.log->warn("{}: {}; closing the link", c_->peer, what);
  }

  // One step of reconnecting a lost client link, waiting at most `budget`. True once the
  // link is open again (or closed for good).
  bool drive_reconnect(std::chrono::milliseconds budget) {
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
    const Options opts = c_->opts;
    lock.unlock();
    std::pair<int, std::string> fresh{-1, ""};
    try {
      fresh = connect_socket(target, opts, Clock::now() + std::min(budget, 200ms));
    } catch (const sdk::TransportError&) {
      lock.lock();
      c_->next_attempt = Clock::now() + c_->backoff;
      c_->backoff = std::min<std::chrono::milliseconds>(c_->backoff * 2, 1000ms);
      return false;
    }
    lock.lock();
    if (c_->local_closed) {
      ::close(fresh.first);
      return true;
    }
    ::close(c_->fd);
    c_->fd = fresh.first;
    c_->state = Conn::State::Open;
    c_->write_shut = false;
    const bool flush = !c_->out.empty() && !c_->registered;
    if (flush) c_->registered = true;
    lock.unlock();
    if (flush) io_->watch(c_);
    return true;
  }

  std::shared_ptr<Conn> c_;
  std::shared_ptr<IoThread> io_;
};

class TcpListener : public sdk::Listener {
 public:
  TcpListener(int fd, std::string address, Options opts, std::shared_ptr<IoThread> io)
      : fd_(fd), address_(std::move(address)), opts_(std::move(opts)), io_(std::move(io)) {}
  ~TcpListener() override {
    close();
    ::close(fd_);
  }

  std::unique_ptr<sdk::Channel> accept(std::chrono::milliseconds timeout) override {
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

  std::string address() const override { return address_; }

  void close() override {
    if (closed_.exchange(true)) return;
    ::shutdown(fd_, SHUT_RDWR);  // wakes an accept() waiting in another thread
  }

 private:
  int fd_;
  std::string address_;
  Options opts_;
  std::shared_ptr<IoThread> io_;
  std::atomic<bool> closed_{false};
};

}  // namespace

/// See README.md.
class TcpTransport : public sdk::Transport {
 public:
  static std::vector<sdk::ParamSpec> parameters() {
    return {
        sdk::ParamSpec::choice("framing", {"length", "line"}, "length")
            .describe("length: 4-byte length prefix, any message; line: LF-terminated lines "
                      "(for nc and other line clients)"),
        sdk::ParamSpec::integer("max_message_bytes", 16 << 20)
            .range(1, (1LL << 32) - 2)
            .in("B")
            .describe("largest message; a longer frame closes the link, a longer line is "
                      "cut to this plus one byte"),
        sdk::ParamSpec::integer("send_queue_bytes", 4 << 20)
            .range(0, 1LL << 34)
            .in("B")
            .describe("bytes queued beyond the kernel's buffers before send reports Full"),
        sdk::ParamSpec::boolean("nodelay", true).describe("TCP_NODELAY: no Nagle delay"),
        sdk::ParamSpec::integer("reconnect_ms", 0)
            .range(0, 86400000)
            .in("ms")
            .describe("a client whose link breaks without goodbye reconnects for this long "
                      "(0: never)"),
        sdk::ParamSpec::integer("linger_ms", 5000)
            .range(0, 600000)
            .in("ms")
            .describe("how long a closed link keeps flushing its output in the background"),
        sdk::ParamSpec::integer("backlog", 4096)
            .range(1, 65535)
            .describe("connections the kernel holds before accept() takes them"),
        sdk::ParamSpec::integer("keepalive_s", 10)
            .range(0, 86400)
            .in("s")
            .describe("a half-open link (cut cable, vanished host) is dropped after about this "
                      "long: TCP keepalive probes and TCP_USER_TIMEOUT (0: off)"),
    };
  }

  void configure(const sdk::ComponentContext& ctx, const sdk::Params& params) override {
    Transport::configure(ctx, params);
    opts_.log = ctx.logger;
    opts_.framing = params.get_string("framing") == "line" ? Framing::Line : Framing::Length;
    opts_.max_message = static_cast<std::size_t>(params.get_int("max_message_bytes"));
    opts_.send_queue = static_cast<std::size_t>(params.get_int("send_queue_bytes"));
    opts_.nodelay = params.get_bool("nodelay");
    opts_.reconnect = std::chrono::milliseconds(params.get_int("reconnect_ms"));
    opts_.linger = std::chrono::milliseconds(params.get_int("linger_ms"));
    opts_.backlog = static_cast<int>(params.get_int("backlog"));
    opts_.keepalive_s = static_cast<int>(params.get_int("keepalive_s"));
  }

  std::unique_ptr<sdk::Listener> listen(const std::string& given) override {
    const Address a = parse_address(given);
    std::vector<socklen_t> lengths;
    const auto addrs = resolve(a, true, given, &lengths);
    std::string last = "no address";
    for (std::size_t i = 0; i < addrs.size(); ++i) {
      const auto* sa = reinterpret_cast<const sockaddr*>(&addrs[i]);
      const int fd = ::socket(sa->sa_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
      if (fd < 0) {
        last = errno_text(errno);
        continue;
      }
      // Lets a restarted robot take its port back at once; a live listener still holds it.
      const int one = 1;
      setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
      if (::bind(fd, sa, lengths[i]) < 0 || ::listen(fd, opts_.backlog) < 0) {
        last = errno_text(errno);
        ::close(fd);
        continue;
      }
      sockaddr_storage bound{};
      socklen_t len = sizeof bound;
      getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
      const std::string address = describe(reinterpret_cast<sockaddr*>(&bound));
      log().debug("listening on {}", address);
      return std::make_unique<TcpListener>(fd, address, opts_, io());
    }
    throw sdk::TransportError("cannot listen on tcp address '" + given + "': " + last);
  }

  std::unique_ptr<sdk::Channel> connect(const std::string& given,
                                        std::chrono::milliseconds timeout) override {
    auto [fd, peer] = connect_socket(given, opts_, Clock::now() + timeout);
    auto conn = std::make_shared<Conn>(fd, opts_, peer, given, true);
    return std::make_unique<TcpChannel>(std::move(conn), io());
  }

 private:
  std::shared_ptr<IoThread> io() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!io_) io_ = std::make_shared<IoThread>();
    return io_;
  }

  Options opts_;
  std::mutex mutex_;
  std::shared_ptr<IoThread> io_;
};

}  // namespace rhr::plugins

RHR_REGISTER_COMPONENT(rhr::plugins::TcpTransport, tcp, RHR_PLUGIN_VERSION)
