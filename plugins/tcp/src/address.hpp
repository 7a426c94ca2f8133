#pragma once
// tcp and tls addresses: parsing, resolving, and the form a socket address is reported in.
#include <sys/socket.h>

#include <string>
#include <vector>

namespace rhr::plugins::tcp {

/// "tcp:HOST:PORT", "tcp://HOST:PORT" or "HOST:PORT"; HOST may be [v6]. "tls:HOST:PORT" and
/// "tls://HOST:PORT" are the same with TLS.
struct Address {
  std::string host;
  std::string port;
  bool tls = false;
};

/// Parses `given`; throws sdk::TransportError when it is not one of Address's forms.
Address parse_address(const std::string& given);

/// The socket addresses `a` resolves to (`passive`: to listen on; "*" or an empty HOST is
/// every interface), with their lengths appended to `lengths`. Throws sdk::TransportError,
/// naming `given`, when it does not resolve.
std::vector<sockaddr_storage> resolve(const Address& a, bool passive, const std::string& given,
                                      std::vector<socklen_t>* lengths);

/// "tcp:HOST:PORT" (or "tls:HOST:PORT") of a socket address.
std::string describe(const sockaddr* sa, bool tls = false);

}  // namespace rhr::plugins::tcp
