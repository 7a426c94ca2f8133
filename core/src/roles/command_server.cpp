#include "rhr/core/roles/command_server.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace rhr::core {

namespace {

std::vector<std::string> split_words(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream is(line);
  for (std::string w; is >> w;) words.push_back(w);
  return words;
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::optional<double> parse_count(const std::string& s) {
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

constexpr double kPi = 3.14159265358979323846;
constexpr double kHeadTolerance = 0.5 * kPi / 180.0;  // a head move is done within 0.5°

bool is_known(const std::string& verb) {
  static const std::vector<std::string> verbs = {
      "CONNECT",  "DISCONNECT", "CONTROL", "MOVE", "STOP", "DIRECT", "QUERY", "SET",
      "POSITION", "GOTO",       "GRAB",    "USE",  "DROP", "SELECT", "NOTIFY"};
  return std::find(verbs.begin(), verbs.end(), verb) != verbs.end();
}

}  // namespace

CommandServer::CommandServer(sdk::Plant& plant, sdk::Locomotion* locomotion,
                             std::function<void(const std::string&)> send)
    : plant_(plant), locomotion_(locomotion), send_(std::move(send)) {}

void CommandServer::ok(std::uint64_t id, const char* state) {
  reply("OK COMMAND " + std::to_string(id) + " " + state);
}

void CommandServer::ko(std::uint64_t id, int code, const std::string& reason) {
  reply("KO COMMAND " + std::to_string(id) + " " + std::to_string(code) + " " + reason);
}

void CommandServer::on_line(const std::string& raw, double t_s) {
  (void)t_s;
  const std::uint64_t id = next_id_++;
  std::string line = raw;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.size() > kMaxRcpLine) {
    ko(id, rcp_code::kLineTooLong,
       "line is " + std::to_string(line.size()) + " bytes; the limit is " +
           std::to_string(kMaxRcpLine));
    return;
  }
  const auto words = split_words(line);
  if (words.empty()) {
    ko(id, rcp_code::kSyntax, "empty command");
    return;
  }
  const std::string verb = upper(words[0]);
  if (!is_known(verb)) {
    ko(id, rcp_code::kSyntax, "unknown command '" + words[0] + "'");
    return;
  }
  if (verb == "CONNECT") {
    if (words.size() != 2) {
      ko(id, rcp_code::kSyntax, "usage: CONNECT <profile>");
      return;
    }
    connected_ = true;
    ok(id, "COMPLETED");
    return;
  }
  if (!connected_) {
    ko(id, rcp_code::kNotConnected, "not connected; send CONNECT <profile> first");
    return;
  }
  if (verb == "DISCONNECT") {
    cancel_all("the operator disconnected (command " + std::to_string(id) + ")");
    ok(id, "COMPLETED");
    connected_ = false;
    in_control_ = false;
    disconnected_ = true;
    return;
  }
  if (verb == "CONTROL") {
    const std::string what = words.size() == 2 ? upper(words[1]) : "";
    if (what == "BEGIN") {
      in_control_ = true;
      ok(id, "COMPLETED");
    } else if (what == "END") {
      if (!in_control_) {
        ko(id, rcp_code::kNoControl, "control is not held");
        return;
      }
      cancel_all("control ended by command " + std::to_string(id));
      in_control_ = false;
      ok(id, "COMPLETED");
    } else {
      ko(id, rcp_code::kSyntax, "usage: CONTROL BEGIN | CONTROL END");
    }
    return;
  }
  if (verb == "STOP") {
    cancel_all("stopped by command " + std::to_string(id));
    ok(id, "COMPLETED");
    return;
  }
  if (verb == "MOVE") {
    if (!in_control_) {
      ko(id, rcp_code::kNoControl, "send CONTROL BEGIN before MOVE");
      return;
    }
    if (words.size() >= 2 && upper(words[1]) == "HEAD") {
      move_head(id, words);
      return;
    }
    ko(id, rcp_code::kUnavailable,
       "MOVE " + (words.size() > 1 ? upper(words[1]) : std::string("")) +
           " needs a locomotion component, which this graph does not have");
    return;
  }
  if (verb == "QUERY") {
    const std::string what = words.size() >= 2 ? upper(words[1]) : "";
    if (what == "POSITION" && words.size() == 2) {
      sdk::Pose2D p;
      if (locomotion_) {
        p = locomotion_->odometry();
      } else {
        p.confidence = 1.0;  // the robot has not moved since start
      }
      char buf[128];
      std::snprintf(buf, sizeof buf, "POSITION %.3f %.3f %.2f", p.x, p.y, p.confidence);
      reply(buf);
      ok(id, "COMPLETED");
      return;
    }
    if (what == "SENSOR") {
      query_sensor(id, words);
      return;
    }
    if (what == "PARAM") {
      ko(id, rcp_code::kUnavailable, "this robot declares no runtime parameters");
      return;
    }
    ko(id, rcp_code::kSyntax, "usage: QUERY POSITION | QUERY SENSOR [labels] | QUERY PARAM <name>");
    return;
  }
  ko(id, rcp_code::kUnavailable, verb + " is not available in this graph");
}

void CommandServer::cancel_all(const std::string& reason) {
  // Every running or queued motion ends now, holding the joints where they are.
  const auto state = plant_.joint_state();
  sdk::JointCommand hold;
  for (const auto& r : queue_) {
    for (std::size_t j : r.joints) {
      hold.add(j, sdk::JointMode::Position, state.position[static_cast<Eigen::Index>(j)]);
    }
    ko(r.id, rcp_code::kBusy, reason);
  }
  queue_.clear();
  if (hold.size()) plant_.command(hold);
  if (locomotion_) locomotion_->request({sdk::LocomotionRequest::Stop});
}

void CommandServer::move_head(std::uint64_t id, const std::vector<std::string>& words) {
  // MOVE HEAD <UP|DOWN|LEFT|RIGHT> <count> DEGREES
  if (words.size() != 5 || upper(words[4]) != "DEGREES") {
    ko(id, rcp_code::kSyntax, "usage: MOVE HEAD UP|DOWN|LEFT|RIGHT <count> DEGREES");
    return;
  }
  const std::string dir = upper(words[2]);
  auto count = parse_count(words[3]);
  if (!count || *count < 0 || *count > 360) {
    ko(id, rcp_code::kBadArgument, "count must be a number of degrees in [0, 360]");
    return;
  }
  std::string joint;
  double sign = 1;
  if (dir == "LEFT" || dir == "RIGHT") {
    joint = "head_pan";
    sign = dir == "LEFT" ? 1 : -1;
  } else if (dir == "UP" || dir == "DOWN") {
    joint = "head_tilt";
    sign = dir == "UP" ? 1 : -1;
  } else {
    ko(id, rcp_code::kSyntax, "direction must be UP, DOWN, LEFT or RIGHT");
    return;
  }
  std::size_t index = 0;
  try {
    index = plant_.joint_index(joint);
  } catch (const std::out_of_range&) {
    ko(id, rcp_code::kUnavailable, "this robot has no joint '" + joint + "'");
    return;
  }
  // The target is relative to where the previous queued move ends.
  double from = plant_.joint_state().position[static_cast<Eigen::Index>(index)];
  for (const auto& r : queue_) {
    for (std::size_t k = 0; k < r.joints.size(); ++k) {
      if (r.joints[k] == index) from = r.targets[k];
    }
  }
  const auto limits = plant_.joint_limits()[index];
  const double target = std::clamp(from + sign * *count * kPi / 180.0, limits.lower, limits.upper);
  queue_.push_back({id, {index}, {target}, false});
  ok(id, "QUEUED");
}

void CommandServer::query_sensor(std::uint64_t id, const std::vector<std::string>& words) {
  // QUERY SENSOR [<label>, ..., <label>]; no labels: every sensor.
  std::string rest;
  for (std::size_t i = 2; i < words.size(); ++i) rest += words[i] + " ";
  for (char& c : rest) {
    if (c == '[' || c == ']' || c == ',') c = ' ';
  }
  std::vector<std::string> labels = split_words(rest);
  for (auto& l : labels) {
    for (char& c : l) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  const auto readings = plant_.sensors();
  if (labels.empty()) labels = {"encoders", "contacts", "grips", "imu"};
  std::vector<std::string> lines;
  for (const auto& label : labels) {
    std::ostringstream os;
    os.precision(6);
    os << std::fixed;
    os << "SENSOR " << label;
    if (label == "encoders") {
      for (Eigen::Index i = 0; i < readings.encoders.size(); ++i) os << ' ' << readings.encoders[i];
    } else if (label == "contacts") {
      for (const auto& c : readings.contacts) os << ' ' << c.name << '=' << c.normal_force_n;
    } else if (label == "grips") {
      for (const auto& g : readings.grips) os << ' ' << g.name << '=' << g.force_n;
    } else if (label == "imu") {
      if (readings.imu) {
        const auto& m = *readings.imu;
        os << " gyro=" << m.angular_velocity.x() << ',' << m.angular_velocity.y() << ','
           << m.angular_velocity.z() << " accel=" << m.linear_acceleration.x() << ','
           << m.linear_acceleration.y() << ',' << m.linear_acceleration.z();
      }
    } else {
      ko(id, rcp_code::kBadArgument,
         "unknown sensor label '" + label + "' (encoders, contacts, grips, imu)");
      return;
    }
    lines.push_back(os.str());
  }
  for (const auto& l : lines) reply(l);
  ok(id, "COMPLETED");
}

void CommandServer::tick(double t_s) {
  (void)t_s;
  if (queue_.empty()) return;
  Running& r = queue_.front();
  if (!r.started) {
    sdk::JointCommand cmd;
    for (std::size_t k = 0; k < r.joints.size(); ++k) {
      cmd.add(r.joints[k], sdk::JointMode::Position, r.targets[k]);
    }
    plant_.command(cmd);
    r.started = true;
    ok(r.id, "STARTED");
  }
  const auto state = plant_.joint_state();
  bool reached = true;
  for (std::size_t k = 0; k < r.joints.size(); ++k) {
    reached = reached && std::abs(state.position[static_cast<Eigen::Index>(r.joints[k])] -
                                  r.targets[k]) < kHeadTolerance;
  }
  if (reached) {
    ok(r.id, "COMPLETED");
    queue_.pop_front();
  }
}

}  // namespace rhr::core
