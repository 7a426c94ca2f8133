#pragma once
// Private to core: follows a robot's base in its plant's ground truth for the run report.

#include "rhr/core/runtime/run_report.hpp"
#include "rhr/sdk/plant.hpp"

namespace rhr::core {

class BodyTracker {
 public:
  /// Ground-truth samples per second of clock time; a fall takes some tenths of a second.
  static constexpr double kRateHz = 200;

  void sample(const sdk::GroundTruth& truth);
  /// What was seen so far; the path ends with the newest sample.
  RobotRecord record() const;

 private:
  void add_path_point(const PathPoint& at);
  RobotRecord record_;
  PathPoint latest_;
};

}  // namespace rhr::core
