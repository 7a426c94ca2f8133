#pragma once
// A tcp link as the SDK's Channel: the caller's fast path (send writes straight to the
// socket, receive polls and reads it) and a client's reconnect.
#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "connection.hpp"
#include "io_thread.hpp"
#include "rhr/sdk/transport.hpp"

namespace rhr::plugins::tcp {

/// One end of an open link; `io` takes over what the caller's thread cannot finish.
class TcpChannel : public sdk::Channel {
 public:
  TcpChannel(std::shared_ptr<Conn> conn, std::shared_ptr<IoThread> io);
  ~TcpChannel() override;

  sdk::SendStatus send(const std::string& message) override;
  sdk::BatchSent send_batch(const std::vector<std::string>& messages) override;
  sdk::Received receive(std::chrono::milliseconds timeout) override;
  void close() override;
  bool is_open() const override;
  std::string peer() const override;
  int wait_handle() const override;

 private:
  sdk::BatchSent send_frames(const std::string* msgs, std::size_t count);
  sdk::BatchSent send_tls(const std::string* msgs, std::size_t count, std::size_t extra,
                          std::unique_lock<std::mutex> lock);
  bool drive_reconnect(std::chrono::milliseconds budget);

  std::shared_ptr<Conn> c_;
  std::shared_ptr<IoThread> io_;
};

}  // namespace rhr::plugins::tcp
