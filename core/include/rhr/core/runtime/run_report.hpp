#pragma once
/// @file
/// What happened in a run, for users, tests and mission reports to judge without reading
/// logs: where each robot ended in ground truth, whether it fell, and every command each
/// operator sent with its outcome. `rhr run --report FILE` writes it as JSON.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace rhr::core {

/// A robot's body over the run, from its plant's ground truth.
struct RobotRecord {
  /// The base (root link) at the end of the run, in the world frame.
  double x = 0, y = 0, z = 0, yaw_deg = 0;
  /// The base height at the start, taken as the standing height.
  double standing_height_m = 0;
  double min_base_height_m = 0;
  /// The largest roll or pitch of the base seen, in degrees.
  double max_tilt_deg = 0;
  /// The torso went below kFallHeightFraction of its standing height, or rolled or
  /// pitched beyond kFallTiltDeg, at some sample.
  bool fell = false;
  double fell_at_s = -1;  ///< clock time of the first such sample, or -1
  /// Length of the base's path on the ground plane (x, y).
  double distance_walked_m = 0;
  std::uint64_t samples = 0;
};

/// Below this fraction of the standing height the robot has fallen.
inline constexpr double kFallHeightFraction = 0.6;
/// Beyond this roll or pitch the robot has fallen.
inline constexpr double kFallTiltDeg = 45;

/// One command line an operator's console sent, and how the robot answered it.
struct CommandRecord {
  std::string role;      ///< the operator role that sent it
  std::uint64_t id = 0;  ///< the command id the robot gives it (lines count from 1)
  std::string line;      ///< as sent, with a CONNECT's password replaced by `***`
  /// `COMPLETED`, the final `KO <code> <text>`, or "" while it had no final answer.
  std::string result;
  double sent_s = 0;
  double done_s = -1;  ///< clock time of the final answer, or -1
};

struct RunReport {
  std::string graph;  ///< the graph's name
  double sim_time_s = 0;
  double wall_time_s = 0;
  std::map<std::string, RobotRecord> robots;  ///< by robot role
  std::vector<CommandRecord> commands;        ///< in the order they were sent, per role
  std::string error;                          ///< why the run ended early, or ""

  /// The report as one JSON object (documented in README.md, "rhr run --report").
  std::string to_json() const;
};

}  // namespace rhr::core
