// The tcp transport: links between processes over POSIX sockets. See README.md for the
// wire format, the parameters and the close and reconnect semantics.
//
// Threads: the caller's thread does the fast path itself — send() writes straight to the
// socket when nothing is queued, receive() polls and reads the socket — so a round trip
// costs what a blocking echo does. One background thread per transport instance takes over
// only what must go on without the caller: flushing queued output when the kernel buffer
// was full, and the orderly close (goodbye, FIN, draining the peer until it closes too).
//
// TLS (optional, OpenSSL 3): the same threads and queues, with an SSL object per link on a
// non-blocking socket. An SSL object must not be used by two threads at once, so with TLS
// every SSL call — the caller's reads and writes, the I/O thread's flushes and close_notify —
// is made under the link's mutex; nothing ever waits inside OpenSSL (SSL_ERROR_WANT_READ and
// SSL_ERROR_WANT_WRITE say what to poll for, and the call is repeated as it was). A plain
// link takes none of these paths: one branch on a constant flag is all it pays.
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
#include <climits>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <openssl/err.h>
#include <openssl/ssl.h>
#include <openssl/x509v3.h>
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

// The tls_* parameters, with file names resolved against the graph's directory.
struct TlsOptions {
  bool enabled = false;     // every link of this transport (else only tls: addresses)
  std::string cert, key;    // the listener's certificate chain and private key (PEM)
  std::string client_cert;  // a client's certificate chain, for mutual TLS
  std::string client_key;
  std::string ca;              // CA certificates (PEM) that verify the peer
  bool verify_server = true;   // a client checks the listener's chain and name
  bool verify_client = false;  // a listener requires a client certificate (mutual TLS)
  std::string server_name;     // what a client checks and sends as SNI; empty: the HOST
  std::chrono::milliseconds handshake{5000};  // a listener's (and a reconnect's) bound
  bool any_set() const {
    return !cert.empty() || !key.empty() || !client_cert.empty() || !client_key.empty() ||
           !ca.empty() || !server_name.empty();
  }
};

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
  std::shared_ptr<const TlsOptions> tls = std::make_shared<const TlsOptions>();
};

std::string errno_text(int e) { return std::strerror(e); }

int remaining_ms(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return static_cast<int>(std::max<std::int64_t>(0, left.count()));
}

// "tcp:HOST:PORT", "tcp://HOST:PORT" or "HOST:PORT"; HOST may be [v6]. "tls:HOST:PORT" and
// "tls://HOST:PORT" are the same with TLS.
struct Address {
  std::string host;
  std::string port;
  bool tls = false;
};

Address parse_address(const std::string& given) {
  std::string a = given;
  bool tls = false;
  for (const char* prefix : {"tcp://", "tcp:", "tls://", "tls:"}) {
    if (a.rfind(prefix, 0) == 0) {
      a = a.substr(std::strlen(prefix));
      tls = prefix[1] == 'l';
      break;
    }
  }
  const auto colon = a.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == a.size()) {
    throw sdk::TransportError("tcp address '" + given + "' is not tcp:HOST:PORT");
  }
  Address out{a.substr(0, colon), a.substr(colon + 1), tls};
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

// "tcp:HOST:PORT" (or "tls:HOST:PORT") of a socket address.
std::string describe(const sockaddr* sa, bool tls = false) {
  const std::string scheme = tls ? "tls:" : "tcp:";
  char host[INET6_ADDRSTRLEN] = "?";
  int port = 0;
  if (sa->sa_family == AF_INET) {
    const auto* in = reinterpret_cast<const sockaddr_in*>(sa);
    inet_ntop(AF_INET, &in->sin_addr, host, sizeof host);
    port = ntohs(in->sin_port);
    return scheme + std::string(host) + ":" + std::to_string(port);
  }
  if (sa->sa_family == AF_INET6) {
    const auto* in6 = reinterpret_cast<const sockaddr_in6*>(sa);
    inet_ntop(AF_INET6, &in6->sin6_addr, host, sizeof host);
    port = ntohs(in6->sin6_port);
    return scheme + "[" + std::string(host) + "]:" + std::to_string(port);
  }
  return scheme + "?";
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

// ---- TLS helpers -----------------------------------------------------------------------

constexpr std::size_t kTlsRecord = 16384;           // most plaintext bytes one TLS record carries
constexpr std::size_t kMaxPendingHandshakes = 256;  // per listener, beyond: left in backlog

struct SslFree {
  void operator()(SSL* s) const { SSL_free(s); }
};
using SslPtr = std::unique_ptr<SSL, SslFree>;

// OpenSSL's socket BIO writes with write(), which raises SIGPIPE on a link the peer has
// reset and would end the process; this one sends with MSG_NOSIGNAL (and never blocks).
// The socket's number is the BIO's data.
int bio_fd(BIO* b) { return static_cast<int>(reinterpret_cast<std::intptr_t>(BIO_get_data(b))); }

int bio_write(BIO* b, const char* data, int len) {
  BIO_clear_retry_flags(b);
  const ssize_t n =
      ::send(bio_fd(b), data, static_cast<std::size_t>(len), MSG_NOSIGNAL | MSG_DONTWAIT);
  if (n >= 0) return static_cast<int>(n);
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) BIO_set_retry_write(b);
  return -1;
}

int bio_read(BIO* b, char* data, int len) {
  BIO_clear_retry_flags(b);
  const ssize_t n = ::recv(bio_fd(b), data, static_cast<std::size_t>(len), MSG_DONTWAIT);
  if (n >= 0) return static_cast<int>(n);  // 0: EOF
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) BIO_set_retry_read(b);
  return -1;
}

long bio_ctrl(BIO*, int cmd, long, void*) { return cmd == BIO_CTRL_FLUSH ? 1 : 0; }

// A TLS context and the BIO method its sessions' sockets use; shared by the listener or
// client that made it and every link of it, so that neither goes while a session uses it.
struct TlsContext {
  TlsContext() = default;
  TlsContext(const TlsContext&) = delete;
  TlsContext& operator=(const TlsContext&) = delete;
  ~TlsContext() {
    SSL_CTX_free(ctx);
    BIO_meth_free(bio);
  }
  SSL_CTX* ctx = nullptr;
  BIO_METHOD* bio = nullptr;
};
using SslCtxPtr = std::shared_ptr<const TlsContext>;

// A session of `ctx` on socket `fd`; null (with the reason queued) when OpenSSL fails.
SslPtr new_session(const TlsContext& ctx, int fd) {
  SslPtr ssl(SSL_new(ctx.ctx));
  if (!ssl) return nullptr;
  BIO* b = BIO_new(ctx.bio);
  if (!b) return nullptr;
  BIO_set_data(b, reinterpret_cast<void*>(static_cast<std::intptr_t>(fd)));
  BIO_set_init(b, 1);
  SSL_set_bio(ssl.get(), b, b);  // the session owns it, for both directions
  return ssl;
}

// Empties this thread's OpenSSL error queue into one line of reasons.
std::string ssl_reasons() {
  std::string out;
  const char* data = nullptr;
  int flags = 0;
  for (unsigned long e; (e = ERR_get_error_all(nullptr, nullptr, nullptr, &data, &flags)) != 0;) {
    const char* reason = ERR_reason_error_string(e);
    std::string one = reason ? reason : "OpenSSL error " + std::to_string(ERR_GET_REASON(e));
    if (data && (flags & ERR_TXT_STRING) && *data) one += " (" + std::string(data) + ")";
    if (out.find(one) != std::string::npos) continue;
    if (!out.empty()) out += "; ";
    out += one;
  }
  return out;
}

// Throws unless `path` can be opened for reading; `what` names the parameter.
void require_readable(const std::string& path, const char* what) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    throw sdk::TransportError(std::string("tcp: cannot read ") + what + " file '" + path +
                              "': " + errno_text(errno));
  }
  std::fclose(f);
}

// Loads a certificate chain and its private key into `ctx`; the key defaults to the
// certificate's file (one PEM holding both).
void load_identity(SSL_CTX* ctx, const std::string& cert, const std::string& key,
                   const char* cert_param, const char* key_param) {
  require_readable(cert, cert_param);
  ERR_clear_error();
  if (SSL_CTX_use_certificate_chain_file(ctx, cert.c_str()) != 1) {
    throw sdk::TransportError(std::string("tcp: ") + cert_param + " file '" + cert +
                              "' holds no usable PEM certificate: " + ssl_reasons());
  }
  const std::string& key_file = key.empty() ? cert : key;
  require_readable(key_file, key.empty() ? cert_param : key_param);
  if (SSL_CTX_use_PrivateKey_file(ctx, key_file.c_str(), SSL_FILETYPE_PEM) != 1) {
    const std::string why = ssl_reasons();
    if (why.find("key values mismatch") != std::string::npos) {
      throw sdk::TransportError(std::string("tcp: the private key in '") + key_file +
                                "' does not match the certificate in '" + cert + "' (" + key_param +
                                " and " + cert_param + "): " + why);
    }
    throw sdk::TransportError(std::string("tcp: ") + (key.empty() ? cert_param : key_param) +
                              " file '" + key_file + "' holds no usable PEM private key" +
                              (key.empty() ? std::string(" (set ") + key_param + ")" : "") + ": " +
                              why);
  }
  if (SSL_CTX_check_private_key(ctx) != 1) {
    throw sdk::TransportError(std::string("tcp: the private key in '") + key_file +
                              "' does not match the certificate in '" + cert + "' (" + key_param +
                              " and " + cert_param + "): " + ssl_reasons());
  }
}

// A context for one side of a link: TLS 1.2 at least (1.3 preferred, as OpenSSL does), no
// renegotiation, partial writes (a record at a time, so the queue advances as records go).
SslCtxPtr make_tls_context(const TlsOptions& t, bool server, const std::string& given) {
  ERR_clear_error();
  auto tls = std::make_shared<TlsContext>();
  tls->ctx = SSL_CTX_new(TLS_method());
  tls->bio = BIO_meth_new(BIO_TYPE_SOURCE_SINK | (BIO_TYPE_START + 42), "rhr tcp socket");
  if (!tls->ctx || !tls->bio || BIO_meth_set_write(tls->bio, bio_write) != 1 ||
      BIO_meth_set_read(tls->bio, bio_read) != 1 || BIO_meth_set_ctrl(tls->bio, bio_ctrl) != 1) {
    throw sdk::TransportError("tcp: cannot set up TLS: " + ssl_reasons());
  }
  SSL_CTX* c = tls->ctx;
  SSL_CTX_set_min_proto_version(c, TLS1_2_VERSION);
  SSL_CTX_set_options(c, SSL_OP_NO_RENEGOTIATION);
  SSL_CTX_set_mode(c, SSL_MODE_ENABLE_PARTIAL_WRITE | SSL_MODE_ACCEPT_MOVING_WRITE_BUFFER);
  // One recv takes all the socket holds (up to OpenSSL's buffer), not a record's header and
  // then its body: a round trip costs a read, not two.
  SSL_CTX_set_read_ahead(c, 1);
  if (server) {
    if (t.cert.empty()) {
      throw sdk::TransportError("tcp: cannot listen on '" + given +
                                "' with TLS: set tls_cert (the listener's PEM certificate "
                                "chain) and tls_key (its private key)");
    }
    load_identity(c, t.cert, t.key, "tls_cert", "tls_key");
    // No session resumption, in any version: nothing to keep per client, and no TLS 1.2
    // resumption that mutual TLS would refuse for want of a session id context.
    SSL_CTX_set_num_tickets(c, 0);
    SSL_CTX_set_options(c, SSL_OP_NO_TICKET);
    SSL_CTX_set_session_cache_mode(c, SSL_SESS_CACHE_OFF);
    if (t.verify_client) {
      if (t.ca.empty()) {
        throw sdk::TransportError("tcp: cannot listen on '" + given +
                                  "': tls_verify_client needs tls_ca (the CA that signs the "
                                  "clients' certificates)");
      }
      require_readable(t.ca, "tls_ca");
      if (SSL_CTX_load_verify_locations(c, t.ca.c_str(), nullptr) != 1) {
        throw sdk::TransportError("tcp: tls_ca file '" + t.ca +
                                  "' holds no usable PEM certificate: " + ssl_reasons());
      }
      // Tells clients which CAs are accepted, so one holding several certificates can choose.
      if (STACK_OF(X509_NAME)* names = SSL_load_client_CA_file(t.ca.c_str())) {
        SSL_CTX_set_client_CA_list(c, names);
      }
      SSL_CTX_set_verify(c, SSL_VERIFY_PEER | SSL_VERIFY_FAIL_IF_NO_PEER_CERT, nullptr);
    } else {
      SSL_CTX_set_verify(c, SSL_VERIFY_NONE, nullptr);
    }
  } else {
    if (!t.client_cert.empty()) {
      load_identity(c, t.client_cert, t.client_key, "tls_client_cert", "tls_client_key");
    }
    if (t.verify_server) {
      if (!t.ca.empty()) {
        require_readable(t.ca, "tls_ca");
        if (SSL_CTX_load_verify_locations(c, t.ca.c_str(), nullptr) != 1) {
          throw sdk::TransportError("tcp: tls_ca file '" + t.ca +
                                    "' holds no usable PEM certificate: " + ssl_reasons());
        }
      } else if (SSL_CTX_set_default_verify_paths(c) != 1) {
        throw sdk::TransportError(
            "tcp: the system's CA certificates cannot be loaded (set "
            "tls_ca): " +
            ssl_reasons());
      }
      SSL_CTX_set_verify(c, SSL_VERIFY_PEER, nullptr);
    } else {
      SSL_CTX_set_verify(c, SSL_VERIFY_NONE, nullptr);
    }
  }
  ERR_clear_error();
  return tls;
}

enum class Step { Done, WantRead, WantWrite, Failed };

// Why a handshake failed, from the verify result and the error queue (emptied).
std::string handshake_failure(SSL* ssl, int err, int saved_errno) {
  const long verify = SSL_get_verify_result(ssl);
  std::string reasons = ssl_reasons();
  if (verify != X509_V_OK && (SSL_get_verify_mode(ssl) & SSL_VERIFY_PEER)) {
    return "certificate verify failed: " + std::string(X509_verify_cert_error_string(verify));
  }
  if (reasons.empty()) {
    if (err == SSL_ERROR_SYSCALL && saved_errno != 0) return errno_text(saved_errno);
    return "the peer closed the connection during the handshake";
  }
  return reasons;
}

// One step of a handshake on a non-blocking socket.
Step handshake_step(SSL* ssl, std::string* why) {
  ERR_clear_error();
  errno = 0;
  const int rc = SSL_do_handshake(ssl);
  if (rc == 1) return Step::Done;
  const int saved_errno = errno;
  const int err = SSL_get_error(ssl, rc);
  if (err == SSL_ERROR_WANT_READ) return Step::WantRead;
  if (err == SSL_ERROR_WANT_WRITE) return Step::WantWrite;
  *why = handshake_failure(ssl, err, saved_errno);
  return Step::Failed;
}

bool is_ip_literal(const std::string& host) {
  in6_addr a6{};
  in_addr a4{};
  return inet_pton(AF_INET, host.c_str(), &a4) == 1 || inet_pton(AF_INET6, host.c_str(), &a6) == 1;
}

// A client's handshake on the connected non-blocking socket `fd`, within `deadline`.
// `name` is what the listener's certificate must be for (a DNS name, sent as SNI, or an IP).
SslPtr client_handshake(int fd, const TlsContext& ctx, const TlsOptions& t, const std::string& name,
                        const std::string& peer, Clock::time_point deadline,
                        std::chrono::milliseconds budget) {
  ERR_clear_error();
  SslPtr ssl = new_session(ctx, fd);
  if (!ssl) throw sdk::TransportError("tcp: TLS with " + peer + ": SSL_new: " + ssl_reasons());
  SSL_set_connect_state(ssl.get());
  const bool ip = is_ip_literal(name);
  if (!ip && !name.empty() && name != "*") {  // SNI (SSL_set_tlsext_host_name, without its C cast)
    SSL_ctrl(ssl.get(), SSL_CTRL_SET_TLSEXT_HOSTNAME, TLSEXT_NAMETYPE_host_name,
             const_cast<char*>(name.c_str()));
  }
  if (t.verify_server) {
    if (name.empty() || name == "*") {
      throw sdk::TransportError("tcp: TLS with " + peer +
                                ": no name to verify the listener's certificate against (set "
                                "tls_server_name)");
    }
    X509_VERIFY_PARAM* vp = SSL_get0_param(ssl.get());
    const int ok = ip ? X509_VERIFY_PARAM_set1_ip_asc(vp, name.c_str())
                      : X509_VERIFY_PARAM_set1_host(vp, name.c_str(), 0);
    if (ok != 1) {
      throw sdk::TransportError("tcp: TLS with " + peer + ": cannot check the name '" + name +
                                "': " + ssl_reasons());
    }
  }
  for (;;) {
    std::string why;
    const Step s = handshake_step(ssl.get(), &why);
    if (s == Step::Done) return ssl;
    if (s == Step::Failed) {
      std::string hint;
      if (why.find("hostname mismatch") != std::string::npos ||
          why.find("IP address mismatch") != std::string::npos) {
        hint = " (the certificate is not for '" + name + "'; see tls_server_name)";
      } else if (why.find("certificate verify failed") != std::string::npos) {
        hint = t.ca.empty() ? " (verified against the system's CAs; set tls_ca)"
                            : " (verified against tls_ca '" + t.ca + "')";
      } else if (why.find("wrong version number") != std::string::npos ||
                 why.find("closed the connection") != std::string::npos ||
                 why.find("unexpected eof") != std::string::npos) {
        hint = " (is the listener a plaintext tcp one? both ends need tls)";
      }
      throw sdk::TransportError("tcp: TLS handshake with " + peer + " failed: " + why + hint);
    }
    const int wait = remaining_ms(deadline);
    if (wait <= 0) {
      throw sdk::TransportError("tcp: TLS handshake with " + peer + " timed out after " +
                                std::to_string(budget.count()) +
                                " ms (no TLS answer: is the listener a plaintext tcp one? "
                                "both ends need tls)");
    }
    pollfd p{fd, static_cast<short>(s == Step::WantRead ? POLLIN : POLLOUT), 0};
    ::poll(&p, 1, wait);
  }
}

std::string tls_summary(SSL* ssl) {
  return std::string(SSL_get_version(ssl)) + " " + SSL_get_cipher_name(ssl);
}

// ---- one connection --------------------------------------------------------------------

// The state both the caller's thread and the I/O thread touch, behind `mutex`. The socket
// is closed only when the last owner lets go, so neither thread ever sees its number
// reused.
struct Conn {
  Conn(int socket_fd, Options o, std::string peer_name, std::string address, bool client,
       SslPtr session = nullptr)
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
  const bool tls;  // the link runs TLS: every use of `tls_link` is under `mutex`

  // TLS only (a plain link holds a null pointer, not these). The socket never blocks.
  struct TlsLink {
    SslCtxPtr ctx;     // its context (a client's reconnect handshakes with it); before
                       // `ssl`, so that it outlives it (the BIO method is the context's)
    SslPtr ssl;        // the session (replaced by a reconnect)
    std::string name;  // client: the name the listener's certificate must be for
    // Small queued frames are handed to TLS together, copied here, one record's worth at a
    // time: [stage_off, size) are not yet taken. A write that must be repeated (WANT_READ,
    // WANT_WRITE) is repeated with the same bytes, which the stage and the queue keep.
    std::string stage;
    std::size_t stage_off = 0;
    short write_wait = POLLOUT;  // what a blocked TLS write waits for
    bool shutdown_sent = false;  // our close_notify is out
  };
  const std::unique_ptr<TlsLink> tls_link;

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
  bool in_reset = false;     // set under `mutex` on a loss: the caller drops what it holds
  short read_wait = POLLIN;  // what the next read waits for (TLS: a read may need a write)

  bool open_for_send() const { return !local_closed && !peer_closed && state != State::Closed; }

  // Writes queued frames until done or the kernel is full. False on a broken link.
  bool flush_locked() {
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
  bool tls_flush_locked() {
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

  // TLS: our close_notify, once (best effort: a full socket or a broken link ends it).
  // False while it waits for the socket to take it.
  bool tls_shutdown_locked() {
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
      if (tls) {
        tls_link->stage.clear();
        tls_link->stage_off = 0;
      }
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

  int wake_fd_ = -1;
  std::mutex mutex_;
  bool stop_ = false;
  std::vector<std::shared_ptr<Conn>> conns_;  // handed over, not yet picked up
  std::thread thread_;
};

// ---- sockets ---------------------------------------------------------------------------

// Connects within the deadline, retrying while nobody listens yet. Returns the socket and
// the peer's description; throws TransportError when the deadline passes. A socket for TLS
// stays non-blocking.
std::pair<int, std::string> connect_socket(const std::string& given, const Options& opts,
                                           Clock::time_point deadline, bool tls = false) {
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
        if (!tls) block_in_slices(fd);
        return {fd, describe(sa, tls)};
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
          c_->read_filled = c_->tls;  // a new handshake may have read ahead, as above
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
      if (wait == static_cast<int>(kWakeSlice.count()) && !c_->tls) {
        read_some(fd, true);  // waits up to kWakeSlice in recv; then the loop looks again
        continue;
      }
      pollfd p{fd, c_->read_wait, 0};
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
    if (c.tls) return read_tls(room);
    const ssize_t n = ::recv(fd, c.in_buf.get() + c.in_end, room, wait ? 0 : MSG_DONTWAIT);
    c.read_filled = n > 0 && static_cast<std::size_t>(n) == room;
    c.drained_at = n > 0 && !c.read_filled ? Clock::now() : Clock::time_point{};
    if (n > 0) {
      took(static_cast<std::size_t>(n));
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

  // Appends n bytes just read to the inbound buffer (dropping what an over-long line has
  // left up to its LF).
  void took(std::size_t n) {
    Conn& c = *c_;
    const std::size_t old = c.in_end;
    c.in_end += n;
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
  }

  // TLS: reads records until OpenSSL holds nothing more (what the socket still holds, a
  // poll finds), or `room` bytes are in. The socket never blocks; a read that needs the
  // socket writable (a TLS 1.3 key update answered while it is full) says so in read_wait.
  bool read_tls(std::size_t room) {
    Conn& c = *c_;
    std::lock_guard<std::mutex> lock(c.mutex);
    if (c.state != Conn::State::Open) return false;
    SSL* ssl = c.tls_link->ssl.get();
    std::size_t got = 0;
    int err = SSL_ERROR_NONE;
    while (got < room) {
      ERR_clear_error();
      const int n = SSL_read(ssl, c.in_buf.get() + c.in_end + got,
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
    c.read_wait = err == SSL_ERROR_WANT_WRITE ? POLLOUT : POLLIN;
    // Bytes OpenSSL has read ahead are not signalled by the socket: read before polling.
    // An end or error met after data is found by the next read, which must then come
    // before a poll: the socket may never signal again (a peer awaiting our close_notify).
    const bool ended =
        err != SSL_ERROR_NONE && err != SSL_ERROR_WANT_READ && err != SSL_ERROR_WANT_WRITE;
    c.read_filled = got == room || SSL_has_pending(ssl) || (got > 0 && ended);
    c.drained_at = got > 0 && err == SSL_ERROR_WANT_READ ? Clock::now() : Clock::time_point{};
    if (got > 0) {
      took(got);
      return true;  // an end or error found meanwhile is found again by the next read
    }
    if (err == SSL_ERROR_WANT_READ || err == SSL_ERROR_WANT_WRITE) return false;
    if (err == SSL_ERROR_ZERO_RETURN) {  // the peer's close_notify: its orderly end
      c.peer_closed = true;
      return false;
    }
    // EOF without close_notify, a reset, or a TLS error: the link was lost.
    const std::string why = ssl_reasons();
    if (c.opts.log) {
      c.opts.log->debug("{}: TLS link lost: {}", c.peer, why.empty() ? "connection closed" : why);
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
    if (c_->tls) return send_tls(msgs, count, extra, std::move(lock));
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

  // TLS: every frame is copied into the queue (TLS copies what it encrypts anyway) and
  // handed to TLS at once, as far as the socket takes it; the queue's bound applies to what
  // the socket has not taken, as without TLS.
  sdk::BatchSent send_tls(const std::string* msgs, std::size_t count, std::size_t extra,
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
      c.out.push_back(frame_of(msgs[k]));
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
      c_->tls_shutdown_locked();    // TLS: close_notify first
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
  std::shared_ptr<IoThread> io_;
};

class TcpListener : public sdk::Listener {
 public:
  TcpListener(int fd, std::string address, Options opts, std::shared_ptr<IoThread> io,
              SslCtxPtr tls_ctx = nullptr)
      : fd_(fd),
        address_(std::move(address)),
        opts_(std::move(opts)),
        io_(std::move(io)),
        tls_ctx_(std::move(tls_ctx)) {
    if (tls_ctx_) handshaker_ = std::thread([this] { handshake_loop(); });
  }
  ~TcpListener() override {
    close();
    ::close(fd_);
  }

  std::unique_ptr<sdk::Channel> accept(std::chrono::milliseconds timeout) override {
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

  std::string address() const override { return address_; }

  void close() override {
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

 private:
  // A TLS connection accepted, its handshake under way.
  struct Handshake {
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

  // TLS: a thread of the listener's own accepts connections and runs their handshakes,
  // many at once and none blocking, so that a handshake completes even while nobody waits
  // in accept() (a client in the same thread as the accepting host, a host that polls
  // accept between ticks). A failed handshake, or none within tls_handshake_ms, drops that
  // connection (logged); the others go on. Finished ones wait for accept(), at most
  // kMaxPendingHandshakes of them; beyond that, new connections wait in the backlog.
  std::unique_ptr<sdk::Channel> accept_tls(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(pending_mutex_);
    ready_cv_.wait_for(lock, timeout, [this] { return !ready_.empty() || closed_.load(); });
    if (closed_.load() || ready_.empty()) return nullptr;
    std::unique_ptr<sdk::Channel> ch = std::move(ready_.front());
    ready_.pop_front();
    return ch;
  }

  void handshake_loop() {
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

  static std::string plaintext_hint(const std::string& why) {
    for (const char* r :
         {"wrong version number", "http request", "packet length too long", "record layer failure",
          "unexpected eof", "closed the connection", "unknown protocol"}) {
      if (why.find(r) != std::string::npos) return " (not a TLS client? both ends need tls)";
    }
    return "";
  }

  void warn(const std::string& what) {
    if (opts_.log) opts_.log->warn("{}", what);
  }

  int fd_;
  std::string address_;
  Options opts_;
  std::shared_ptr<IoThread> io_;
  std::atomic<bool> closed_{false};
  SslCtxPtr tls_ctx_;  // null: plain tcp
  // TLS: channels whose handshake is done, for accept(); the thread that does handshakes.
  std::mutex pending_mutex_;
  std::condition_variable ready_cv_;
  std::deque<std::unique_ptr<sdk::Channel>> ready_;
  std::thread handshaker_;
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
        sdk::ParamSpec::boolean("tls", false)
            .describe("TLS (1.2 or later, 1.3 preferred) on every link; a tls:HOST:PORT "
                      "address asks for it on one"),
        sdk::ParamSpec::text("tls_cert", "")
            .describe("listener: its certificate chain (PEM file), needed to listen with TLS"),
        sdk::ParamSpec::text("tls_key", "")
            .describe("listener: the private key of tls_cert (PEM file; default: tls_cert's "
                      "file)"),
        sdk::ParamSpec::text("tls_ca", "")
            .describe("CA certificates (PEM file) that verify the peer: the listener's on a "
                      "client (default: the system's), the clients' with tls_verify_client"),
        sdk::ParamSpec::text("tls_client_cert", "")
            .describe("client: its certificate chain (PEM file), for mutual TLS"),
        sdk::ParamSpec::text("tls_client_key", "")
            .describe("client: the private key of tls_client_cert (PEM file; default: "
                      "tls_client_cert's file)"),
        sdk::ParamSpec::boolean("tls_verify_server", true)
            .describe("client: verify the listener's certificate chain and name (false: "
                      "encrypted but not authenticated)"),
        sdk::ParamSpec::boolean("tls_verify_client", false)
            .describe("listener: require a client certificate signed by tls_ca (mutual TLS)"),
        sdk::ParamSpec::text("tls_server_name", "")
            .describe("client: the name the listener's certificate must be for, sent as SNI "
                      "(default: the address's HOST)"),
        sdk::ParamSpec::integer("tls_handshake_ms", 5000)
            .range(1, 600000)
            .in("ms")
            .describe("listener: a connection without a finished handshake is dropped after "
                      "this long; also bounds a reconnect's handshake"),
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
    auto tls = std::make_shared<TlsOptions>();
    TlsOptions& t = *tls;
    auto file = [&](const char* name) { return ctx.resolve(params.get_string(name)).string(); };
    t.enabled = params.get_bool("tls");
    t.cert = file("tls_cert");
    t.key = file("tls_key");
    t.ca = file("tls_ca");
    t.client_cert = file("tls_client_cert");
    t.client_key = file("tls_client_key");
    t.verify_server = params.get_bool("tls_verify_server");
    t.verify_client = params.get_bool("tls_verify_client");
    t.server_name = params.get_string("tls_server_name");
    t.handshake = std::chrono::milliseconds(params.get_int("tls_handshake_ms"));
    if (!t.key.empty() && t.cert.empty()) {
      throw sdk::TransportError("tcp: tls_key is set without tls_cert (its certificate)");
    }
    if (!t.client_key.empty() && t.client_cert.empty()) {
      throw sdk::TransportError(
          "tcp: tls_client_key is set without tls_client_cert (its certificate)");
    }
    opts_.tls = std::move(tls);
  }

  std::unique_ptr<sdk::Listener> listen(const std::string& given) override {
    const Address a = parse_address(given);
    const bool tls = opts_.tls->enabled || a.tls;
    SslCtxPtr tls_ctx;
    if (tls) {
      tls_ctx = make_tls_context(*opts_.tls, true, given);
    } else {
      warn_if_plain(given);
    }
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
      const std::string address = describe(reinterpret_cast<sockaddr*>(&bound), tls);
      log().debug("listening on {}", address);
      return std::make_unique<TcpListener>(fd, address, opts_, io(), std::move(tls_ctx));
    }
    throw sdk::TransportError("cannot listen on tcp address '" + given + "': " + last);
  }

  std::unique_ptr<sdk::Channel> connect(const std::string& given,
                                        std::chrono::milliseconds timeout) override {
    const auto deadline = Clock::now() + timeout;
    const Address a = parse_address(given);
    if (!opts_.tls->enabled && !a.tls) {
      warn_if_plain(given);
      auto [fd, peer] = connect_socket(given, opts_, deadline);
      auto conn = std::make_shared<Conn>(fd, opts_, peer, given, true);
      return std::make_unique<TcpChannel>(std::move(conn), io());
    }
    // TLS: the certificates first (a bad file is an error before any network), then the
    // connection and the handshake, both within `timeout`.
    SslCtxPtr tls_ctx = make_tls_context(*opts_.tls, false, given);
    const std::string name = opts_.tls->server_name.empty() ? a.host : opts_.tls->server_name;
    auto [fd, peer] = connect_socket(given, opts_, deadline, true);
    SslPtr ssl;
    try {
      ssl = client_handshake(fd, *tls_ctx, *opts_.tls, name, peer, deadline, timeout);
    } catch (...) {
      ::close(fd);
      throw;
    }
    if (!opts_.tls->verify_server) {
      log().warn(
          "{}: tls_verify_server is false: the link is encrypted but the listener is "
          "not authenticated",
          peer);
    }
    log().debug("{}: TLS {}", peer, tls_summary(ssl.get()));
    auto conn = std::make_shared<Conn>(fd, opts_, peer, given, true, std::move(ssl));
    conn->tls_link->ctx = std::move(tls_ctx);
    conn->tls_link->name = name;
    return std::make_unique<TcpChannel>(std::move(conn), io());
  }

 private:
  // tls_* files named but TLS off: the link would go out in the clear, which is worth a
  // warning (tls: true, or a tls: address, turns it on).
  void warn_if_plain(const std::string& given) {
    if (opts_.tls->any_set()) {
      log().warn(
          "'{}': tls_* parameters are set but tls is false and the address is not "
          "tls:HOST:PORT; this link is NOT encrypted",
          given);
    }
  }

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
