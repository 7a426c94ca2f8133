#include "address.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>

#include <cstring>

#include "rhr/sdk/transport.hpp"

namespace rhr::plugins::tcp {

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

std::string describe(const sockaddr* sa, bool tls) {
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

}  // namespace rhr::plugins::tcp
