#pragma once
// The sockets of tcp links: their options, their blocking mode and a client's connect.
#include <string>
#include <utility>

#include "options.hpp"

namespace rhr::plugins::tcp {

/// Sets a link's socket options: TCP_NODELAY (`nodelay`) and the keepalive probes and user
/// timeout that drop a half-open link within about `keepalive_s`.
void tune(int fd, const Options& o);

/// A link's socket blocks in recv for at most kWakeSlice, so a receive that waits long can
/// wait in recv itself (one system call for the wait and the read) and still sees a close()
/// from another thread within kWakeSlice; every other call on it passes MSG_DONTWAIT.
void block_in_slices(int fd);

/// Connects within the deadline, retrying while nobody listens yet. Returns the socket and
/// the peer's description; throws TransportError when the deadline passes. A socket for TLS
/// stays non-blocking.
std::pair<int, std::string> connect_socket(const std::string& given, const Options& opts,
                                           Clock::time_point deadline, bool tls = false);

}  // namespace rhr::plugins::tcp
