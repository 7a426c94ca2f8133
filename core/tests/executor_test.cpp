// The executor: rates, tick times, ordering, ends of a run, errors, the wall clock and
// determinism.
#include "rhr/core/runtime/executor.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using rhr::core::Clock;
using rhr::core::Executor;
using rhr::core::RuntimeError;

// One tick as a test component saw it.
struct Tick {
  std::string who;
  double time_s;
  double dt_s;
  std::uint64_t count;
  bool operator==(const Tick& o) const {
    return who == o.who && time_s == o.time_s && dt_s == o.dt_s && count == o.count;
  }
};

// Records every tick into a shared log.
class Recorder : public rhr::sdk::Component {
 public:
  Recorder(std::string name, std::vector<Tick>* log) : name_(std::move(name)), log_(log) {}
  void tick(const rhr::sdk::TickContext& t) override {
    ++ticks;
    if (log_) log_->push_back({name_, t.time_s, t.dt_s, t.count});
  }
  std::uint64_t ticks = 0;

 private:
  std::string name_;
  std::vector<Tick>* log_;
};

// Throws on its n-th tick (0-based).
class Thrower : public rhr::sdk::Component {
 public:
  explicit Thrower(std::uint64_t fail_at) : fail_at_(fail_at) {}
  void tick(const rhr::sdk::TickContext& t) override {
    if (t.count == fail_at_) throw std::runtime_error("actuator on fire");
  }

 private:
  std::uint64_t fail_at_;
};

// Sets a stop flag on its n-th tick, as a signal handler would.
class Stopper : public rhr::sdk::Component {
 public:
  Stopper(std::atomic<bool>* flag, std::uint64_t at) : flag_(flag), at_(at) {}
  void tick(const rhr::sdk::TickContext& t) override {
    ++ticks;
    if (t.count == at_) flag_->store(true);
  }
  std::uint64_t ticks = 0;

 private:
  std::atomic<bool>* flag_;
  std::uint64_t at_;
};

Executor::Options until(double s) {
  Executor::Options o;
  o.until_s = s;
  return o;
}

TEST(Executor, RatesGiveTheirTickCounts) {
  Clock clock(Clock::Mode::Simulated, 0.001);
  Executor ex(clock);
  Recorder fast("fast", nullptr), mid("mid", nullptr), slow("slow", nullptr);
  ex.add("fast", fast, 1000);
  ex.add("mid", mid, 100);
  ex.add("slow", slow, 10);
  ASSERT_EQ(ex.size(), 3u);
  EXPECT_EQ(ex.period_of(0), 1u);
  EXPECT_EQ(ex.period_of(1), 10u);
  EXPECT_EQ(ex.period_of(2), 100u);

  const auto s = ex.run(until(1.0));
  EXPECT_EQ(fast.ticks, 1000u);
  EXPECT_EQ(mid.ticks, 100u);
  EXPECT_EQ(slow.ticks, 10u);
  EXPECT_EQ(s.component_ticks, 1110u);
  EXPECT_EQ(s.instants, 1000u);
  EXPECT_DOUBLE_EQ(s.sim_time_s, 1.0);
  EXPECT_FALSE(s.stopped_by_signal);
  EXPECT_EQ(clock.ticks(), 1000u);
}

TEST(Executor, TimeJumpsOverIdleInstants) {
  Clock clock(Clock::Mode::Simulated, 0.001);
  Executor ex(clock);
  Recorder slow("slow", nullptr);
  ex.add("slow", slow, 10);
  const auto s = ex.run(until(1.0));
  EXPECT_EQ(slow.ticks, 10u);
  EXPECT_EQ(s.instants, 10u) << "instants at which nothing is due are skipped";
  EXPECT_DOUBLE_EQ(s.sim_time_s, 1.0);
}

TEST(Executor, TickTimesAreExactMultiplesAndDtIsThePeriod) {
  Clock clock(Clock::Mode::Simulated, 0.001);
  Executor ex(clock);
  std::vector<Tick> log;
  Recorder fast("fast", &log), mid("mid", &log), slow("slow", &log);
  ex.add("fast", fast, 1000);
  ex.add("mid", mid, 100);
  ex.add("slow", slow, 10);
  ex.run(until(1.0));

  std::uint64_t seen_fast = 0, seen_mid = 0, seen_slow = 0;
  for (const auto& t : log) {
    std::uint64_t period = 0, k = 0;
    if (t.who == "fast") {
      period = 1;
      k = seen_fast++;
    } else if (t.who == "mid") {
      period = 10;
      k = seen_mid++;
    } else {
      period = 100;
      k = seen_slow++;
    }
    SCOPED_TRACE(t.who + " tick " + std::to_string(k));
    EXPECT_EQ(t.count, k);
    // The time of a tick is its clock step times the step length, never a running sum.
    EXPECT_EQ(t.time_s, static_cast<double>(k * period) * 0.001);
    EXPECT_NEAR(t.time_s, static_cast<double>(k) * static_cast<double>(period) * 0.001, 1e-12);
    EXPECT_DOUBLE_EQ(t.dt_s, static_cast<double>(period) * 0.001);
  }
  EXPECT_EQ(seen_fast, 1000u);
  EXPECT_EQ(seen_mid, 100u);
  EXPECT_EQ(seen_slow, 10u);
}

TEST(Executor, TimesAreExactWithABinaryStep) {
  // 1/8 s steps are exact in binary, so equality holds without any tolerance.
  Clock clock(Clock::Mode::Simulated, 0.125);
  Executor ex(clock);
  std::vector<Tick> log;
  Recorder r("r", &log);
  ex.add("r", r, 2);  // every 4 steps
  ex.run(until(100.0));
  ASSERT_EQ(log.size(), 200u);
  for (std::size_t i = 0; i < log.size(); ++i) {
    EXPECT_EQ(log[i].time_s, 0.5 * static_cast<double>(i));
    EXPECT_EQ(log[i].dt_s, 0.5);
  }
  EXPECT_EQ(log.back().time_s, 99.5);
}

TEST(Executor, EqualInstantsTickInInsertionOrder) {
  Clock clock(Clock::Mode::Simulated, 0.01);
  Executor ex(clock);
  std::vector<Tick> log;
  Recorder c("c", &log), a("a", &log), b("b", &log);
  ex.add("c", c, 100);
  ex.add("a", a, 50);
  ex.add("b", b, 100);
  ex.add(
      "fn",
      [&log](const rhr::sdk::TickContext& t) {
        log.push_back({"fn", t.time_s, t.dt_s, t.count});
      },
      25);
  ex.run(until(0.08));

  std::vector<std::string> order;
  for (const auto& t : log)
    order.push_back(t.who + "@" + std::to_string(std::lround(t.time_s * 100)));
  const std::vector<std::string> expected = {
      "c@0", "a@0", "b@0", "fn@0",  //
      "c@1", "b@1",                 //
      "c@2", "a@2", "b@2",          //
      "c@3", "b@3",                 //
      "c@4", "a@4", "b@4", "fn@4",  //
      "c@5", "b@5",                 //
      "c@6", "a@6", "b@6",          //
      "c@7", "b@7",                 //
  };
  EXPECT_EQ(order, expected);
}

TEST(Executor, UntilIsRespected) {
  Clock clock(Clock::Mode::Simulated, 0.001);
  Executor ex(clock);
  std::vector<Tick> log;
  Recorder r("r", &log);
  ex.add("r", r, 100);
  const auto s = ex.run(until(0.25));
  ASSERT_EQ(log.size(), 25u);
  EXPECT_LT(log.back().time_s, 0.25);
  EXPECT_NEAR(log.back().time_s, 0.24, 1e-12);
  EXPECT_DOUBLE_EQ(s.sim_time_s, 0.25);
  EXPECT_EQ(clock.ticks(), 250u);

  // A second run continues from where the first ended.
  const auto s2 = ex.run(until(0.5));
  ASSERT_EQ(log.size(), 50u);
  EXPECT_NEAR(log[25].time_s, 0.25, 1e-12);
  EXPECT_EQ(log[25].count, 25u);
  EXPECT_DOUBLE_EQ(s2.sim_time_s, 0.5);
}

TEST(Executor, UntilZeroTicksNothing) {
  Clock clock(Clock::Mode::Simulated, 0.001);
  Executor ex(clock);
  Recorder r("r", nullptr);
  ex.add("r", r, 1000);
  const auto s = ex.run(until(0));
  EXPECT_EQ(r.ticks, 0u);
  EXPECT_EQ(s.component_ticks, 0u);
  EXPECT_DOUBLE_EQ(s.sim_time_s, 0);
}

TEST(Executor, NonTickingEntriesAreDropped) {
  Clock clock(Clock::Mode::Simulated, 0.001);
  Executor ex(clock);
  Recorder never("never", nullptr), negative("negative", nullptr);
  ex.add("never", never, 0);
  ex.add("negative", negative, -5);
  EXPECT_EQ(ex.size(), 0u);
  const auto s = ex.run(until(0.5));
  EXPECT_EQ(never.ticks, 0u);
  EXPECT_EQ(negative.ticks, 0u);
  EXPECT_DOUBLE_EQ(s.sim_time_s, 0.5) << "an empty executor still advances to until_s";
}

TEST(Executor, DoneEndsTheRun) {
  Clock clock(Clock::Mode::Simulated, 0.001);
  Executor ex(clock);
  Recorder r("r", nullptr), other("other", nullptr);
  ex.add("r", r, 1000);
  ex.add("other", other, 1000);
  Executor::Options o;  // no until: only done() can end it
  int checks = 0;
  o.done = [&] {
    ++checks;
    return r.ticks >= 7;
  };
  const auto s = ex.run(o);
  EXPECT_EQ(r.ticks, 7u);
  EXPECT_EQ(other.ticks, 7u) << "done() is checked after the whole instant";
  EXPECT_EQ(checks, 7);
  EXPECT_EQ(s.instants, 7u);
  EXPECT_FALSE(s.stopped_by_signal);
  EXPECT_NEAR(s.sim_time_s, 0.006, 1e-12);
}

TEST(Executor, StopFlagFromATickEndsTheRun) {
  Clock clock(Clock::Mode::Simulated, 0.001);
  Executor ex(clock);
  std::atomic<bool> stop{false};
  Stopper stopper(&stop, 9);
  Recorder after("after", nullptr);
  ex.add("stopper", stopper, 1000);
  ex.add("after", after, 1000);
  Executor::Options o;
  o.stop = &stop;
  const auto s = ex.run(o);
  EXPECT_TRUE(s.stopped_by_signal);
  EXPECT_EQ(stopper.ticks, 10u);
  EXPECT_EQ(after.ticks, 10u) << "the instant in which the flag was set completes";
  EXPECT_EQ(s.instants, 10u);
}

TEST(Executor, StopFlagSetBeforeTheRun) {
  Clock clock(Clock::Mode::Simulated, 0.001);
  Executor ex(clock);
  std::atomic<bool> stop{true};
  Recorder r("r", nullptr);
  ex.add("r", r, 1000);
  Executor::Options o;
  o.stop = &stop;
  o.until_s = 1;
  const auto s = ex.run(o);
  EXPECT_TRUE(s.stopped_by_signal);
  EXPECT_EQ(r.ticks, 0u);
}

TEST(Executor, ThrowingTickBecomesRuntimeError) {
  Clock clock(Clock::Mode::Simulated, 0.001);
  Executor ex(clock);
  Recorder before("before", nullptr);
  Thrower thrower(5);
  ex.add("robot.plant", thrower, 100);
  ex.add("before", before, 1000);
  try {
    ex.run(until(1.0));
    FAIL() << "the throwing tick did not end the run";
  } catch (const RuntimeError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("robot.plant"), std::string::npos) << what;
    EXPECT_NE(what.find("t=0.050"), std::string::npos) << what;
    EXPECT_NE(what.find("actuator on fire"), std::string::npos) << what;
    EXPECT_EQ(what.rfind("robot.plant: ", 0), 0u) << what;
  } catch (const std::exception& e) {
    FAIL() << "expected RuntimeError, got: " << e.what();
  }
  // The throwing entry came first at t=0.05, so "before" ran for 0..0.049 only.
  EXPECT_EQ(before.ticks, 50u);
}

TEST(Executor, ThrowingFunctionBecomesRuntimeError) {
  Clock clock(Clock::Mode::Simulated, 0.01);
  Executor ex(clock);
  ex.add(
      "host.robot",
      [](const rhr::sdk::TickContext& t) {
        if (t.count == 3) throw std::logic_error("bad state");
      },
      100);
  try {
    ex.run(until(1.0));
    FAIL() << "no error";
  } catch (const RuntimeError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("host.robot"), std::string::npos) << what;
    EXPECT_NE(what.find("t=0.03"), std::string::npos) << what;
    EXPECT_NE(what.find("bad state"), std::string::npos) << what;
  }
}

TEST(Executor, RateFasterThanStepIsRefused) {
  Clock clock(Clock::Mode::Simulated, 0.01);
  Executor ex(clock);
  Recorder r("r", nullptr);
  try {
    ex.add("robot.camera", r, 1000);
    FAIL() << "a 1000 Hz entry on a 100 Hz clock was accepted";
  } catch (const RuntimeError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("robot.camera"), std::string::npos) << what;
    EXPECT_NE(what.find("faster than the clock step"), std::string::npos) << what;
  }
  EXPECT_EQ(ex.size(), 0u);
  EXPECT_THROW(ex.add(
                   "fn", [](const rhr::sdk::TickContext&) {}, 101),
               RuntimeError);
  EXPECT_NO_THROW(ex.add("exact", r, 100));
  EXPECT_EQ(ex.period_of(0), 1u);
}

TEST(Executor, ClockRejectsBadSteps) {
  EXPECT_THROW(Clock(Clock::Mode::Simulated, 0), std::invalid_argument);
  EXPECT_THROW(Clock(Clock::Mode::Simulated, -0.001), std::invalid_argument);
  EXPECT_THROW(Clock(Clock::Mode::Simulated, std::nan("")), std::invalid_argument);
  EXPECT_THROW(Clock(Clock::Mode::Wall, std::numeric_limits<double>::infinity()),
               std::invalid_argument);
}

TEST(Executor, WallClockFollowsRealTime) {
  Clock clock(Clock::Mode::Wall, 0.01);
  Executor ex(clock);
  Recorder r("r", nullptr);
  ex.add("r", r, 100);
  const auto start = std::chrono::steady_clock::now();
  const auto s = ex.run(until(0.2));
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.ticks, 20u);
  EXPECT_GE(wall, 0.18);
  EXPECT_GE(s.wall_time_s, 0.18);
  EXPECT_LT(wall, 5.0);
  EXPECT_DOUBLE_EQ(s.sim_time_s, 0.2);
}

TEST(Executor, SimulatedClockDoesNotWait) {
  Clock clock(Clock::Mode::Simulated, 0.001);
  Executor ex(clock);
  Recorder r("r", nullptr);
  ex.add("r", r, 10);
  const auto s = ex.run(until(3600.0));  // an hour of simulated time
  EXPECT_EQ(r.ticks, 36000u);
  EXPECT_LT(s.wall_time_s, 5.0);
}

std::vector<Tick> recorded_run() {
  Clock clock(Clock::Mode::Simulated, 0.001);
  Executor ex(clock);
  std::vector<Tick> log;
  Recorder a("a", &log), b("b", &log), c("c", &log);
  ex.add("a", a, 1000);
  ex.add("b", b, 333);  // does not divide the step: rounded to a whole number of steps
  ex.add("c", c, 7);
  ex.add(
      "fn",
      [&log](const rhr::sdk::TickContext& t) {
        log.push_back({"fn", t.time_s, t.dt_s, t.count});
      },
      50);
  ex.run(until(0.5));
  return log;
}

TEST(Executor, IdenticalRunsAreIdentical) {
  const auto first = recorded_run();
  const auto second = recorded_run();
  ASSERT_FALSE(first.empty());
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t i = 0; i < first.size(); ++i) {
    ASSERT_TRUE(first[i] == second[i])
        << "runs differ at tick " << i << ": " << first[i].who << "@" << first[i].time_s << " vs "
        << second[i].who << "@" << second[i].time_s;
  }
}

}  // namespace
