#pragma once
// Private to core: the host of a teacher role. It owns the role's demonstrator and learner
// and works on a plant: its own, or that of the robot role it teaches (`teaches:`) when
// that robot runs in this process.

#include "role_host.hpp"

namespace rhr::core {

class TeacherHost final : public RoleHost {
 public:
  TeacherHost(const RoleSpec& spec, HostServices services);
  ~TeacherHost() override;

  /// Finds the plant of the taught robot when the role has none of its own.
  void bind(const std::vector<RoleHost*>& hosts) override;
  void start(const std::map<std::string, std::unique_ptr<Link>>& links) override;

  /// The plant demonstrations are recorded on: the role's own or the taught robot's; null
  /// when the taught robot runs in another process.
  sdk::Plant* plant() const { return plant_; }

 private:
  sdk::Plant* plant_ = nullptr;
};

}  // namespace rhr::core
