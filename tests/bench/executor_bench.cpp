// Executor overhead per component tick, against the floor: the same virtual tick called
// from a plain loop over the same components.
#include <cstdint>
#include <memory>
#include <vector>

#include "bench_report.hpp"
#include "rhr/core/runtime/executor.hpp"

namespace {

class Counter : public rhr::sdk::Component {
 public:
  void tick(const rhr::sdk::TickContext& t) override { sum_ += t.count; }
  std::uint64_t sum_ = 0;
};

constexpr int kComponents = 20;
constexpr std::uint64_t kInstants = 200000;

}  // namespace

int main() {
  std::vector<std::unique_ptr<Counter>> comps;
  for (int i = 0; i < kComponents; ++i) comps.push_back(std::make_unique<Counter>());

  // rhr: 20 components at 1 kHz on a 1 ms simulated clock, 200 s of clock time.
  const double executor_s = rhr::bench::median_seconds(
      [&] {
        rhr::core::Clock clock(rhr::core::Clock::Mode::Simulated, 0.001);
        rhr::core::Executor ex(clock);
        for (int i = 0; i < kComponents; ++i) ex.add("c" + std::to_string(i), *comps[i], 1000);
        rhr::core::Executor::Options o;
        o.until_s = static_cast<double>(kInstants) * 0.001;
        ex.run(o);
      },
      7);
  // Peer: the bare dispatch loop, same components, same tick count.
  std::vector<rhr::sdk::Component*> raw;
  for (auto& c : comps) raw.push_back(c.get());
  const double loop_s = rhr::bench::median_seconds(
      [&] {
        rhr::sdk::TickContext tc{0, 0.001, 0};
        for (std::uint64_t n = 0; n < kInstants; ++n) {
          tc.time_s = static_cast<double>(n) * 0.001;
          tc.count = n;
          for (auto* c : raw) c->tick(tc);
        }
      },
      7);
  const double ticks = static_cast<double>(kInstants) * kComponents;
  std::uint64_t check = 0;
  for (auto& c : comps) check += c->sum_;
  if (check == 0) return 1;  // the work was done
  rhr::bench::emit("executor", "overhead_per_component_tick", executor_s / ticks * 1e9, "ns",
                   "bare virtual dispatch loop", loop_s / ticks * 1e9);
  return 0;
}
