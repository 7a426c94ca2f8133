#pragma once
// What every part of the tcp transport reads: its parameters as configured, the clock and
// the slice a blocked wait is cut into.
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace rhr::plugins::tcp {

using Clock = std::chrono::steady_clock;

/// A blocked wait re-checks close() at least this often.
constexpr auto kWakeSlice = std::chrono::milliseconds(50);

/// How messages are cut out of the byte stream (the `framing` parameter).
enum class Framing { Length, Line };

/// The tls_* parameters, with file names resolved against the graph's directory.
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
  /// Whether any certificate, key, CA or server name is named.
  bool any_set() const {
    return !cert.empty() || !key.empty() || !client_cert.empty() || !client_key.empty() ||
           !ca.empty() || !server_name.empty();
  }
};

/// The transport's parameters, copied into each of its listeners and links.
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

/// The text of errno value `e`.
inline std::string errno_text(int e) { return std::strerror(e); }

/// Milliseconds left until `deadline`, 0 once it has passed.
inline int remaining_ms(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return static_cast<int>(std::max<std::int64_t>(0, left.count()));
}

}  // namespace rhr::plugins::tcp
