#include "rhr/sdk/component.hpp"

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include "rhr/sdk/types.hpp"

namespace rhr::sdk {

const std::vector<Kind>& all_kinds() {
  static const std::vector<Kind> kinds = {
#define RHR_KIND(kind, name) Kind::kind,
#include "rhr/sdk/detail/kinds.def"
#undef RHR_KIND
  };
  return kinds;
}

const char* to_string(Kind kind) {
  switch (kind) {
#define RHR_KIND(kind, name) \
  case Kind::kind:           \
    return #name;
#include "rhr/sdk/detail/kinds.def"
#undef RHR_KIND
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
