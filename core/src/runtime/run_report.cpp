#include "rhr/core/runtime/run_report.hpp"

#include <cmath>
#include <cstdio>

namespace rhr::core {
namespace {

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

// JSON has no NaN or infinity; a figure that is not finite is null.
std::string num(double v, int digits = 6) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string time_or_null(double t) { return t < 0 ? "null" : num(t, 9); }

}  // namespace

std::string RunReport::to_json() const {
  std::string j = "{\"graph\": " + quoted(graph) + ", \"sim_time_s\": " + num(sim_time_s, 9) +
                  ", \"wall_time_s\": " + num(wall_time_s) + ",\n \"robots\": {";
  bool first = true;
  for (const auto& [role, r] : robots) {
    j += std::string(first ? "" : ",") + "\n  " + quoted(role) +
         ": {\"base_ground_truth\": {\"x\": " + num(r.x) + ", \"y\": " + num(r.y) +
         ", \"z\": " + num(r.z) + ", \"yaw_deg\": " + num(r.yaw_deg) +
         "}, \"fell\": " + (r.fell ? "true" : "false") +
         ", \"fell_at_s\": " + time_or_null(r.fell_at_s) +
         ", \"standing_height_m\": " + num(r.standing_height_m) +
         ", \"min_base_height_m\": " + num(r.min_base_height_m) +
         ", \"max_tilt_deg\": " + num(r.max_tilt_deg) +
         ", \"distance_walked_m\": " + num(r.distance_walked_m) +
         ", \"samples\": " + std::to_string(r.samples) +
         ",\n   \"path_step_s\": " + num(r.path_step_s) + ", \"path\": [";
    for (std::size_t i = 0; i < r.path.size(); ++i) {
      const PathPoint& p = r.path[i];
      j += std::string(i == 0 ? "" : ", ") + "[" + num(p.t_s, 9) + ", " + num(p.x) + ", " +
           num(p.y) + ", " + num(p.yaw_deg, 4) + "]";
    }
    j += "]}";
    first = false;
  }
  j += std::string(robots.empty() ? "" : "\n ") + "},\n \"commands\": [";
  first = true;
  for (const CommandRecord& c : commands) {
    j += std::string(first ? "" : ",") + "\n  {\"role\": " + quoted(c.role) +
         ", \"id\": " + std::to_string(c.id) + ", \"line\": " + quoted(c.line) +
         ", \"result\": " + (c.result.empty() ? "null" : quoted(c.result)) +
         ", \"sent_s\": " + num(c.sent_s, 9) + ", \"done_s\": " + time_or_null(c.done_s) + "}";
    first = false;
  }
  j += std::string(commands.empty() ? "" : "\n ") + "],\n \"messages\": [";
  first = true;
  for (const MessageRecord& m : messages) {
    j += std::string(first ? "" : ",") + "\n  {\"link\": " + quoted(m.link) +
         ", \"from\": " + quoted(m.from) + ", \"to\": " + quoted(m.to) +
         ", \"sent_s\": " + num(m.sent_s, 9) + ", \"arrived_s\": " + num(m.arrived_s, 9) +
         ", \"line\": " + quoted(m.line) + "}";
    first = false;
  }
  j += std::string(messages.empty() ? "" : "\n ") +
       "], \"messages_dropped\": " + std::to_string(messages_dropped);
  if (!teachings.empty()) {
    j += ",\n \"teachings\": [";
    first = true;
    for (const TeachingRecord& t : teachings) {
      j += std::string(first ? "" : ",") + "\n  {\"role\": " + quoted(t.role) +
           ", \"request\": " + std::to_string(t.request) + ", \"object\": " + quoted(t.object) +
           ", \"task\": " + quoted(t.task) + ", \"reason\": " + quoted(t.reason) +
           ", \"demonstrations\": " + std::to_string(t.demonstrations) +
           ", \"version\": " + std::to_string(t.version) + ", \"outcome\": " + quoted(t.outcome) +
           ", \"start_s\": " + num(t.start_s, 9) + ", \"end_s\": " + time_or_null(t.end_s) + "}";
      first = false;
    }
    j += "\n ]";
  }
  if (!error.empty()) j += ",\n \"error\": " + quoted(error);
  return j + "}\n";
}

}  // namespace rhr::core
