#include "connection.hpp"

#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdint>
#include <cstring>

#include <openssl/err.h>

namespace rhr::plugins::tcp {

using namespace std::chrono_literals;

namespace {

constexpr std::uint32_t kGoodbye = 0xFFFFFFFFu;  // length-mode frame header: orderly close
constexpr std::size_t kReadChunk = 64 * 1024;    // the inbound buffer's size and growth step
constexpr std::size_t kMaxIov = 1024;            // iovecs per sendmsg (Linux's IOV_MAX)

}  // namespace

Conn::Conn(int socket_fd, Options o, std::string peer_name, std::string address, bool client,
           SslPtr session)
    : fd(socket_fd),
      opts(std::move(o)),
      peer(std::move(peer_name)),
      target(std::move(address)),
      is_client(client),
      tls(session != nullptr),
      tls_link(tls ? std::make_unique<TlsLink>() : nullptr) {
  // The handshake's last read may have taken the peer's first records too (read-ahead):
  // the socket would not signal them, so the first receive reads before it polls.
  if (tls) {
    tls_link->ssl = std::move(session);
    read_filled = true;
  }
}
Conn::~Conn() {
  if (fd >= 0) ::close(fd);
  if (connecting_fd >= 0) ::close(connecting_fd);
}

// ---- output -----------------------------------------------------------------------

bool Conn::flush_locked() {
  if (tls) return tls_flush_locked();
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

// Hands queued frames to TLS until done or the socket is full. False on a broken link.
bool Conn::tls_flush_locked() {
  TlsLink& t = *tls_link;
  while (!out.empty() && state == State::Open) {
    const char* at;
    std::size_t n;
    if (!t.stage.empty()) {
      at = t.stage.data() + t.stage_off;
      n = t.stage.size() - t.stage_off;
    } else if (out_offset > 0 || out.front().size() >= kTlsRecord) {
      at = out.front().data() + out_offset;  // a large frame goes from where it is
      n = out.front().size() - out_offset;
    } else {
      for (const std::string& f : out) {  // small ones share a record
        if (!t.stage.empty() && t.stage.size() + f.size() > kTlsRecord) break;
        t.stage += f;
      }
      t.stage_off = 0;
      at = t.stage.data();
      n = t.stage.size();
    }
    ERR_clear_error();
    const int w = SSL_write(t.ssl.get(), at, static_cast<int>(std::min<std::size_t>(n, INT_MAX)));
    if (w <= 0) {
      const int err = SSL_get_error(t.ssl.get(), w);
      if (err == SSL_ERROR_WANT_WRITE || err == SSL_ERROR_WANT_READ) {
        t.write_wait = err == SSL_ERROR_WANT_WRITE ? POLLOUT : POLLIN;
        return true;
      }
      const std::string why = ssl_reasons();
      if (opts.log) opts.log->debug("{}: TLS write failed: {}", peer, why.empty() ? "-" : why);
      return false;
    }
    t.write_wait = POLLOUT;
    auto taken = static_cast<std::size_t>(w);
    if (!t.stage.empty()) {
      t.stage_off += taken;
      if (t.stage_off == t.stage.size()) {
        t.stage.clear();
        t.stage_off = 0;
      }
    }
    while (taken > 0) {  // the queue advances over what TLS took
      const std::size_t rest = out.front().size() - out_offset;
      if (taken < rest) {
        out_offset += taken;
        break;
      }
      taken -= rest;
      out_bytes -= out.front().size();
      out.pop_front();
      out_offset = 0;
    }
  }
  return true;
}

bool Conn::tls_shutdown_locked() {
  if (!tls || tls_link->shutdown_sent) return true;
  TlsLink& t = *tls_link;
  ERR_clear_error();
  const int rc = SSL_shutdown(t.ssl.get());
  if (rc < 0 && SSL_get_error(t.ssl.get(), rc) == SSL_ERROR_WANT_WRITE) {
    ERR_clear_error();
    return false;
  }
  ERR_clear_error();
  t.shutdown_sent = true;
  return true;
}

void Conn::lost_locked() {
  if (state != State::Open) return;
  if (is_client && opts.reconnect.count() > 0 && !local_closed) {
    state = State::Lost;
    lost_at = Clock::now();
    next_attempt = lost_at;
    backoff = 50ms;
    out_offset = 0;   // a frame cut by the break goes again whole
    in_reset = true;  // a partly received message is dropped (by the caller's thread)
    if (tls) {
      tls_link->stage.clear();
      tls_link->stage_off = 0;
    }
  } else {
    state = State::Closed;
    peer_closed = true;
  }
}

std::string Conn::frame_of(const std::string& message) const {
  std::string frame;
  if (opts.framing == Framing::Length) {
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

bool Conn::write_direct(const std::string* msgs, std::size_t count, std::size_t* next,
                        std::size_t* written) {
  const bool length = opts.framing == Framing::Length;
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
    const ssize_t w = ::sendmsg(fd, &mh, MSG_NOSIGNAL | MSG_DONTWAIT);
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

// ---- input ------------------------------------------------------------------------

bool Conn::take_message(std::string* message) {
  const Options& o = opts;
  const std::size_t avail = in_end - in_pos;
  const char* at = in_buf.get() + in_pos;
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
    in_pos += 4 + n;
  } else {
    if (avail == 0) return false;
    const auto* nl = static_cast<const char*>(std::memchr(at, '\n', avail));
    if (!nl) {
      if (avail <= o.max_message) return false;
      // An over-long line: hand on its first max+1 bytes (so the reader sees that it is
      // too long) and drop the rest up to the next line break.
      message->assign(at, o.max_message + 1);
      in_pos = in_end = 0;
      discarding_line = true;
      return true;
    }
    const auto len = static_cast<std::size_t>(nl - at);
    message->assign(at, std::min(len, o.max_message + 1));
    in_pos += len + 1;
  }
  if (in_pos == in_end) in_pos = in_end = 0;
  return true;
}

bool Conn::read_some(int socket_fd, bool wait) {
  if (discarding_line) in_pos = in_end = 0;  // nothing before the next LF is kept
  if (in_pos > 0 && (in_pos == in_end || in_cap - in_end < kReadChunk / 4)) {
    std::memmove(in_buf.get(), in_buf.get() + in_pos, in_end - in_pos);
    in_end -= in_pos;
    in_pos = 0;
  }
  if (in_cap - in_end < kReadChunk / 4) {
    // Grows only while a message larger than the buffer is coming in.
    const std::size_t cap = std::max(kReadChunk, std::max(in_cap * 2, in_end + kReadChunk));
    std::unique_ptr<char[]> bigger(new char[cap]);
    if (in_end > 0) std::memcpy(bigger.get(), in_buf.get(), in_end);
    in_buf = std::move(bigger);
    in_cap = cap;
  }
  const std::size_t room = in_cap - in_end;
  if (tls) return read_tls(room);
  const ssize_t n = ::recv(socket_fd, in_buf.get() + in_end, room, wait ? 0 : MSG_DONTWAIT);
  read_filled = n > 0 && static_cast<std::size_t>(n) == room;
  drained_at = n > 0 && !read_filled ? Clock::now() : Clock::time_point{};
  if (n > 0) {
    took(static_cast<std::size_t>(n));
    return true;
  }
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return false;
  // EOF or error. In line framing, and for a peer that said goodbye, EOF is the orderly
  // end; in length framing without a goodbye the link was lost.
  std::lock_guard<std::mutex> lock(mutex);
  if (n == 0 && opts.framing == Framing::Line) {
    peer_closed = true;
    return false;
  }
  lost_locked();
  return false;
}

// Appends n bytes just read to the inbound buffer (dropping what an over-long line has
// left up to its LF).
void Conn::took(std::size_t n) {
  const std::size_t old = in_end;
  in_end += n;
  if (discarding_line) {
    const auto* nl = static_cast<const char*>(std::memchr(in_buf.get() + old, '\n', in_end - old));
    if (!nl) {
      in_pos = in_end = 0;
    } else {
      in_pos = static_cast<std::size_t>(nl - in_buf.get()) + 1;
      discarding_line = false;
      if (in_pos == in_end) in_pos = in_end = 0;
    }
  }
}

// TLS: reads records until OpenSSL holds nothing more (what the socket still holds, a
// poll finds), or `room` bytes are in. The socket never blocks; a read that needs the
// socket writable (a TLS 1.3 key update answered while it is full) says so in read_wait.
bool Conn::read_tls(std::size_t room) {
  std::lock_guard<std::mutex> lock(mutex);
  if (state != State::Open) return false;
  SSL* ssl = tls_link->ssl.get();
  std::size_t got = 0;
  int err = SSL_ERROR_NONE;
  while (got < room) {
    ERR_clear_error();
    const int n = SSL_read(ssl, in_buf.get() + in_end + got,
                           static_cast<int>(std::min<std::size_t>(room - got, INT_MAX)));
    if (n <= 0) {
      err = SSL_get_error(ssl, n);
      break;
    }
    got += static_cast<std::size_t>(n);
    // A full record is likely one of a stream: ask for more at once. After a short one
    // with nothing read ahead, the poll asks the socket (no recv to find it empty).
    if (static_cast<std::size_t>(n) < kTlsRecord && !SSL_has_pending(ssl)) break;
  }
  read_wait = err == SSL_ERROR_WANT_WRITE ? POLLOUT : POLLIN;
  // Bytes OpenSSL has read ahead are not signalled by the socket: read before polling.
  // An end or error met after data is found by the next read, which must then come
  // before a poll: the socket may never signal again (a peer awaiting our close_notify).
  const bool ended =
      err != SSL_ERROR_NONE && err != SSL_ERROR_WANT_READ && err != SSL_ERROR_WANT_WRITE;
  read_filled = got == room || SSL_has_pending(ssl) || (got > 0 && ended);
  drained_at = got > 0 && err == SSL_ERROR_WANT_READ ? Clock::now() : Clock::time_point{};
  if (got > 0) {
    took(got);
    return true;  // an end or error found meanwhile is found again by the next read
  }
  if (err == SSL_ERROR_WANT_READ || err == SSL_ERROR_WANT_WRITE) return false;
  if (err == SSL_ERROR_ZERO_RETURN) {  // the peer's close_notify: its orderly end
    peer_closed = true;
    return false;
  }
  // EOF without close_notify, a reset, or a TLS error: the link was lost.
  const std::string why = ssl_reasons();
  if (opts.log) {
    opts.log->debug("{}: TLS link lost: {}", peer, why.empty() ? "connection closed" : why);
  }
  lost_locked();
  return false;
}

void Conn::peer_gone() {
  std::lock_guard<std::mutex> lock(mutex);
  peer_closed = true;
  in_pos = in_end = 0;
  if (state == State::Open && !write_shut) {
    tls_shutdown_locked();    // TLS: close_notify first
    ::shutdown(fd, SHUT_WR);  // answer the peer's goodbye with our FIN
    write_shut = true;
  }
}

void Conn::log_protocol_error(const std::string& what) {
  if (opts.log) opts.log->warn("{}: {}; closing the link", peer, what);
}

}  // namespace rhr::plugins::tcp
