#pragma once
// A tcp listener: accepts links, and with TLS runs their handshakes on a thread of its own.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "io_thread.hpp"
#include "options.hpp"
#include "rhr/sdk/transport.hpp"
#include "tls.hpp"

namespace rhr::plugins::tcp {

/// Listens on the bound, listening, non-blocking socket `fd` (owned from now on), which
/// `address` describes; with `tls_ctx` every accepted link runs TLS with it.
class TcpListener : public sdk::Listener {
 public:
  TcpListener(int fd, std::string address, Options opts, std::shared_ptr<IoThread> io,
              SslCtxPtr tls_ctx = nullptr);
  ~TcpListener() override;

  std::unique_ptr<sdk::Channel> accept(std::chrono::milliseconds timeout) override;
  std::string address() const override;
  void close() override;

 private:
  struct Handshake;

  std::unique_ptr<sdk::Channel> accept_tls(std::chrono::milliseconds timeout);
  void handshake_loop();
  void warn(const std::string& what);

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

}  // namespace rhr::plugins::tcp
