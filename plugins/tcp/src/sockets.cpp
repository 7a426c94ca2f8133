#include "sockets.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <thread>
#include <vector>

#include "address.hpp"
#include "rhr/sdk/transport.hpp"

namespace rhr::plugins::tcp {

using namespace std::chrono_literals;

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

void block_in_slices(int fd) {
  const int flags = fcntl(fd, F_GETFL);
  if (flags >= 0 && (flags & O_NONBLOCK)) fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  timeval tv{};
  tv.tv_usec = static_cast<suseconds_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(kWakeSlice).count());
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
}

// stays non-blocking.
std::pair<int, std::string> connect_socket(const std::string& given, const Options& opts,
                                           Clock::time_point deadline, bool tls) {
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

}  // namespace rhr::plugins::tcp
