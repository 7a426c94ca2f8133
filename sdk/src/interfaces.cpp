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
}  // namespace rhr::sdk
