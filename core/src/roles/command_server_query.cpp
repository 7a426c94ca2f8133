#include "rhr/core/roles/command_server.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "command_server_detail.hpp"

namespace rhr::core {

using namespace cs;

void CommandServer::query_position(Session& s, std::uint64_t id) {
  sdk::Pose2D p;
  if (locomotion_) {
    p = locomotion_->odometry();
  } else {
    p.confidence = 1.0;  // the robot has not moved since start
  }
  // Millimetres and hundredths of confidence are all an operator can use.
  send_to(s, rcp::Position{{p.x, 3}, {p.y, 3}, {std::clamp(p.confidence, 0.0, 1.0), 2}});
  ok(s, id, rcp::Progress::Completed);
}

std::optional<std::string> CommandServer::param(const std::string& name) const {
  const RcpServing& v = options_.serving;
  if (name == "head_speed") return number(v.head_speed.value);
  if (name == "watchdog_s") return number(v.watchdog_s.value);
  if (name == "login_timeout_s") return number(v.login_timeout_s.value);
  if (name == "control") {
    const std::string c = controller();
    return c.empty() ? "none" : c;
  }
  return std::nullopt;
}

std::optional<std::pair<int, std::string>> CommandServer::set_param(const std::string& name,
                                                                    const std::string& value) {
  // The graph (the robot's owner) bounds what an operator may set.
  struct Bounded {
    const char* name;
    RuntimeParam* param;
    const char* unit;
  };
  RcpServing& v = options_.serving;
  const Bounded params[] = {
      {"head_speed", &v.head_speed, "degrees/s"},
      {"watchdog_s", &v.watchdog_s, "s"},
      {"login_timeout_s", &v.login_timeout_s, "s"},
  };
  for (const auto& p : params) {
    if (name != p.name) continue;
    const auto x = rcp::parse_number(value);
    const RuntimeParam& b = *p.param;
    // head_speed 0 is the joints' own limits: no speed bound, so only while max is the top.
    const bool unbounded_head = name == "head_speed" && b.max < kHeadSpeedRange.hi;
    if (!x || *x < b.min || *x > b.max || (unbounded_head && *x == 0)) {
      std::string why =
          name + " must be a number in [" + number(b.min) + ", " + number(b.max) + "] " + p.unit;
      if (name == "head_speed") {
        why += unbounded_head ? ", not 0 (the joints' own limits, faster than the bound)"
                              : "; 0: the joints' own limits";
      }
      return std::make_pair(rcp::code::kBadArgument, why + " (bounds set by the robot's graph)");
    }
    p.param->value = *x;
    return std::nullopt;
  }
  if (name == "control" || name.rfind("command.", 0) == 0) {
    return std::make_pair(rcp::code::kBadArgument, "parameter '" + name + "' is read-only");
  }
  return std::make_pair(rcp::code::kNoSuchItem,
                        "no parameter '" + name +
                            "' (head_speed, watchdog_s, login_timeout_s; read-only: control, "
                            "command.<id>)");
}

void CommandServer::query_param(Session& s, std::uint64_t id, const std::string& name) {
  if (name.rfind("command.", 0) == 0) {
    // The state of one of this session's commands, also after a resumed connection.
    const std::string digits = name.substr(8);
    char* end = nullptr;
    const unsigned long long n = std::strtoull(digits.c_str(), &end, 10);
    const bool numeric = !digits.empty() && digits.size() <= 20 && end && *end == '\0' &&
                         std::isdigit(static_cast<unsigned char>(digits[0]));
    auto it = numeric && s.account ? s.account->records.find(n)
                                   : std::map<std::uint64_t, Record>::iterator{};
    if (!numeric || !s.account || it == s.account->records.end()) {
      ko(s, id, rcp::code::kNoSuchItem, "no command " + digits + " in this session");
      return;
    }
    send_to(s, rcp::ParamData{name, it->second.state});
    ok(s, id, rcp::Progress::Completed);
    return;
  }
  const auto v = param(name);
  if (!v) {
    ko(s, id, rcp::code::kNoSuchItem,
       "no parameter '" + name +
           "' (head_speed, watchdog_s, login_timeout_s, control, command.<id>)");
    return;
  }
  send_to(s, rcp::ParamData{name, *v});
  ok(s, id, rcp::Progress::Completed);
}

void CommandServer::set(Session& s, std::uint64_t id, const rcp::Set& st) {
  if (!may_move(s, id, "SET")) return;
  if (auto err = set_param(st.name, st.value)) {
    ko(s, id, err->first, err->second);
    return;
  }
  ok(s, id, rcp::Progress::Completed);
}

void CommandServer::query_sensor(Session& s, std::uint64_t id, std::vector<std::string> labels) {
  // QUERY SENSOR [<label>, ..., <label>]; no labels: every sensor.
  for (auto& l : labels) {
    for (char& c : l) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  const auto readings = plant_.sensors();
  if (labels.empty()) {
    labels = {"encoders", "contacts", "grips", "imu"};
    if (world_) labels.push_back("objects");
  }
  auto fixed = [](double v) {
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
        d.values.push_back(fixed(readings.encoders[i]));
      }
    } else if (label == "contacts") {
      for (const auto& c : readings.contacts)
        d.values.push_back(word(c.name) + '=' + fixed(c.normal_force_n));
    } else if (label == "grips") {
      for (const auto& g : readings.grips)
        d.values.push_back(word(g.name) + '=' + fixed(g.force_n));
    } else if (label == "imu") {
      if (readings.imu) {
        const auto& m = *readings.imu;
        d.values.push_back("gyro=" + fixed(m.angular_velocity.x()) + ',' +
                           fixed(m.angular_velocity.y()) + ',' + fixed(m.angular_velocity.z()));
        d.values.push_back("accel=" + fixed(m.linear_acceleration.x()) + ',' +
                           fixed(m.linear_acceleration.y()) + ',' +
                           fixed(m.linear_acceleration.z()));
      }
    } else if (label == "objects") {
      // One line per object seen: id, x, y, z (odometry frame, m), age (s), confidence.
      if (!world_) {
        ko(s, id, rcp::code::kUnavailable,
           "QUERY SENSOR objects needs a perception component, which this robot does not have");
        return;
      }
      const double now = plant_.time_s();
      const auto decimals = [](double v, int n) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.*f", n, v);
        return std::string(buf);
      };
      for (const auto& [name, o] : world_->objects()) {
        lines.push_back(rcp::SensorData{
            label,
            {word(name), decimals(o.position.x(), 3), decimals(o.position.y(), 3),
             decimals(o.position.z(), 3), decimals(std::max(0.0, now - o.seen_s), 2),
             decimals(o.confidence, 2)}});
      }
      continue;
    } else {
      ko(s, id, rcp::code::kBadArgument,
         "unknown sensor label '" + label + "' (encoders, contacts, grips, imu" +
             (world_ ? ", objects)" : ")"));
      return;
    }
    lines.push_back(std::move(d));
  }
  for (const auto& l : lines) send_to(s, l);
  ok(s, id, rcp::Progress::Completed);
}

}  // namespace rhr::core
