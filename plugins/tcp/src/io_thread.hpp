#pragma once
// The background thread of a tcp transport: it flushes what a link's caller could not
// write at once and finishes the orderly close of links their caller has closed.
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "connection.hpp"

namespace rhr::plugins::tcp {

/// One per transport instance, started by the first link handed to it; it lets a link go
/// once the link has nothing left for it to do.
class IoThread {
 public:
  /// Throws sdk::TransportError when its wake-up descriptor cannot be made.
  IoThread();
  ~IoThread();
  IoThread(const IoThread&) = delete;
  IoThread& operator=(const IoThread&) = delete;

  /// Takes over a connection that has output to flush or a close to finish.
  void watch(const std::shared_ptr<Conn>& c);

 private:
  void wake();
  void run();

  int wake_fd_ = -1;
  std::mutex mutex_;
  bool stop_ = false;
  std::vector<std::shared_ptr<Conn>> conns_;  // handed over, not yet picked up
  std::thread thread_;
};

}  // namespace rhr::plugins::tcp
