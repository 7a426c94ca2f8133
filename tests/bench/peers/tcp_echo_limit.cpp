// Benchmark peer: the floor for a line protocol on loopback. A thread echoes what it reads
// over blocking TCP with TCP_NODELAY, and the main thread times 50,000 round trips of one
// RCP-sized line, one at a time.
//   rhr_peer_tcp_echo_limit
// Prints one JSON line: {"peer":"c-tcp-echo","rtt_us_p50","rtt_us_p99","lines_per_s_serial"}.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <vector>

namespace {

constexpr int kRoundTrips = 50000;
constexpr char kLine[] = "MOVE WALKING FORWARD 3 STEPS\n";

[[noreturn]] void fail(const char* what) {
  std::perror(what);
  std::exit(1);
}

void set_no_delay(int fd) {
  const int on = 1;
  if (::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on) != 0) fail("TCP_NODELAY");
}

sockaddr* as_sockaddr(sockaddr_in& address) { return reinterpret_cast<sockaddr*>(&address); }

void echo_until_closed(int listener) {
  const int fd = ::accept(listener, nullptr, nullptr);
  if (fd < 0) fail("accept");
  set_no_delay(fd);
  char buffer[256];
  for (;;) {
    const ssize_t got = ::read(fd, buffer, sizeof buffer);
    if (got <= 0) break;
    if (::write(fd, buffer, static_cast<std::size_t>(got)) != got) break;
  }
  ::close(fd);
}

}  // namespace

int main() {
  const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
  if (listener < 0) fail("socket");
  const int on = 1;
  ::setsockopt(listener, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;  // any free port
  socklen_t length = sizeof address;
  if (::bind(listener, as_sockaddr(address), sizeof address) != 0) fail("bind");
  if (::listen(listener, 1) != 0) fail("listen");
  if (::getsockname(listener, as_sockaddr(address), &length) != 0) fail("getsockname");
  std::thread echo(echo_until_closed, listener);

  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) fail("socket");
  if (::connect(fd, as_sockaddr(address), sizeof address) != 0) fail("connect");
  set_no_delay(fd);
  const std::size_t line_bytes = std::strlen(kLine);
  char reply[256];
  std::vector<double> micros;
  micros.reserve(kRoundTrips);
  for (int i = 0; i < kRoundTrips; ++i) {
    const auto start = std::chrono::steady_clock::now();
    if (::write(fd, kLine, line_bytes) != static_cast<ssize_t>(line_bytes)) fail("write");
    std::size_t received = 0;
    while (received < line_bytes) {
      const ssize_t got = ::read(fd, reply + received, sizeof reply - received);
      if (got <= 0) fail("read");
      received += static_cast<std::size_t>(got);
    }
    micros.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
            .count());
  }
  ::close(fd);
  echo.join();
  ::close(listener);

  std::sort(micros.begin(), micros.end());
  const double p50 = micros[micros.size() / 2];
  const double p99 = micros[micros.size() * 99 / 100];
  std::printf(
      "{\"peer\":\"c-tcp-echo\",\"rtt_us_p50\":%.1f,\"rtt_us_p99\":%.1f,"
      "\"lines_per_s_serial\":%.0f}\n",
      p50, p99, 1e6 / p50);
  return 0;
}
