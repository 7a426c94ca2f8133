#pragma once
/// @file
/// The executor: ticks components at their rates, in a fixed order, on a simulated or a
/// wall clock.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"

namespace rhr::core {

/// Raised when a component fails; names it, the phase and the time.
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A time source driven by the executor.
///
/// Simulated: time advances by whole steps, as fast as the CPU allows, and runs repeat
/// exactly. Wall: the executor sleeps so that clock time follows real time.
class Clock {
 public:
  enum class Mode { Simulated, Wall };
  Clock(Mode mode, double step_s);
  Mode mode() const { return mode_; }
  double step_s() const { return step_s_; }
  /// Current time, s since the start of the run.
  double now() const { return static_cast<double>(ticks_) * step_s_; }
  std::uint64_t ticks() const { return ticks_; }
  void advance_to(std::uint64_t ticks) { ticks_ = ticks; }

 private:
  Mode mode_;
  double step_s_;
  std::uint64_t ticks_ = 0;
};

/// Ticks entries at their periods. Entries due at the same instant tick in the order they
/// were added; time jumps over instants at which nothing is due.
class Executor {
 public:
  explicit Executor(Clock& clock) : clock_(clock) {}

  /// Adds a component; `rate_hz` <= 0 means it never ticks. `label` names it in errors.
  void add(const std::string& label, sdk::Component& component, double rate_hz);
  /// Adds a function ticked like a component (role hosts use it).
  void add(const std::string& label, std::function<void(const sdk::TickContext&)> fn,
           double rate_hz);

  struct Options {
    double until_s = std::numeric_limits<double>::infinity();
    const std::atomic<bool>* stop = nullptr;  ///< polled every tick; set by signal handlers
    std::function<bool()> done;               ///< checked after each instant
    /// Wall clock only: called instead of sleeping between ticks, with the time to return
    /// by (at most 20 ms ahead). A role host uses it to serve what arrives on its links at
    /// once rather than at its next tick; it must not run past the time given by more than
    /// the work it does.
    std::function<void(std::chrono::steady_clock::time_point)> wait_until;
  };
  struct Summary {
    double sim_time_s = 0;
    double wall_time_s = 0;
    std::uint64_t component_ticks = 0;
    std::uint64_t instants = 0;
    bool stopped_by_signal = false;
  };
  /// Runs until `until_s`, a stop request, or `done()`. A throwing tick is rethrown as
  /// RuntimeError naming the entry.
  Summary run(const Options& options);

  std::size_t size() const { return entries_.size(); }
  /// Period of entry i in clock steps.
  std::uint64_t period_of(std::size_t i) const { return entries_[i].period; }

 private:
  struct Entry {
    std::string label;
    sdk::Component* component = nullptr;
    std::function<void(const sdk::TickContext&)> fn;
    std::uint64_t period = 1;
    std::uint64_t next = 0;
    std::uint64_t count = 0;
  };
  std::uint64_t period_for(const std::string& label, double rate_hz) const;

  Clock& clock_;
  std::vector<Entry> entries_;
};

}  // namespace rhr::core
