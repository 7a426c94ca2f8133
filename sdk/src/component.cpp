#include "rhr/sdk/component.hpp"

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include "rhr/sdk/types.hpp"

namespace rhr::sdk {

const std::vector<Kind>& all_kinds() {
  static const std::vector<Kind> kinds = {Kind::Plant,        Kind::Perception,   Kind::Locomotion,
                                          Kind::Manipulation, Kind::Learner,      Kind::Store,
                                          Kind::Transport,    Kind::Demonstrator, Kind::Console};
  return kinds;
}

const char* to_string(Kind kind) {
  switch (kind) {
    case Kind::Plant:
      return "plant";
    case Kind::Perception:
      return "perception";
    case Kind::Locomotion:
      return "locomotion";
    case Kind::Manipulation:
      return "manipulation";
    case Kind::Learner:
      return "learner";
    case Kind::Store:
      return "store";
    case Kind::Transport:
      return "transport";
    case Kind::Demonstrator:
      return "demonstrator";
    case Kind::Console:
      return "console";
  }
  return "?";
}

std::optional<Kind> kind_from_string(std::string_view name) {
  for (Kind k : all_kinds()) {
    if (name == to_string(k)) return k;
  }
  return std::nullopt;
}

const char* to_string(MotionStatus status) {
  switch (status) {
    case MotionStatus::Idle:
      return "idle";
    case MotionStatus::Running:
      return "running";
    case MotionStatus::Completed:
      return "completed";
    case MotionStatus::Stopped:
      return "stopped";
    case MotionStatus::Failed:
      return "failed";
  }
  return "?";
}

spdlog::logger& Component::log() const {
  if (context_.logger) return *context_.logger;
  // Unconfigured components (unit tests that construct one directly) log nowhere.
  static const std::shared_ptr<spdlog::logger> silent = std::make_shared<spdlog::logger>(
      "rhr.unconfigured", std::make_shared<spdlog::sinks::null_sink_mt>());
  return *silent;
}

}  // namespace rhr::sdk
