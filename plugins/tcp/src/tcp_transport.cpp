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
constexpr std::size_t kReadChunk = 64 * 1024;
constexpr auto kWakeSlice = 50ms;  // a blocked wait re-checks close() at least this often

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

  // Inbound, touched by the caller's thread only.
  std::string in;
  std::size_t in_pos = 0;
  bool discarding_line = false;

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
      out_offset = 0;  // a frame cut by the break goes again whole
      in.clear();
      in_pos = 0;
      discarding_line = false;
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
      if (rc == 0) return {fd, describe(sa)};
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
    const Options& o = c_->opts;
    if (o.framing == Framing::Line && message.find('\n') != std::string::npos) {
      throw std::invalid_argument("tcp (line framing): a message cannot hold a line break");
    }
    if (message.size() > o.max_message) {
      throw std::invalid_argument("tcp: message of " + std::to_string(message.size()) +
                                  " bytes exceeds max_message_bytes");
    }
    std::unique_lock<std::mutex> lock(c_->mutex);
    if (!c_->open_for_send()) return sdk::SendStatus::Closed;
    if (c_->state == Conn::State::Lost) {
      lock.unlock();
      drive_reconnect(0ms);
      lock.lock();
      if (!c_->open_for_send()) return sdk::SendStatus::Closed;
    }
    char header[4];
    const auto n = static_cast<std::uint32_t>(message.size());
    header[0] = static_cast<char>(n >> 24);
    header[1] = static_cast<char>(n >> 16);
    header[2] = static_cast<char>(n >> 8);
    header[3] = static_cast<char>(n);
    const char* suffix = "\n";
    std::size_t written = 0;
    const std::size_t total = message.size() + (o.framing == Framing::Length ? 4 : 1);
    if (c_->out.empty() && c_->state == Conn::State::Open) {
      // Fast path: straight to the kernel, header and payload in one call.
      iovec iov[2];
      if (o.framing == Framing::Length) {
        iov[0] = {header, 4};
        iov[1] = {const_cast<char*>(message.data()), message.size()};
      } else {
        iov[0] = {const_cast<char*>(message.data()), message.size()};
        iov[1] = {const_cast<char*>(suffix), 1};
      }
      msghdr mh{};
      mh.msg_iov = iov;
      mh.msg_iovlen = 2;
      for (;;) {
        const ssize_t w = ::sendmsg(c_->fd, &mh, MSG_NOSIGNAL | MSG_DONTWAIT);
        if (w >= 0) {
          written = static_cast<std::size_t>(w);
          break;
        }
        if (errno == EINTR) continue;
        if (errno != EAGAIN && errno != EWOULDBLOCK) {
          c_->lost_locked();
          if (c_->state == Conn::State::Closed) return sdk::SendStatus::Closed;
        }
        break;
      }
      if (written == total) return sdk::SendStatus::Sent;
    } else if (c_->out_bytes + total > o.send_queue) {
      return sdk::SendStatus::Full;  // bounded: the peer does not read fast enough
    }
    // Queue the rest of this frame (the whole frame when reconnecting).
    std::string frame;
    frame.reserve(total);
    if (o.framing == Framing::Length) frame.append(header, 4);
    frame.append(message);
    if (o.framing == Framing::Line) frame.push_back('\n');
    // Whole frames only, so that a reconnect can send a cut one again from its start; the
    // kernel already took `written` bytes of this one (it is the queue's head then).
    c_->out_offset = c_->out.empty() ? written : c_->out_offset;
    c_->out_bytes += frame.size();
    c_->out.push_back(std::move(frame));
    const bool hand_over = !c_->registered && c_->state == Conn::State::Open;
    if (hand_over) c_->registered = true;
    lock.unlock();
    if (hand_over) io_->watch(c_);
    return sdk::SendStatus::Sent;
  }

  sdk::Received receive(std::chrono::milliseconds timeout) override {
    const auto deadline = Clock::now() + timeout;
    sdk::Received r;
    for (;;) {
      if (take_message(&r.message)) {
        r.status = sdk::Received::Message;
        return r;
      }
      Conn::State state;
      int fd;
      {
        std::lock_guard<std::mutex> lock(c_->mutex);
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
      const int wait = std::min(remaining_ms(deadline), static_cast<int>(kWakeSlice.count()));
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

 private:
  // Cuts one message off the inbound buffer, if a whole one is there.
  bool take_message(std::string* message) {
    Conn& c = *c_;
    const Options& o = c.opts;
    std::string& in = c.in;
    const std::size_t avail = in.size() - c.in_pos;
    if (o.framing == Framing::Length) {
      if (avail < 4) return false;
      const auto* h = reinterpret_cast<const unsigned char*>(in.data() + c.in_pos);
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
      message->assign(in, c.in_pos + 4, n);
      c.in_pos += 4 + n;
    } else {
      const std::size_t nl = in.find('\n', c.in_pos);
      if (nl == std::string::npos) {
        if (avail <= o.max_message) return false;
        // An over-long line: hand on its first max+1 bytes (so the reader sees that it is
        // too long) and drop the rest up to the next line break.
        message->assign(in, c.in_pos, o.max_message + 1);
        in.clear();
        c.in_pos = 0;
        c.discarding_line = true;
        return true;
      }
      message->assign(in, c.in_pos, std::min(nl - c.in_pos, o.max_message + 1));
      c.in_pos = nl + 1;
    }
    if (c.in_pos == in.size()) {
      in.clear();
      c.in_pos = 0;
    }
    return true;
  }

  void read_some(int fd) {
    Conn& c = *c_;
    if (c.in_pos > 0 && c.in_pos * 2 > c.in.size()) {
      c.in.erase(0, c.in_pos);
      c.in_pos = 0;
    }
    if (c.discarding_line) {
      c.in.clear();  // nothing before the next line break is kept
      c.in_pos = 0;
    }
    const std::size_t old = c.in.size();
    c.in.resize(old + kReadChunk);
    const ssize_t n = ::recv(fd, &c.in[old], kReadChunk, MSG_DONTWAIT);
    c.in.resize(old + static_cast<std::size_t>(std::max<ssize_t>(0, n)));
    if (c.discarding_line && n > 0) {
      const std::size_t nl = c.in.find('\n');
      if (nl == std::string::npos) {
        c.in.clear();
      } else {
        c.in.erase(0, nl + 1);
        c.discarding_line = false;
      }
    }
    if (n > 0) return;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;
    // EOF or error. In line framing, and for a peer that said goodbye, EOF is the orderly
    // end; in length framing without a goodbye the link was lost.
    std::lock_guard<std::mutex> lock(c.mutex);
    if (n == 0 && c.opts.framing == Framing::Line) {
      c.peer_closed = true;
      return;
    }
    c.lost_locked();
  }

  void peer_gone() {
    std::lock_guard<std::mutex> lock(c_->mutex);
    c_->peer_closed = true;
    c_->in.clear();
    c_->in_pos = 0;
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
      const int fd =
          ::accept4(fd_, reinterpret_cast<sockaddr*>(&peer), &len, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd >= 0) {
        tune(fd, opts_);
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
