#include "rhr/core/runtime/delayed_link.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rhr::core {

DelayedChannel::DelayedChannel(std::unique_ptr<sdk::Channel> inner, DelaySpec delay,
                               std::function<double()> now, std::uint64_t seed)
    : inner_(std::move(inner)), delay_(delay), now_(std::move(now)), rng_(seed) {}

sdk::SendStatus DelayedChannel::send(const std::string& message) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (close_requested_ || !inner_->is_open()) return sdk::SendStatus::Closed;
    const double t = now_();
    double serialise = 0;
    if (delay_.bandwidth_bps > 0) {
      serialise = static_cast<double>(message.size() + 1) * 8.0 / delay_.bandwidth_bps;
    }
    const double start = std::max(t, link_free_s_);
    link_free_s_ = start + serialise;
    double jitter = 0;
    if (delay_.jitter_s > 0) {
      jitter = std::uniform_real_distribution<double>(0.0, delay_.jitter_s)(rng_);
    }
    // Jitter delays a message but never lets it overtake the one before.
    const double release = std::max(last_release_s_, link_free_s_ + delay_.one_way_s + jitter);
    last_release_s_ = release;
    pending_.push_back({release, message});
  }
  pump();
  return sdk::SendStatus::Sent;
}

void DelayedChannel::pump() {
  std::lock_guard<std::mutex> lock(mutex_);
  // A nanosecond of slack: clock times are step multiples in floating point, and 2.6 + 0.2
  // must be due at the tick that reads 2.8.
  const double t = now_() + 1e-9;
  while (!pending_.empty() && pending_.front().release_s <= t) {
    const sdk::SendStatus st = inner_->send(pending_.front().message);
    if (st == sdk::SendStatus::Full) break;  // the peer is slow: retry on the next pump
    if (st == sdk::SendStatus::Closed) {
      pending_.clear();  // the peer is gone; nothing in flight can arrive any more
      break;
    }
    pending_.pop_front();
  }
  if (close_requested_ && pending_.empty()) inner_->close();
}

sdk::Received DelayedChannel::receive(std::chrono::milliseconds timeout) {
  pump();
  return inner_->receive(timeout);
}

void DelayedChannel::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    close_requested_ = true;  // what is in flight still arrives, as on a real link
  }
  pump();
}

bool DelayedChannel::is_open() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return !close_requested_ && inner_->is_open();
}

std::string DelayedChannel::peer() const { return inner_->peer() + " (delayed)"; }

void DelayedChannel::set_delay(const DelaySpec& delay) {
  auto valid = [](double v) { return std::isfinite(v) && v >= 0; };
  if (!valid(delay.one_way_s) || !valid(delay.jitter_s) || !valid(delay.bandwidth_bps)) {
    throw std::invalid_argument("delay figures must be finite and >= 0");
  }
  std::lock_guard<std::mutex> lock(mutex_);
  delay_ = delay;
}

DelaySpec DelayedChannel::delay() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return delay_;
}

std::size_t DelayedChannel::in_flight() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pending_.size();
}

}  // namespace rhr::core
