#pragma once
// Timing and reporting for rhr benchmarks: each figure is one JSON line
// {"bench","metric","value","unit","peer","ratio"}, measured beside its peer in the same
// run so the ratio survives a noisy machine.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace rhr::bench {

/// Median wall time of `reps` calls of fn, in seconds.
inline double median_seconds(const std::function<void()>& fn, int reps) {
  std::vector<double> t;
  t.reserve(static_cast<std::size_t>(reps));
  for (int i = 0; i < reps; ++i) {
    auto a = std::chrono::steady_clock::now();
    fn();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

inline void emit(const std::string& bench, const std::string& metric, double value,
                 const std::string& unit, const std::string& peer, double peer_value) {
  const double ratio = peer_value > 0 ? value / peer_value : 0;
  std::printf(
      "{\"bench\":\"%s\",\"metric\":\"%s\",\"value\":%.6g,\"unit\":\"%s\",\"peer\":\"%s\","
      "\"ratio\":%.4g}\n",
      bench.c_str(), metric.c_str(), value, unit.c_str(), peer.c_str(), ratio);
  std::fflush(stdout);
}

}  // namespace rhr::bench
