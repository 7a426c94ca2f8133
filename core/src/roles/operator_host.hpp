#pragma once
// Private to core: the host of an operator role. It connects to the robot's RCP link
// through a delayed channel and passes lines between it and the role's console.

#include <memory>
#include <optional>

#include "command_log.hpp"
#include "rhr/core/runtime/delayed_link.hpp"
#include "role_host.hpp"

namespace rhr::core {

class OperatorHost final : public RoleHost {
 public:
  OperatorHost(const RoleSpec& spec, HostServices services);
  ~OperatorHost() override;

  void start(const std::map<std::string, std::unique_ptr<Link>>& links) override;
  void close() noexcept override;
  void pump() override;
  void set_delay(const std::string& link, const DelaySpec& delay) override;
  /// True when the role has no console or its console is finished.
  bool finished() const override;
  void report(RunReport& out) const override;

 private:
  // One session tick: what arrived goes to the console, what it has to say goes out.
  void exchange(double t_s);

  std::unique_ptr<DelayedChannel> channel_;
  bool peer_closed_ = false;
  std::optional<CommandLog> log_;  // when the run is recorded
};

}  // namespace rhr::core
