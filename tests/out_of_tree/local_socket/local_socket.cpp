// Links between processes of one host over Unix sockets of Linux's abstract namespace
// (no file to clean up). SOCK_SEQPACKET keeps message boundaries and order; each message
// goes with one leading byte, so that an empty message is not taken for the end.
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "rhr/sdk/plugin.hpp"
#include "rhr/sdk/transport.hpp"

namespace sdk = rhr::sdk;

namespace {

constexpr std::size_t kMaxMessage = 200 * 1024;  // below the default socket buffer

// The socket address of a name: "\0rhr-local/<name>".
sockaddr_un address_of(const std::string& name, socklen_t* length) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  const std::string path = std::string(1, '\0') + "rhr-local/" + name;
  if (name.empty() || path.size() > sizeof a.sun_path) {
    throw sdk::TransportError("local address '" + name + "': 1 to 90 characters");
  }
  std::memcpy(a.sun_path, path.data(), path.size());
  *length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + path.size());
  return a;
}

// Waits up to `timeout` for `fd` to be readable.
bool readable(int fd, std::chrono::milliseconds timeout) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, static_cast<int>(timeout.count())) > 0;
}

class LocalChannel : public sdk::Channel {
 public:
  LocalChannel(int fd, std::string peer) : fd_(fd), peer_(std::move(peer)) {}
  ~LocalChannel() override {
    close();
    ::close(fd_);
  }

  sdk::SendStatus send(const std::string& message) override {
    if (message.size() > kMaxMessage) throw std::invalid_argument("message above 200 KiB");
    if (closed_) return sdk::SendStatus::Closed;
    const std::string framed = "m" + message;
    if (::send(fd_, framed.data(), framed.size(), MSG_DONTWAIT | MSG_NOSIGNAL) >= 0) {
      return sdk::SendStatus::Sent;
    }
    if (errno == EAGAIN || errno == EWOULDBLOCK) return sdk::SendStatus::Full;
    closed_ = true;  // EPIPE, ECONNRESET: the peer is gone
    return sdk::SendStatus::Closed;
  }

  sdk::Received receive(std::chrono::milliseconds timeout) override {
    sdk::Received r;
    if (closed_ || !readable(fd_, timeout)) {
      r.status = closed_ ? sdk::Received::Closed : sdk::Received::Timeout;
      return r;
    }
    std::string buffer(kMaxMessage + 1, '\0');
    const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT);
    if (n > 0) {
      r.status = sdk::Received::Message;
      r.message = buffer.substr(1, static_cast<std::size_t>(n) - 1);
    } else if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      r.status = sdk::Received::Timeout;
    } else {  // 0: the peer closed, and everything it sent has been read
      closed_ = true;
      r.status = sdk::Received::Closed;
    }
    return r;
  }

  // Any thread: shutdown() wakes a receive() waiting in poll(); the descriptor stays
  // open until the channel goes.
  void close() override {
    if (!closed_.exchange(true)) ::shutdown(fd_, SHUT_RDWR);
  }
  bool is_open() const override { return !closed_; }
  std::string peer() const override { return peer_; }
  int wait_handle() const override { return fd_; }

 private:
  int fd_;
  std::string peer_;
  std::atomic<bool> closed_{false};
};

class LocalListener : public sdk::Listener {
 public:
  LocalListener(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  ~LocalListener() override { close(); }

  std::unique_ptr<sdk::Channel> accept(std::chrono::milliseconds timeout) override {
    if (fd_ < 0 || !readable(fd_, timeout)) return nullptr;
    const int fd = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) return nullptr;
    return std::make_unique<LocalChannel>(fd, "local:" + name_ + " (accepted)");
  }
  std::string address() const override { return name_; }
  void close() override {
    if (fd_ >= 0) ::close(fd_);  // frees the name
    fd_ = -1;
  }

 private:
  int fd_;
  std::string name_;
};

int local_socket() {
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (fd < 0) throw sdk::TransportError(std::string("socket: ") + std::strerror(errno));
  return fd;
}

}  // namespace

class LocalSocketTransport : public sdk::Transport {
 public:
  static std::vector<sdk::ParamSpec> parameters() { return {}; }  // none

  std::unique_ptr<sdk::Listener> listen(const std::string& address) override {
    socklen_t length = 0;
    const sockaddr_un a = address_of(address, &length);
    const int fd = local_socket();
    if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), length) != 0 || ::listen(fd, 16) != 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw sdk::TransportError("cannot listen on local '" + address + "': " + why);
    }
    return std::make_unique<LocalListener>(fd, address);
  }

  // A Unix socket connects at once or not at all, so the timeout is not needed.
  std::unique_ptr<sdk::Channel> connect(const std::string& address,
                                        std::chrono::milliseconds) override {
    socklen_t length = 0;
    const sockaddr_un a = address_of(address, &length);
    const int fd = local_socket();
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), length) != 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw sdk::TransportError("cannot connect to local '" + address + "': " + why);
    }
    return std::make_unique<LocalChannel>(fd, "local:" + address);
  }
};

RHR_REGISTER_COMPONENT(LocalSocketTransport, local_socket, RHR_PLUGIN_VERSION)
