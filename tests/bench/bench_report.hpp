#pragma once
// Timing and reporting for rhr benchmarks: each figure is one JSON line
// {"bench","metric","value","unit","peer","ratio"}, measured beside its peer in the same
// run so the ratio survives a noisy machine; "ratio" is null where no peer ran.

#include <algorithm>
#include <chrono>
#include <cmath>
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

/// A ratio as JSON: `null` when it is not a number (no peer ran, or its figure is missing).
inline std::string json_ratio(double ratio, int significant_digits = 4) {
  if (!std::isfinite(ratio)) return "null";
  char text[32];
  std::snprintf(text, sizeof text, "%.*g", significant_digits, ratio);
  return text;
}

/// One figure beside its peer's; a peer_value that is not positive means no peer ran, and
/// the ratio is null.
inline void emit(const std::string& bench, const std::string& metric, double value,
                 const std::string& unit, const std::string& peer, double peer_value) {
  const double ratio = peer_value > 0 ? value / peer_value : std::nan("");
  std::printf(
      "{\"bench\":\"%s\",\"metric\":\"%s\",\"value\":%.6g,\"unit\":\"%s\",\"peer\":\"%s\","
      "\"ratio\":%s}\n",
      bench.c_str(), metric.c_str(), value, unit.c_str(), peer.c_str(), json_ratio(ratio).c_str());
  std::fflush(stdout);
}

}  // namespace rhr::bench
