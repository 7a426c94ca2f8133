#include "teacher_host.hpp"

namespace rhr::core {

TeacherHost::TeacherHost(const RoleSpec& spec, HostServices services)
    : RoleHost(spec, std::move(services)) {}

TeacherHost::~TeacherHost() = default;

void TeacherHost::bind(const std::vector<RoleHost*>& hosts) {
  plant_ = slots().plant;
  if (plant_ || spec().teaches.empty()) return;
  for (RoleHost* h : hosts) {
    if (h->name() == spec().teaches) plant_ = h->slots().plant;
  }
}

void TeacherHost::start(const std::map<std::string, std::unique_ptr<Link>>& links) {
  (void)links;
  if (plant_) {
    log().info("teaching on the plant of role '{}'", slots().plant ? name() : spec().teaches);
  } else if (!spec().teaches.empty()) {
    log().info("robot '{}' runs in another process: demonstrations need a plant of this role",
               spec().teaches);
  }
}

}  // namespace rhr::core
