#include "rhr/core/runtime/delayed_link.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rhr::core {

DelayedChannel::DelayedChannel(std::unique_ptr<sdk::Channel> inner, DelaySpec delay,
                               std::function<double()> now, std::uint64_t seed,
                               sdk::Version inner_interface)
    : inner_(std::move(inner)),
      delay_(delay),
      now_(std::move(now)),
      rng_(seed),
      inner_batches_(inner_interface.major > 1 ||
                     (inner_interface.major == 1 && inner_interface.minor >= 1)) {}

void DelayedChannel::hold_locked(const std::string& message) {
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
  if (observer_) observer_(message, t, release);
  pending_.push_back({release, message});
  pending_bytes_ += message.size();
}

bool DelayedChannel::has_room_locked(std::size_t bytes) const {
  return pending_.empty() ||
         static_cast<double>(pending_bytes_) + static_cast<double>(bytes) <= delay_.queue_bytes;
}

void DelayedChannel::observe(Observer observer) {
  std::lock_guard<std::mutex> lock(mutex_);
  observer_ = std::move(observer);
}

sdk::SendStatus DelayedChannel::send(const std::string& message) {
  return hold_and_pump(&message, 1).status;
}

sdk::BatchSent DelayedChannel::send_batch(const std::vector<std::string>& messages) {
  return hold_and_pump(messages.data(), messages.size());
}

sdk::BatchSent DelayedChannel::hold_and_pump(const std::string* messages, std::size_t count) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (close_requested_ || inner_closed_) return {0, sdk::SendStatus::Closed};
  // Without delay the messages go to the inner channel now, which says whether it is
  // closed; held ones need asking first (for a socket, a system call).
  const bool immediate = pending_.empty() && delay_.one_way_s == 0 && delay_.jitter_s == 0 &&
                         delay_.bandwidth_bps == 0;
  if (!immediate && !inner_->is_open()) return {0, sdk::SendStatus::Closed};
  if (!immediate) {
    pump_locked();  // what is due leaves first and makes room
    if (inner_closed_) return {0, sdk::SendStatus::Closed};
  }
  std::size_t taken = 0;
  // Without delay nothing stays held, so only a held queue is bounded.
  while (taken < count && (immediate || has_room_locked(messages[taken].size()))) {
    hold_locked(messages[taken++]);
  }
  const std::size_t handed = pump_locked();
  if (immediate && inner_closed_) return {handed, sdk::SendStatus::Closed};
  if (inner_closed_ && taken == 0) return {0, sdk::SendStatus::Closed};
  return {taken, taken == count ? sdk::SendStatus::Sent : sdk::SendStatus::Full};
}

int DelayedChannel::wait_handle() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return inner_batches_ ? inner_->wait_handle() : -1;
}

void DelayedChannel::pump() {
  std::lock_guard<std::mutex> lock(mutex_);
  pump_locked();
}

std::size_t DelayedChannel::pump_locked() {
  // A nanosecond of slack: clock times are step multiples in floating point, and 2.6 + 0.2
  // must be due at the tick that reads 2.8.
  const double t = now_() + 1e-9;
  if (inner_batches_) {
    // Everything due in one batch, so the inner transport can write it at once.
    std::size_t n = 0;
    while (n < pending_.size() && pending_[n].release_s <= t) ++n;
    if (n > 1) {
      due_.clear();
      for (std::size_t i = 0; i < n; ++i) due_.push_back(std::move(pending_[i].message));
      sdk::BatchSent r;
      try {
        r = inner_->send_batch(due_);
      } catch (...) {
        // The inner channel refused a message outright (too long, a line break in a line
        // link) before sending any (Channel::send_batch): back in order, and one at a time
        // below, which drops only that message.
        for (std::size_t i = 0; i < n; ++i) pending_[i].message = std::move(due_[i]);
        due_.clear();
        return pump_one_by_one_locked(t);
      }
      if (r.status == sdk::SendStatus::Closed) {
        pending_.clear();  // the peer is gone; nothing in flight can arrive any more
        pending_bytes_ = 0;
        inner_closed_ = true;
      } else {
        // What the peer refused (Full) waits for the next pump, in order.
        for (std::size_t i = r.sent; i < n; ++i) pending_[i].message = std::move(due_[i]);
        for (std::size_t i = 0; i < r.sent; ++i) pending_bytes_ -= due_[i].size();
        pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(r.sent));
      }
      due_.clear();
      if (close_requested_ && pending_.empty()) inner_->close();
      return r.sent;
    }
  }
  return pump_one_by_one_locked(t);
}

std::size_t DelayedChannel::pump_one_by_one_locked(double t) {
  std::size_t handed = 0;
  while (!pending_.empty() && pending_.front().release_s <= t) {
    sdk::SendStatus st;
    try {
      st = inner_->send(pending_.front().message);
    } catch (...) {
      // Dropped, as send() itself would have refused it: the rest still goes.
      pending_bytes_ -= pending_.front().message.size();
      pending_.pop_front();
      throw;
    }
    if (st == sdk::SendStatus::Full) break;  // the peer is slow: retry on the next pump
    if (st == sdk::SendStatus::Closed) {
      pending_.clear();  // the peer is gone; nothing in flight can arrive any more
      pending_bytes_ = 0;
      inner_closed_ = true;
      break;
    }
    pending_bytes_ -= pending_.front().message.size();
    pending_.pop_front();
    ++handed;
  }
  if (close_requested_ && pending_.empty()) inner_->close();
  return handed;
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
  if (!valid(delay.queue_bytes) || delay.queue_bytes < 1) {
    throw std::invalid_argument("delay queue_bytes must be finite and >= 1");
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

std::size_t DelayedChannel::in_flight_bytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pending_bytes_;
}

}  // namespace rhr::core
