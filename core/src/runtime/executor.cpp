#include "rhr/core/runtime/executor.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

namespace rhr::core {

Clock::Clock(Mode mode, double step_s) : mode_(mode), step_s_(step_s) {
  if (!(step_s > 0) || !std::isfinite(step_s)) {
    throw std::invalid_argument("clock step must be a positive number of seconds");
  }
}

std::uint64_t Executor::period_for(const std::string& label, double rate_hz) const {
  if (rate_hz <= 0) return 0;
  double steps = 1.0 / (rate_hz * clock_.step_s());
  if (steps < 1.0 - 1e-9) {
    throw RuntimeError(label + ": rate " + std::to_string(rate_hz) +
                       " Hz is faster than the clock step allows");
  }
  return std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(steps)));
}

void Executor::add(const std::string& label, sdk::Component& component, double rate_hz) {
  Entry e;
  e.label = label;
  e.component = &component;
  e.period = period_for(label, rate_hz);
  if (e.period) entries_.push_back(std::move(e));
}

void Executor::add(const std::string& label, std::function<void(const sdk::TickContext&)> fn,
                   double rate_hz) {
  Entry e;
  e.label = label;
  e.fn = std::move(fn);
  e.period = period_for(label, rate_hz);
  if (e.period) entries_.push_back(std::move(e));
}

Executor::Summary Executor::run(const Options& options) {
  using Steady = std::chrono::steady_clock;
  Summary s;
  const auto wall_start = Steady::now();
  const double step = clock_.step_s();
  const std::uint64_t start_tick = clock_.ticks();
  for (auto& e : entries_) {
    e.next = std::max(e.next, start_tick);
  }
  const double until_ticks_d = std::max(0.0, options.until_s) / step;
  const std::uint64_t until_ticks = std::isfinite(until_ticks_d)
                                        ? static_cast<std::uint64_t>(std::llround(until_ticks_d))
                                        : std::numeric_limits<std::uint64_t>::max();
  const bool bounded = until_ticks != std::numeric_limits<std::uint64_t>::max();
  auto stop_requested = [&] {
    return options.stop && options.stop->load(std::memory_order_relaxed);
  };
  // Wall clock: sleep until a tick, in slices, so a stop request is seen within 20 ms.
  auto sleep_until_tick = [&](std::uint64_t tick) {
    const auto target =
        wall_start + std::chrono::duration_cast<Steady::duration>(std::chrono::duration<double>(
                         static_cast<double>(tick - start_tick) * step));
    while (Steady::now() < target && !stop_requested()) {
      const auto slice = std::min(target, Steady::now() + std::chrono::milliseconds(20));
      if (options.wait_until) {
        options.wait_until(slice);
      } else {
        std::this_thread::sleep_until(slice);
      }
    }
  };
  while (true) {
    if (stop_requested()) {
      s.stopped_by_signal = true;
      break;
    }
    std::uint64_t now = std::numeric_limits<std::uint64_t>::max();
    for (const auto& e : entries_) now = std::min(now, e.next);
    if (now >= until_ticks) {
      if (bounded) {
        if (clock_.mode() == Clock::Mode::Wall) sleep_until_tick(until_ticks);
        if (stop_requested()) {
          s.stopped_by_signal = true;
          break;
        }
        clock_.advance_to(std::max(clock_.ticks(), until_ticks));
      } else if (entries_.empty()) {
        // Nothing will ever be due: wait for a stop request instead of spinning.
        while (!stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
        s.stopped_by_signal = true;
      }
      break;
    }
    if (clock_.mode() == Clock::Mode::Wall) {
      sleep_until_tick(now);
      if (stop_requested()) {
        s.stopped_by_signal = true;
        break;
      }
    }
    clock_.advance_to(now);
    const double t = clock_.now();
    for (auto& e : entries_) {
      if (e.next != now) continue;
      const sdk::TickContext tc{t, static_cast<double>(e.period) * step, e.count};
      try {
        if (e.component) {
          e.component->tick(tc);
        } else {
          e.fn(tc);
        }
      } catch (const std::exception& ex) {
        throw RuntimeError(e.label + ": tick at t=" + std::to_string(t) +
                           " s failed: " + ex.what());
      }
      e.next = now + e.period;
      ++e.count;
      ++s.component_ticks;
    }
    ++s.instants;
    if (options.done && options.done()) break;
  }
  s.sim_time_s = clock_.now();
  s.wall_time_s = std::chrono::duration<double>(Steady::now() - wall_start).count();
  return s;
}

}  // namespace rhr::core
