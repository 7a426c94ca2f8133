#include "tcp_transport.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "address.hpp"
#include "channel.hpp"
#include "connection.hpp"
#include "io_thread.hpp"
#include "listener.hpp"
#include "sockets.hpp"
#include "tls.hpp"

namespace rhr::plugins {

using namespace tcp;

std::vector<sdk::ParamSpec> TcpTransport::parameters() {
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

namespace {

// The tls_* parameters, with files resolved against the graph's directory.
TlsOptions tls_options(const sdk::ComponentContext& ctx, const sdk::Params& params) {
  TlsOptions t;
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
  return t;
}

// A key named without its certificate: the parameter at fault, or null.
const char* unpaired_key(const TlsOptions& t) {
  if (!t.key.empty() && t.cert.empty()) return "tls_key";
  if (!t.client_key.empty() && t.client_cert.empty()) return "tls_client_key";
  return nullptr;
}

std::string unpaired_message(const char* key) {
  return std::string("tcp: ") + key + " is set without " +
         (std::strcmp(key, "tls_key") == 0 ? "tls_cert" : "tls_client_cert") + " (its certificate)";
}

}  // namespace

void TcpTransport::validate(const sdk::Params& params, sdk::ValidationContext& v) {
  const TlsOptions t = tls_options(v.component, params);
  if (const char* key = unpaired_key(t)) {
    v.error(key, unpaired_message(key));
    return;
  }
  // Building the TLS context reads and checks every file the link would use; it opens no
  // socket. Once per side, as listen() and connect() would.
  bool checked[2] = {false, false};
  for (std::size_t i = 0; i < v.endpoints.size(); ++i) {
    const auto& e = v.endpoints[i];
    try {
      const Address a = parse_address(e.address);
      const bool server = e.use == sdk::ValidationContext::Use::Listen;
      if ((t.enabled || a.tls) && !checked[server]) {
        checked[server] = true;
        make_tls_context(t, server, e.address);
      }
    } catch (const sdk::TransportError& err) {
      v.endpoint_error(i, err.what());
    }
  }
}

void TcpTransport::configure(const sdk::ComponentContext& ctx, const sdk::Params& params) {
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
  auto tls = std::make_shared<TlsOptions>(tls_options(ctx, params));
  if (const char* key = unpaired_key(*tls)) throw sdk::TransportError(unpaired_message(key));
  opts_.tls = std::move(tls);
}

std::unique_ptr<sdk::Listener> TcpTransport::listen(const std::string& given) {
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

std::unique_ptr<sdk::Channel> TcpTransport::connect(const std::string& given,
                                                    std::chrono::milliseconds timeout) {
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

void TcpTransport::warn_if_plain(const std::string& given) {
  if (opts_.tls->any_set()) {
    log().warn(
        "'{}': tls_* parameters are set but tls is false and the address is not "
        "tls:HOST:PORT; this link is NOT encrypted",
        given);
  }
}

std::shared_ptr<IoThread> TcpTransport::io() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!io_) io_ = std::make_shared<IoThread>();
  return io_;
}

}  // namespace rhr::plugins
