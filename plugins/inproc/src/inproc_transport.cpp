// The in-process transport: links between roles of one process, through bounded queues.
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <thread>

#include "rhr/sdk/plugin.hpp"
#include "rhr/sdk/transport.hpp"

namespace rhr::plugins {

namespace {

using namespace std::chrono_literals;

// Both directions of one connection, behind one lock.
struct Pipe {
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::string> queue[2];  // queue[i]: messages waiting for end i
  std::size_t bytes[2] = {0, 0};
  bool closed = false;
  std::size_t capacity_messages = 0;
  std::size_t capacity_bytes = 0;
};

class InprocChannel : public sdk::Channel {
 public:
  InprocChannel(std::shared_ptr<Pipe> pipe, int side, std::string peer)
      : pipe_(std::move(pipe)), side_(side), peer_(std::move(peer)) {}
  ~InprocChannel() override { close(); }

  sdk::SendStatus send(const std::string& message) override {
    std::lock_guard<std::mutex> lock(pipe_->mutex);
    if (pipe_->closed) return sdk::SendStatus::Closed;
    const int other = 1 - side_;
    if (pipe_->queue[other].size() >= pipe_->capacity_messages ||
        pipe_->bytes[other] + message.size() > pipe_->capacity_bytes) {
      return sdk::SendStatus::Full;
    }
    pipe_->queue[other].push_back(message);
    pipe_->bytes[other] += message.size();
    pipe_->changed.notify_all();
    return sdk::SendStatus::Sent;
  }

  sdk::Received receive(std::chrono::milliseconds timeout) override {
    std::unique_lock<std::mutex> lock(pipe_->mutex);
    auto& q = pipe_->queue[side_];
    if (q.empty() && !pipe_->closed && timeout.count() > 0) {
      pipe_->changed.wait_for(lock, timeout, [&] { return !q.empty() || pipe_->closed; });
    }
    sdk::Received r;
    if (!q.empty()) {
      r.status = sdk::Received::Message;
      r.message = std::move(q.front());
      q.pop_front();
      pipe_->bytes[side_] -= r.message.size();
    } else {
      r.status = pipe_->closed ? sdk::Received::Closed : sdk::Received::Timeout;
    }
    return r;
  }

  void close() override {
    std::lock_guard<std::mutex> lock(pipe_->mutex);
    pipe_->closed = true;
    pipe_->changed.notify_all();
  }

  bool is_open() const override {
    std::lock_guard<std::mutex> lock(pipe_->mutex);
    return !pipe_->closed;
  }

  std::string peer() const override { return peer_; }

 private:
  std::shared_ptr<Pipe> pipe_;
  int side_;
  std::string peer_;
};

struct Endpoint {
  std::mutex mutex;
  std::condition_variable arrived;
  std::deque<std::unique_ptr<sdk::Channel>> pending;
  bool closed = false;
  std::size_t connections = 0;
};

class InprocListener : public sdk::Listener {
 public:
  InprocListener(std::shared_ptr<Endpoint> ep, std::string address, std::function<void()> on_close)
      : ep_(std::move(ep)), address_(std::move(address)), on_close_(std::move(on_close)) {}
  ~InprocListener() override { close(); }

  std::unique_ptr<sdk::Channel> accept(std::chrono::milliseconds timeout) override {
    std::unique_lock<std::mutex> lock(ep_->mutex);
    if (ep_->pending.empty() && !ep_->closed && timeout.count() > 0) {
      ep_->arrived.wait_for(lock, timeout, [&] { return !ep_->pending.empty() || ep_->closed; });
    }
    if (ep_->pending.empty()) return nullptr;
    auto ch = std::move(ep_->pending.front());
    ep_->pending.pop_front();
    return ch;
  }

  std::string address() const override { return "inproc:" + address_; }

  void close() override {
    {
      std::lock_guard<std::mutex> lock(ep_->mutex);
      if (ep_->closed) return;
      ep_->closed = true;
      ep_->pending.clear();
      ep_->arrived.notify_all();
    }
    if (on_close_) on_close_();
  }

 private:
  std::shared_ptr<Endpoint> ep_;
  std::string address_;
  std::function<void()> on_close_;
};

}  // namespace

/// See README.md. Addresses are free names; every instance has its own namespace of
/// addresses, so the runtime's one instance per link keeps links apart.
class InprocTransport : public sdk::Transport {
 public:
  static std::vector<sdk::ParamSpec> parameters() {
    return {
        sdk::ParamSpec::integer("capacity_messages", 4096)
            .range(1, 1 << 24)
            .describe("messages a direction holds before send reports Full"),
        sdk::ParamSpec::integer("capacity_bytes", 64 << 20)
            .range(1, 1LL << 34)
            .in("B")
            .describe("bytes a direction holds before send reports Full"),
    };
  }

  void configure(const sdk::ComponentContext& ctx, const sdk::Params& params) override {
    Transport::configure(ctx, params);
    capacity_messages_ = static_cast<std::size_t>(params.get_int("capacity_messages"));
    capacity_bytes_ = static_cast<std::size_t>(params.get_int("capacity_bytes"));
  }

  std::unique_ptr<sdk::Listener> listen(const std::string& given) override {
    const std::string address = normalise(given);
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = endpoints_.find(address);
    if (it != endpoints_.end()) {
      throw sdk::TransportError("inproc address '" + address + "' is already listened on");
    }
    auto ep = std::make_shared<Endpoint>();
    endpoints_[address] = ep;
    return std::make_unique<InprocListener>(ep, address, [this, address] {
      std::lock_guard<std::mutex> l(mutex_);
      endpoints_.erase(address);
    });
  }

  std::unique_ptr<sdk::Channel> connect(const std::string& given,
                                        std::chrono::milliseconds timeout) override {
    const std::string address = normalise(given);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::shared_ptr<Endpoint> ep;
    while (true) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        auto it = endpoints_.find(address);
        if (it != endpoints_.end()) ep = it->second;
      }
      if (ep || std::chrono::steady_clock::now() >= deadline) break;
      std::this_thread::sleep_for(1ms);
    }
    if (!ep) {
      throw sdk::TransportError("nobody listens on inproc address '" + address +
                                "' in this process");
    }
    auto pipe = std::make_shared<Pipe>();
    pipe->capacity_messages = capacity_messages_;
    pipe->capacity_bytes = capacity_bytes_;
    std::lock_guard<std::mutex> lock(ep->mutex);
    if (ep->closed) throw sdk::TransportError("inproc address '" + address + "' was closed");
    const std::string n = std::to_string(++ep->connections);
    ep->pending.push_back(
        std::make_unique<InprocChannel>(pipe, 0, "inproc:" + address + "#client" + n));
    ep->arrived.notify_all();
    return std::make_unique<InprocChannel>(pipe, 1, "inproc:" + address);
  }

 private:
  // "name" and "inproc:name" (what Listener::address() reports) are the same address.
  static std::string normalise(const std::string& given) {
    const std::string prefix = "inproc:";
    std::string address = given.rfind(prefix, 0) == 0 ? given.substr(prefix.size()) : given;
    if (address.empty() || address.size() > 256) {
      throw sdk::TransportError("inproc address '" + given + "' must be 1 to 256 characters");
    }
    return address;
  }

  std::size_t capacity_messages_ = 4096;
  std::size_t capacity_bytes_ = 64u << 20;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Endpoint>> endpoints_;
};

}  // namespace rhr::plugins

RHR_REGISTER_COMPONENT(rhr::plugins::InprocTransport, inproc, RHR_PLUGIN_VERSION)
