// Out-of-line destructors give each interface one home for its vtable and type_info (in
// librhr_sdk), so dynamic_cast works across plugin libraries loaded with RTLD_LOCAL.
#include "rhr/sdk/console.hpp"
#include "rhr/sdk/demonstrator.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr/sdk/transport.hpp"

namespace rhr::sdk {
Component::~Component() = default;
#define RHR_KIND(kind, name) kind::~kind() = default;
#include "rhr/sdk/detail/kinds.def"
#undef RHR_KIND
Policy::~Policy() = default;
Channel::~Channel() = default;
Listener::~Listener() = default;

BatchSent Channel::send_batch(const std::vector<std::string>& messages) {
  BatchSent r;
  for (const auto& m : messages) {
    r.status = send(m);
    if (r.status != SendStatus::Sent) return r;
    ++r.sent;
  }
  return r;
}

int Channel::wait_handle() const { return -1; }

const char* to_string(GaitPhase phase) {
  switch (phase) {
    case GaitPhase::Standing:
      return "standing";
    case GaitPhase::DoubleSupport:
      return "double_support";
    case GaitPhase::LeftSupport:
      return "left_support";
    case GaitPhase::RightSupport:
      return "right_support";
  }
  return "?";
}

const char* to_string(LocomotionFailure::Reason reason) {
  switch (reason) {
    case LocomotionFailure::None:
      return "none";
    case LocomotionFailure::Fell:
      return "fell";
    case LocomotionFailure::Unreachable:
      return "target unreachable";
    case LocomotionFailure::Blocked:
      return "blocked";
    case LocomotionFailure::Fault:
      return "fault";
  }
  return "?";
}

const char* to_string(ManipulationFailure::Reason reason) {
  switch (reason) {
    case ManipulationFailure::None:
      return "none";
    case ManipulationFailure::Unreachable:
      return "target unreachable";
    case ManipulationFailure::GraspMissed:
      return "grasp missed";
    case ManipulationFailure::ObjectLost:
      return "object lost";
    case ManipulationFailure::JointLimit:
      return "joint limit";
    case ManipulationFailure::Timeout:
      return "timed out";
    case ManipulationFailure::Fault:
      return "fault";
  }
  return "?";
}
}  // namespace rhr::sdk
