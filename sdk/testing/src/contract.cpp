#include "rhr/testing/contract.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <map>
#include <mutex>

namespace rhr::testing {

namespace {

// Subjects are registered from main() (or static initialisers of a test binary) and read
// when GoogleTest expands the suites; the mutex only guards against registration racing
// a lookup, references into the map stay valid because std::map never relocates nodes.
struct Registry {
  std::mutex mutex;
  std::map<sdk::Kind, std::vector<Subject>> by_kind;
};

Registry& registry() {
  // Leaked on purpose: a subject's factory may keep a plugin library loaded, and unloading
  // it during static destruction, in no defined order, would be unsafe.
  static Registry* r = new Registry();
  return *r;
}

std::mutex& logger_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

void register_subject(Subject subject) {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.by_kind[subject.kind].push_back(std::move(subject));
}

const std::vector<Subject>& subjects(sdk::Kind kind) {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  return r.by_kind[kind];
}

sdk::ComponentContext test_context(const std::string& name, const std::string& base_dir,
                                   std::uint64_t seed) {
  const std::string logger_name = "rhr.test." + name;
  std::shared_ptr<spdlog::logger> logger;
  {
    // spdlog::get/register are individually thread-safe, but get-then-create is not.
    std::lock_guard<std::mutex> lock(logger_mutex());
    logger = spdlog::get(logger_name);
    if (!logger) {
      try {
        // Through the registry, so the logger takes the globally set level and pattern;
        // stderr keeps component logs apart from GoogleTest's report on stdout.
        logger = spdlog::stderr_color_mt(logger_name);
      } catch (const spdlog::spdlog_ex&) {
        // Registered meanwhile by someone outside this kit: use theirs.
        logger = spdlog::get(logger_name);
      }
    }
    if (!logger) {
      // Taken and dropped again meanwhile: fall back to an unregistered logger.
      logger = std::make_shared<spdlog::logger>(
          logger_name, std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
    }
  }

  sdk::ComponentContext context;
  context.role = "test";
  context.name = name;
  context.logger = std::move(logger);
  context.base_dir = base_dir;
  context.seed = seed;
  // A component tested alone has no peers.
  context.find_peer = [](const std::string&) -> sdk::Component* { return nullptr; };
  return context;
}

sdk::Params with_defaults(const std::vector<sdk::ParamSpec>& specs, const sdk::Params& overrides) {
  // apply_defaults fills only what is missing, so starting from the overrides gives
  // "defaults, then overrides" and also widens integer literals of Double parameters.
  sdk::Params merged = overrides;
  merged.apply_defaults(specs);
  return merged;
}

}  // namespace rhr::testing
