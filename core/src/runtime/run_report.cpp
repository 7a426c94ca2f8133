#include "rhr/core/runtime/run_report.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "rhr/sdk/paths.hpp"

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

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// The code of a final `KO <code> <text>`, or 0 for anything else.
int ko_code(const std::string& result) {
  if (!starts_with(result, "KO ")) return 0;
  return std::atoi(result.c_str() + 3);
}

}  // namespace

std::vector<SubtaskRecord> judge_subtasks(const std::vector<SubtaskSpec>& specs,
                                          const std::vector<CommandRecord>& commands,
                                          const std::map<std::string, RobotRecord>& robots) {
  // An object's place at the start and the end, from the first robot whose plant has it.
  const auto where = [&](const std::string& id, bool end) -> const std::array<double, 3>* {
    for (const auto& [role, r] : robots) {
      const auto& objects = end ? r.objects_end : r.objects_start;
      if (auto it = objects.find(id); it != objects.end()) return &it->second;
    }
    return nullptr;
  };
  char buf[160];
  std::vector<SubtaskRecord> out;
  for (const SubtaskSpec& spec : specs) {
    SubtaskRecord r;
    r.name = spec.name;
    const auto counts = [&](const CommandRecord& c) {
      return spec.role.empty() || c.role == spec.role;
    };
    std::size_t first = commands.size(), last = commands.size();
    for (std::size_t i = 0; i < commands.size(); ++i) {
      if (!counts(commands[i])) continue;
      if (first == commands.size()) {
        if (starts_with(commands[i].line, spec.from)) first = i;
      }
      if (first != commands.size() && starts_with(commands[i].line, spec.to)) last = i;
    }
    if (first == commands.size()) {
      r.why = "no command began with '" + spec.from + "'";
    } else if (last == commands.size()) {
      r.start_s = commands[first].sent_s;
      r.why = "no command after '" + commands[first].line + "' began with '" + spec.to + "'";
    } else {
      r.start_s = commands[first].sent_s;
      r.end_s = commands[last].done_s;
      r.ok = true;
      for (std::size_t i = first; i <= last; ++i) {
        const CommandRecord& c = commands[i];
        if (!counts(c)) continue;
        ++r.commands;
        if (!r.ok) continue;
        const int code = ko_code(c.result);
        bool allowed = false;
        for (int a : spec.allow) allowed = allowed || (code == a && i != last);
        if (c.result == "COMPLETED" || allowed) continue;
        r.ok = false;
        r.why = "'" + c.line + "': " + (c.result.empty() ? "no final answer" : c.result);
      }
    }
    if (r.ok && !spec.on_object.empty()) {
      const auto* o = where(spec.on_object, true);
      const auto* p = where(spec.on_place, true);
      if (!o || !p) {
        r.ok = false;
        r.why = "no ground truth of " + spec.on_object + " and " + spec.on_place;
      } else {
        const double off = std::hypot((*o)[0] - (*p)[0], (*o)[1] - (*p)[1]);
        if (off > 0.15 || (*o)[2] <= (*p)[2]) {
          r.ok = false;
          std::snprintf(buf, sizeof buf,
                        " is not on %s in ground truth: it ended at (%.3f, %.3f, %.3f), "
                        "%.3f m from its centre",
                        spec.on_place.c_str(), (*o)[0], (*o)[1], (*o)[2], off);
          r.why = spec.on_object + buf;
        }
      }
    }
    if (r.ok && !spec.lifted.empty()) {
      const auto* a = where(spec.lifted, false);
      const auto* b = where(spec.lifted, true);
      if (!a || !b || (*b)[2] - (*a)[2] < 0.03) {
        r.ok = false;
        std::snprintf(buf, sizeof buf,
                      " was not lifted in ground truth: it rose %.3f m (at least 0.03)",
                      a && b ? (*b)[2] - (*a)[2] : 0.0);
        r.why = spec.lifted + buf;
      }
    }
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<KeepOutCircle> read_keepout_map(const std::filesystem::path& file) {
  const std::string name = file.string();
  // A regular file of at most 1 MiB (a FIFO or /dev/zero does not hang the run).
  const std::string text = sdk::read_data_file(file, 1u << 20);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(name + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  const auto where = [&](const YAML::Node& n) {
    return name + ":" + std::to_string(n.Mark().line + 1);
  };
  if (!root.IsMap() || !root["rhr_keepout_map"]) {
    throw std::runtime_error(name + ": not a keep-out map (no 'rhr_keepout_map: 1')");
  }
  std::vector<KeepOutCircle> out;
  const YAML::Node circles = root["circles"];
  if (!circles) return out;
  if (!circles.IsSequence()) throw std::runtime_error(where(circles) + ": circles must be a list");
  for (const YAML::Node& c : circles) {
    KeepOutCircle k;
    try {
      if (!c.IsMap() || !c["at"] || !c["at"].IsSequence() || c["at"].size() != 2 || !c["radius"]) {
        throw std::runtime_error("a circle needs at: [x, y] and radius");
      }
      k.x = c["at"][0].as<double>();
      k.y = c["at"][1].as<double>();
      k.radius = c["radius"].as<double>();
      if (c["name"]) k.name = c["name"].as<std::string>();
    } catch (const YAML::Exception& e) {
      throw std::runtime_error(where(c) + ": " + e.msg);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(where(c) + ": " + e.what());
    }
    if (!std::isfinite(k.x) || !std::isfinite(k.y) || !(k.radius > 0) || !std::isfinite(k.radius)) {
      throw std::runtime_error(where(c) + ": a circle needs a finite centre and a radius > 0");
    }
    out.push_back(std::move(k));
  }
  return out;
}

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
    j += "]";
    for (const auto* objects : {&r.objects_start, &r.objects_end}) {
      j += std::string(",\n   \"") +
           (objects == &r.objects_start ? "objects_start" : "objects_end") + "\": {";
      bool first_object = true;
      for (const auto& [id, p] : *objects) {
        j += std::string(first_object ? "" : ", ") + quoted(id) + ": [" + num(p[0]) + ", " +
             num(p[1]) + ", " + num(p[2]) + "]";
        first_object = false;
      }
      j += "}";
    }
    j += "}";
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
       "], \"messages_dropped\": " + std::to_string(messages_dropped) + ",\n \"subtasks\": [";
  first = true;
  for (const SubtaskRecord& t : subtasks) {
    j += std::string(first ? "" : ",") + "\n  {\"name\": " + quoted(t.name) +
         ", \"ok\": " + (t.ok ? "true" : "false") + ", \"start_s\": " + time_or_null(t.start_s) +
         ", \"end_s\": " + time_or_null(t.end_s) + ", \"commands\": " + std::to_string(t.commands) +
         (t.why.empty() ? "" : ", \"why\": " + quoted(t.why)) + "}";
    first = false;
  }
  j += std::string(subtasks.empty() ? "" : "\n ") + "],\n \"snapshots\": [";
  first = true;
  for (const Snapshot& p : snapshots) {
    j += std::string(first ? "" : ", ") + "{\"robot\": " + quoted(p.robot) +
         ", \"t_s\": " + num(p.t_s, 9) + ", \"objects\": [";
    for (std::size_t i = 0; i < p.objects.size(); ++i) {
      j += (i ? ", " : "") + quoted(p.objects[i]);
    }
    j += "]}";
    first = false;
  }
  j += "]";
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
