#pragma once
/// @file
/// What happened in a run, for users, tests and mission reports to judge without reading
/// logs: where each robot ended in ground truth, whether it fell, and every command each
/// operator sent with its outcome. `rhr run --report FILE` writes it as JSON.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "rhr/core/graph/graph.hpp"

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
  /// The scene's movable objects in ground truth (world frame, m) at the first and the
  /// last sample: where the antenna was carried to, whether the cup stayed up.
  std::map<std::string, std::array<double, 3>> objects_start, objects_end;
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

/// A part of a mission as the graph's `report.subtasks` defines it (SubtaskSpec).
struct SubtaskRecord {
  std::string name;
  bool ok = false;
  double start_s = -1;  ///< when its first command was sent, or -1 when none was
  double end_s = -1;    ///< when its last command had its final answer, or -1
  std::size_t commands = 0;
  std::string why;  ///< when not ok: the command that failed and how, or what never came
};

/// Judges each subtask from the commands, in the order they were sent, and from the
/// robots' ground truth at the end (SubtaskSpec::on_object, lifted).
std::vector<SubtaskRecord> judge_subtasks(const std::vector<SubtaskSpec>& specs,
                                          const std::vector<CommandRecord>& commands,
                                          const std::map<std::string, RobotRecord>& robots = {});

/// A keep-out circle of a map (`report.map`), in the map's frame.
struct KeepOutCircle {
  std::string name;
  double x = 0, y = 0, radius = 0;
};

/// Reads a keep-out map (`rhr_keepout_map: 1`, `circles: [{name, at: [x, y], radius}]`).
/// Throws std::runtime_error naming the file, the line and what is wrong.
std::vector<KeepOutCircle> read_keepout_map(const std::filesystem::path& file);

/// A robot's camera image at a moment of the run, with perception's boxes drawn in it:
/// when an object was first seen, and now and then.
struct Snapshot {
  std::string robot, camera;
  double t_s = 0;
  std::string encoding;  ///< "jpeg" or "png"
  std::string data;      ///< the encoded image (in the HTML page, not in the JSON)
  int width = 0, height = 0;
  std::vector<std::string> objects;  ///< the catalogued objects detected in it
};

/// The most snapshots a robot keeps.
inline constexpr std::size_t kMaxSnapshots = 16;

/// A picture a role adds to the page (e.g. a learned skill's plot), as SVG.
struct ReportFigure {
  std::string title, caption;
  std::string svg;  ///< one <svg> element, made by rhr (not from run text)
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
  std::vector<SubtaskRecord> subtasks;        ///< the graph's `report.subtasks`, judged
  std::vector<KeepOutCircle> keep_out;        ///< the graph's `report.map`, for the picture
  std::vector<Snapshot> snapshots;            ///< every robot's, by time
  std::vector<ReportFigure> figures;          ///< the skills learned or used, ...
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
