#pragma once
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
//
// The parts, each in src/: address (parsing and resolving addresses), sockets (socket
// options and a client's connect), tls (OpenSSL contexts and handshakes), connection (one
// link's shared state, output queue and framing), io_thread, channel (the caller's side of
// a link, and a client's reconnect) and listener; tcp_plugin.cpp registers the component.

#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "options.hpp"
#include "rhr/sdk/transport.hpp"

namespace rhr::plugins {

namespace tcp {
class IoThread;
}

/// See README.md.
class TcpTransport : public sdk::Transport {
 public:
  /// The parameters README.md lists.
  static std::vector<sdk::ParamSpec> parameters();
  /// What configure(), listen() and connect() would refuse, found without a socket: each
  /// address's form (tcp:HOST:PORT, port range), and with TLS the certificate, key and CA
  /// files (present, regular, usable PEM, key matching its certificate).
  static void validate(const sdk::Params& params, sdk::ValidationContext& v);

  void configure(const sdk::ComponentContext& ctx, const sdk::Params& params) override;
  std::unique_ptr<sdk::Listener> listen(const std::string& given) override;
  std::unique_ptr<sdk::Channel> connect(const std::string& given,
                                        std::chrono::milliseconds timeout) override;

 private:
  // tls_* files named but TLS off: the link would go out in the clear, which is worth a
  // warning (tls: true, or a tls: address, turns it on).
  void warn_if_plain(const std::string& given);
  std::shared_ptr<tcp::IoThread> io();

  tcp::Options opts_;
  std::mutex mutex_;
  std::shared_ptr<tcp::IoThread> io_;
};

}  // namespace rhr::plugins
