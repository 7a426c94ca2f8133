#pragma once
/// @file
/// What happened in a run, for users, tests and mission reports to judge without reading
/// logs: where each robot ended in ground truth, whether it fell, and every command each
/// operator sent with its outcome. `rhr run --report FILE` writes it as JSON.

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace rhr::core {

/// Where a robot's base was on the ground plane at a clock time.
struct PathPoint {
  double t_s = 0, x = 0, y = 0, yaw_deg = 0;
};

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
  /// The base's path: a point every `path_step_s` of clock time from the start, and the
  /// last one. A long run keeps at most kMaxPathPoints: the step doubles when they fill.
  std::vector<PathPoint> path;
  double path_step_s = 0.1;
};

/// The most points a robot's path keeps.
inline constexpr std::size_t kMaxPathPoints = 20000;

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

/// One line on a link, from the role that sent it to the role it went to: the sequence
/// of a mission (seed Figure 6.13). `arrived_s` is when the link's delay stage let it go.
struct MessageRecord {
  std::string link;
  std::string from, to;  ///< role names (the serving robot, the operator that connects)
  std::string line;      ///< as sent, with a CONNECT's password replaced by `***`
  double sent_s = 0;
  double arrived_s = 0;
};

/// One skill request a teacher role took up (seed §5.2), and how its teaching ended.
struct TeachingRecord {
  std::string role;  ///< the teacher role
  std::int64_t request = 0;
  std::string object, task;
  std::string reason;        ///< the operator's, for a refinement; "" for a first request
  int demonstrations = 0;    ///< recorded for this request
  std::int64_t version = 0;  ///< the version uploaded; 0 when the teaching failed
  std::string outcome;       ///< "uploaded v2", or why it failed (nothing was uploaded)
  double start_s = 0;
  double end_s = -1;  ///< -1: still teaching when the run ended
};

/// The most messages a report keeps; later ones are counted in `messages_dropped`.
inline constexpr std::size_t kMaxMessages = 50000;

struct RunReport {
  std::string graph;  ///< the graph's name
  double sim_time_s = 0;
  double wall_time_s = 0;
  std::map<std::string, RobotRecord> robots;  ///< by robot role
  std::vector<CommandRecord> commands;        ///< in the order they were sent, per role
  std::vector<MessageRecord> messages;        ///< every line on every link, by sent_s
  std::uint64_t messages_dropped = 0;         ///< beyond kMaxMessages
  std::vector<TeachingRecord> teachings;      ///< by teacher role, in the order taken up
  std::string error;                          ///< why the run ended early, or ""

  /// The report as one JSON object (documented in README.md, "rhr run --report").
  std::string to_json() const;
  /// The report as a page that needs nothing else: the runs' figures, a sequence diagram
  /// of the messages between the roles with their delays, each robot's path, and the
  /// commands with their outcomes (`rhr run --report-html FILE`).
  std::string to_html() const;
};

}  // namespace rhr::core
