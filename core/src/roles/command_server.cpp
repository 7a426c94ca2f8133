#include "rhr/core/roles/command_server.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

namespace rhr::core {

namespace rcp = sdk::rcp;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHeadTolerance = 0.5 * kPi / 180.0;  // a head move is done within 0.5°

// The verbs this server carries out; every other known verb is refused with 502.
bool served(rcp::Verb verb) {
  switch (verb) {
    case rcp::Verb::Connect:
    case rcp::Verb::Disconnect:
    case rcp::Verb::Control:
    case rcp::Verb::Move:
    case rcp::Verb::Stop:
    case rcp::Verb::Query:
      return true;
    default:
      return false;
  }
}

std::string_view strip_terminator(std::string_view line) {
  if (!line.empty() && line.back() == '\n') line.remove_suffix(1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

}  // namespace

CommandServer::CommandServer(sdk::Plant& plant, sdk::Locomotion* locomotion,
                             std::function<void(const std::string&)> send)
    : plant_(plant), locomotion_(locomotion), send_(std::move(send)) {}

void CommandServer::reply(const rcp::Command& line) { send_(rcp::format(line)); }

void CommandServer::ok(std::uint64_t id, rcp::Progress progress) { reply(rcp::Ok{id, progress}); }

void CommandServer::ko(std::uint64_t id, int code, const std::string& reason) {
  reply(rcp::Ko{id, code, rcp::sanitize(reason, 512)});
}

void CommandServer::on_line(const std::string& raw, double t_s) {
  (void)t_s;
  const std::uint64_t id = next_id_++;
  const rcp::ParseResult parsed = rcp::parse(raw, kMaxRcpLine);
  if (!parsed && parsed.error().code == rcp_code::kLineTooLong) {
    ko(id, parsed.error().code, parsed.error().message);
    return;
  }
  // The session and availability rules come before the arguments: a line that names a
  // known command is refused for the session's state (530) or for a missing capability
  // (502) even when its arguments are wrong, as SMTP servers answer 502 unread.
  const std::optional<rcp::Verb> verb =
      parsed ? rcp::verb_of(parsed.value()) : rcp::verb_of(strip_terminator(raw));
  if (!verb) {
    ko(id, parsed.error().code, parsed.error().message);
    return;
  }
  if (*verb != rcp::Verb::Connect && !connected_) {
    ko(id, rcp_code::kNotConnected, "not connected; send CONNECT <profile> first");
    return;
  }
  if (!served(*verb)) {
    const std::string name(rcp::to_string(*verb));
    const bool robot_line = parsed && rcp::origin_of(parsed.value()) == rcp::Origin::Robot;
    ko(id, rcp_code::kUnavailable,
       robot_line ? name + " is a line the robot sends, not one it takes"
                  : name + " is not available in this graph");
    return;
  }
  if (!parsed) {
    ko(id, parsed.error().code, parsed.error().message);
    return;
  }
  execute(id, parsed.value());
}

void CommandServer::execute(std::uint64_t id, const rcp::Command& command) {
  if (std::holds_alternative<rcp::Connect>(command)) {
    connected_ = true;
    ok(id, rcp::Progress::Completed);
  } else if (std::holds_alternative<rcp::Disconnect>(command)) {
    cancel_all("the operator disconnected (command " + std::to_string(id) + ")");
    ok(id, rcp::Progress::Completed);
    connected_ = false;
    in_control_ = false;
    disconnected_ = true;
  } else if (std::holds_alternative<rcp::ControlBegin>(command)) {
    in_control_ = true;
    ok(id, rcp::Progress::Completed);
  } else if (std::holds_alternative<rcp::ControlEnd>(command)) {
    if (!in_control_) {
      ko(id, rcp_code::kNoControl, "control is not held");
      return;
    }
    cancel_all("control ended by command " + std::to_string(id));
    in_control_ = false;
    ok(id, rcp::Progress::Completed);
  } else if (std::holds_alternative<rcp::Stop>(command)) {
    cancel_all("stopped by command " + std::to_string(id));
    ok(id, rcp::Progress::Completed);
  } else if (const auto* m = std::get_if<rcp::Move>(&command)) {
    move(id, *m);
  } else if (std::holds_alternative<rcp::QueryPosition>(command)) {
    query_position(id);
  } else if (const auto* q = std::get_if<rcp::QuerySensor>(&command)) {
    query_sensor(id, q->labels);
  } else if (std::holds_alternative<rcp::QueryParam>(command)) {
    ko(id, rcp_code::kUnavailable, "this robot declares no runtime parameters");
  } else {
    ko(id, rcp_code::kUnavailable,
       std::string(rcp::to_string(rcp::verb_of(command))) + " is not available in this graph");
  }
}

void CommandServer::move(std::uint64_t id, const rcp::Move& m) {
  if (!in_control_) {
    ko(id, rcp_code::kNoControl, "send CONTROL BEGIN before MOVE");
    return;
  }
  if (m.type == "HEAD") {
    move_head(id, m);
  } else if (m.type == "WALKING" || m.type == "TURNING") {
    ko(id, rcp_code::kUnavailable,
       "MOVE " + m.type + " needs a locomotion component, which this graph does not have");
  } else {
    ko(id, rcp_code::kUnavailable, "MOVE " + m.type + ": no component of this graph moves so");
  }
}

void CommandServer::query_position(std::uint64_t id) {
  sdk::Pose2D p;
  if (locomotion_) {
    p = locomotion_->odometry();
  } else {
    p.confidence = 1.0;  // the robot has not moved since start
  }
  // Millimetres and hundredths of confidence are all an operator can use.
  reply(rcp::Position{{p.x, 3}, {p.y, 3}, {std::clamp(p.confidence, 0.0, 1.0), 2}});
  ok(id, rcp::Progress::Completed);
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

void CommandServer::move_head(std::uint64_t id, const rcp::Move& m) {
  // The codec has checked the shape: UP|DOWN|LEFT|RIGHT, [0, 360], DEGREES.
  const double count = m.count.value;
  std::string joint;
  double sign = 1;
  if (m.direction == "LEFT" || m.direction == "RIGHT") {
    joint = "head_pan";
    sign = m.direction == "LEFT" ? 1 : -1;
  } else {
    joint = "head_tilt";
    sign = m.direction == "UP" ? 1 : -1;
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
  const double target = std::clamp(from + sign * count * kPi / 180.0, limits.lower, limits.upper);
  queue_.push_back({id, {index}, {target}, false});
  ok(id, rcp::Progress::Queued);
}

void CommandServer::query_sensor(std::uint64_t id, std::vector<std::string> labels) {
  // QUERY SENSOR [<label>, ..., <label>]; no labels: every sensor.
  for (auto& l : labels) {
    for (char& c : l) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  const auto readings = plant_.sensors();
  if (labels.empty()) labels = {"encoders", "contacts", "grips", "imu"};
  auto number = [](double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6f", v);
    return std::string(buf);
  };
  // A plant's contact or grip name with a blank would split the word.
  auto word = [](const std::string& name) {
    std::string w = rcp::sanitize(name, 64);
    for (char& c : w) {
      if (c == ' ') c = '_';
    }
    return w.empty() ? std::string("?") : w;
  };
  std::vector<rcp::SensorData> lines;
  for (const auto& label : labels) {
    rcp::SensorData d{label, {}};
    if (label == "encoders") {
      for (Eigen::Index i = 0; i < readings.encoders.size(); ++i) {
        d.values.push_back(number(readings.encoders[i]));
      }
    } else if (label == "contacts") {
      for (const auto& c : readings.contacts)
        d.values.push_back(word(c.name) + '=' + number(c.normal_force_n));
    } else if (label == "grips") {
      for (const auto& g : readings.grips)
        d.values.push_back(word(g.name) + '=' + number(g.force_n));
    } else if (label == "imu") {
      if (readings.imu) {
        const auto& m = *readings.imu;
        d.values.push_back("gyro=" + number(m.angular_velocity.x()) + ',' +
                           number(m.angular_velocity.y()) + ',' + number(m.angular_velocity.z()));
        d.values.push_back("accel=" + number(m.linear_acceleration.x()) + ',' +
                           number(m.linear_acceleration.y()) + ',' +
                           number(m.linear_acceleration.z()));
      }
    } else {
      ko(id, rcp_code::kBadArgument,
         "unknown sensor label '" + label + "' (encoders, contacts, grips, imu)");
      return;
    }
    lines.push_back(std::move(d));
  }
  for (const auto& l : lines) reply(l);
  ok(id, rcp::Progress::Completed);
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
    ok(r.id, rcp::Progress::Started);
  }
  const auto state = plant_.joint_state();
  bool reached = true;
  for (std::size_t k = 0; k < r.joints.size(); ++k) {
    reached = reached && std::abs(state.position[static_cast<Eigen::Index>(r.joints[k])] -
                                  r.targets[k]) < kHeadTolerance;
  }
  if (reached) {
    ok(r.id, rcp::Progress::Completed);
    queue_.pop_front();
  }
}

}  // namespace rhr::core
