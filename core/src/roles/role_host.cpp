#include "role_host.hpp"

#include "operator_host.hpp"
#include "robot_host.hpp"
#include "teacher_host.hpp"

namespace rhr::core {

std::shared_ptr<spdlog::logger> named_logger(const std::string& name) {
  if (auto existing = spdlog::get(name)) return existing;
  auto base = spdlog::default_logger();
  auto logger = std::make_shared<spdlog::logger>(name, base->sinks().begin(), base->sinks().end());
  logger->set_level(base->level());
  spdlog::register_logger(logger);
  return logger;
}

bool Slots::fill(sdk::Kind kind, sdk::Component* component) {
  auto put = [component](auto*& slot) {
    slot = dynamic_cast<std::remove_reference_t<decltype(*slot)>*>(component);
    return slot != nullptr;
  };
  switch (kind) {
    case sdk::Kind::Plant:
      return put(plant);
    case sdk::Kind::Perception:
      return put(perception);
    case sdk::Kind::Locomotion:
      return put(locomotion);
    case sdk::Kind::Manipulation:
      return put(manipulation);
    case sdk::Kind::Learner:
      return put(learner);
    case sdk::Kind::Demonstrator:
      return put(demonstrator);
    case sdk::Kind::Console:
      return put(console);
    case sdk::Kind::Store:
    case sdk::Kind::Transport:
      return false;  // the graph's, never a role's
  }
  return false;
}

RoleHost::RoleHost(const RoleSpec& spec, HostServices services)
    : spec_(spec), services_(std::move(services)), log_(named_logger("rhr." + spec.name)) {}

RoleHost::~RoleHost() = default;

sdk::Component* RoleHost::component(const std::string& name) const {
  auto it = components_.find(name);
  return it == components_.end() ? nullptr : it->second;
}

sdk::Version RoleHost::slot_version(sdk::Kind kind) const {
  auto it = slot_versions_.find(kind);
  return it == slot_versions_.end() ? sdk::Version{} : it->second;
}

void RoleHost::add(const ComponentSpec& spec, sdk::Component* component,
                   sdk::Version interface_version) {
  components_[spec.name] = component;
  if (!spec.slot_kind) return;
  slot_versions_[*spec.slot_kind] = interface_version;
  if (!slots_.fill(*spec.slot_kind, component)) {
    // The graph's checks make this unreachable through `rhr run`; a caller that skipped
    // check_components gets the reason.
    throw RuntimeError("roles." + spec_.name + ".components." + spec.name + ": plugin '" +
                       spec.plugin + "' does not implement the " + sdk::to_string(*spec.slot_kind) +
                       " interface its slot needs");
  }
}

std::unique_ptr<RoleHost> make_role_host(const RoleSpec& spec, HostServices services) {
  switch (spec.kind) {
    case RoleKind::Robot:
      return std::make_unique<RobotHost>(spec, std::move(services));
    case RoleKind::Teacher:
      return std::make_unique<TeacherHost>(spec, std::move(services));
    case RoleKind::Operator:
      return std::make_unique<OperatorHost>(spec, std::move(services));
  }
  throw RuntimeError("roles." + spec.name + ": unknown role kind");
}

}  // namespace rhr::core
