#pragma once
// Private to core: what every role host shares. A host owns the components of one role,
// each in the slot the graph gave it, and the sessions and channels of that role; the
// runtime builds the links, the store and the hosts and hands them to the executor.

#include <spdlog/spdlog.h>

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "message_log.hpp"
#include "rhr/core/graph/graph.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/runtime/executor.hpp"
#include "rhr/core/runtime/run_report.hpp"
#include "rhr/sdk/console.hpp"
#include "rhr/sdk/demonstrator.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr/sdk/transport.hpp"

namespace rhr::core {

/// A link of the graph as this process holds it: its transport, created once and shared by
/// the hosts at either end.
struct Link {
  const LinkSpec* spec = nullptr;
  ComponentHandle transport;
  sdk::Transport* api = nullptr;
  sdk::Version version;  ///< the transport's interface version: 1.1 batches and waits
};

/// The rate of a host's own entries (serving, a console's session) when nothing sets one.
inline constexpr double kHostRateHz = 100;
/// Hosts never block the executor on a channel.
inline constexpr std::chrono::milliseconds kNoWait{0};

/// What the runtime gives every host when it starts it.
struct HostServices {
  const Graph* graph = nullptr;
  const Clock* clock = nullptr;
  Executor* executor = nullptr;
  /// The graph's store, or null; owned by the runtime, outlives the hosts.
  sdk::Store* store = nullptr;
  /// The store's interface version: 1.3 keeps skill requests (teaching).
  sdk::Version store_version;
  /// The delay stage a link has now (it may have been changed while running).
  std::function<DelaySpec(const std::string&)> delay_of;
  /// Changes a link's delay stage at both ends this process holds (a console's delay
  /// control); throws RuntimeError for figures that are not finite and >= 0.
  std::function<void(const std::string&, const DelaySpec&)> set_link_delay;
  /// This process runs one role only (`--role`): peers are in other processes.
  bool single_role = false;
  /// Keep what the run report needs (robots' ground truth, operators' commands).
  bool record = false;
  /// Where the links' lines go when recording; owned by the runtime.
  MessageLog* messages = nullptr;
};

/// The components of a role by slot; a null pointer is an empty slot.
struct Slots {
  sdk::Plant* plant = nullptr;
  sdk::Perception* perception = nullptr;
  sdk::Locomotion* locomotion = nullptr;
  sdk::Manipulation* manipulation = nullptr;
  sdk::Learner* learner = nullptr;
  sdk::Demonstrator* demonstrator = nullptr;
  sdk::Console* console = nullptr;
  /// Fills the slot of `kind` with `component`; false when it is not of that interface.
  bool fill(sdk::Kind kind, sdk::Component* component);
};

/// The base of the robot, teacher and operator hosts.
class RoleHost {
 public:
  RoleHost(const RoleSpec& spec, HostServices services);
  virtual ~RoleHost();
  RoleHost(const RoleHost&) = delete;
  RoleHost& operator=(const RoleHost&) = delete;

  const RoleSpec& spec() const { return spec_; }
  const std::string& name() const { return spec_.name; }
  spdlog::logger& log() const { return *log_; }
  const Slots& slots() const { return slots_; }
  /// Every component of the role by its name in the graph (slotted or not).
  const std::map<std::string, sdk::Component*>& components() const { return components_; }
  sdk::Component* component(const std::string& name) const;

  /// Takes a created component: it fills the slot the graph gave it (if any).
  /// `interface_version`: the interface the component was built against (its
  /// ComponentInfo's), which a host checks before calling what a later minor version added.
  void add(const ComponentSpec& spec, sdk::Component* component,
           sdk::Version interface_version = {});
  /// The interface version given with the component of the slot `kind`; 0.0 when none.
  sdk::Version slot_version(sdk::Kind kind) const;
  /// Called once every host holds its components, before anything is configured: a
  /// teacher finds the plant of the robot it teaches here.
  virtual void bind(const std::vector<RoleHost*>& hosts) { (void)hosts; }

  /// Starts the role's own work after its components have started: serving, connecting,
  /// and the entries it adds to the executor. `links` holds every link of this process.
  virtual void start(const std::map<std::string, std::unique_ptr<Link>>& links) = 0;
  /// Closes the role's channels and listeners; never throws.
  virtual void close() noexcept {}
  /// Releases what the delay stages of the role's channels hold, every clock step.
  virtual void pump() {}
  /// Applies a changed delay to the role's ends of `link`.
  virtual void set_delay(const std::string& link, const DelaySpec& delay) {
    (void)link;
    (void)delay;
  }
  /// False while the role has work that should keep a run without a time limit going (an
  /// operator console with lines to send).
  virtual bool finished() const { return true; }
  /// Adds what the role recorded to the run report (when HostServices::record is set).
  virtual void report(RunReport& out) const { (void)out; }

 protected:
  const HostServices& services() const { return services_; }
  Slots& mutable_slots() { return slots_; }

 private:
  const RoleSpec& spec_;
  HostServices services_;
  std::shared_ptr<spdlog::logger> log_;
  Slots slots_;
  std::map<std::string, sdk::Component*> components_;
  std::map<sdk::Kind, sdk::Version> slot_versions_;
};

/// The logger named `name`, sharing the default logger's sinks and level.
std::shared_ptr<spdlog::logger> named_logger(const std::string& name);

/// Builds the host of a role's kind.
std::unique_ptr<RoleHost> make_role_host(const RoleSpec& spec, HostServices services);

}  // namespace rhr::core
