#pragma once
/// @file
/// The delay stage of a link (seed §3.3.1): one-way delay, jitter and bandwidth, on the
/// run's clock, so a Mars delay on the simulated clock costs no wall time.

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <random>

#include "rhr/core/graph/graph.hpp"
#include "rhr/sdk/transport.hpp"

namespace rhr::core {

/// Wraps a Channel: each message sent is held until `now() >= sent + one_way + jitter +
/// (size + 1) × 8 / bandwidth` (the +1 is the line's terminator), and messages never
/// overtake each other; a message waits for the one before it to finish sending. Both directions of
/// a link wrap their own end, so each direction is delayed once. The delay can change while
/// running; messages already in flight keep their release time. What is in flight is
/// bounded by `DelaySpec::queue_bytes`: beyond it `send` reports Full, so a sender that
/// outpaces the link's bandwidth is pushed back, never buffered without bound.
class DelayedChannel : public sdk::Channel {
 public:
  /// `inner_interface`: the interface version the inner channel's transport was built
  /// against; below 1.1 its send_batch and wait_handle are not called.
  DelayedChannel(std::unique_ptr<sdk::Channel> inner, DelaySpec delay, std::function<double()> now,
                 std::uint64_t seed,
                 sdk::Version inner_interface = sdk::Transport::interface_version);

  sdk::SendStatus send(const std::string& message) override;
  /// Holds each message as send() does; those due go to the inner channel in one batch.
  /// Stops at the first message beyond `queue_bytes` (status Full, `sent` those taken).
  sdk::BatchSent send_batch(const std::vector<std::string>& messages) override;
  /// The inner channel's (what arrives is not delayed on this end).
  int wait_handle() const override;
  sdk::Received receive(std::chrono::milliseconds timeout) override;
  void close() override;
  bool is_open() const override;
  std::string peer() const override;

  /// Throws std::invalid_argument for negative or non-finite figures, or queue_bytes < 1.
  /// A smaller queue_bytes than what is in flight refuses new messages until it drains.
  void set_delay(const DelaySpec& delay);
  DelaySpec delay() const;
  /// Messages sent but not yet released to the inner channel.
  std::size_t in_flight() const;
  /// Their bytes.
  std::size_t in_flight_bytes() const;
  /// Releases every message whose time has come; called by send/receive and each tick.
  void pump();

  /// Called for each message taken, with the clock time it was sent and the time it will
  /// leave the delay stage (the run report's message records). It runs under the
  /// channel's lock: it must be quick and must not call the channel.
  using Observer = std::function<void(const std::string& message, double sent_s, double release_s)>;
  void observe(Observer observer);

 private:
  struct Pending {
    double release_s;
    std::string message;
  };
  sdk::BatchSent hold_and_pump(const std::string* messages, std::size_t count);
  void hold_locked(const std::string& message);
  bool has_room_locked(std::size_t bytes) const;
  std::size_t pump_locked();  // messages handed to the inner channel
  std::size_t pump_one_by_one_locked(double t);
  std::unique_ptr<sdk::Channel> inner_;
  DelaySpec delay_;
  std::function<double()> now_;
  std::mt19937_64 rng_;
  std::deque<Pending> pending_;
  std::size_t pending_bytes_ = 0;
  double last_release_s_ = 0;
  double link_free_s_ = 0;  // when the modelled link finishes sending the previous message
  bool close_requested_ = false;
  bool inner_batches_ = false;    // the inner channel has interface 1.1
  bool inner_closed_ = false;     // the inner channel refused a message as closed
  std::vector<std::string> due_;  // reused by pump_locked
  Observer observer_;
  mutable std::mutex mutex_;
};

}  // namespace rhr::core
