#pragma once
/// @file
/// The base of every component a plugin exports, its kinds and its lifecycle.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rhr/sdk/parameter.hpp"
#include "rhr/sdk/version.hpp"

namespace spdlog {
class logger;
}

namespace rhr::sdk {

/// What a component is for. Each kind has one interface class (plant.hpp, ...), and each
/// interface has its own version.
/// The list is rhr/sdk/detail/kinds.def.
enum class Kind : std::uint8_t {
#define RHR_KIND(kind, name) kind,
#include "rhr/sdk/detail/kinds.def"
#undef RHR_KIND
};

/// All kinds, in declaration order.
const std::vector<Kind>& all_kinds();
/// Lower-case name as used in graphs and manifests ("plant", "transport", ...).
const char* to_string(Kind kind);
/// Inverse of to_string; nullopt for an unknown name.
std::optional<Kind> kind_from_string(std::string_view name);

class Component;

/// What the runtime tells a component when it configures it.
struct ComponentContext {
  std::string role;  ///< the role the component belongs to ("remote_robot")
  std::string name;  ///< its name in the role ("plant", "walk")
  /// Its own named logger ("rhr.<role>.<name>"); never null once configured.
  std::shared_ptr<spdlog::logger> logger;
  /// Directory of the graph file, against which relative paths in parameters resolve.
  std::filesystem::path base_dir;
  /// Seed for any randomness, so that runs repeat exactly.
  std::uint64_t seed = 0;
  /// Finds another component of the same role by name, or nullptr.
  std::function<Component*(const std::string&)> find_peer;

  /// A relative path resolved against base_dir; absolute paths pass through.
  std::filesystem::path resolve(const std::filesystem::path& p) const {
    return p.is_absolute() || p.empty() ? p : base_dir / p;
  }
  /// The peer named `peer_name` as interface T, or nullptr when absent or of another kind.
  template <class T>
  T* peer(const std::string& peer_name) const {
    return find_peer ? dynamic_cast<T*>(find_peer(peer_name)) : nullptr;
  }
};

/// One executor tick as a component sees it.
struct TickContext {
  double time_s = 0;        ///< clock time at the start of this tick
  double dt_s = 0;          ///< the time this tick covers: the period, until the next tick
  std::uint64_t count = 0;  ///< how many times this component ticked before
};

/// Base of all components. The runtime drives the lifecycle
/// configure -> start -> tick* -> stop; an exception from any of them stops the run
/// with an error naming the component.
class Component {
 public:
  Component() = default;
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;
  virtual ~Component();

  /// Receives validated parameters (every declared one, defaults filled in). The base
  /// keeps the context; overrides must call it first.
  virtual void configure(const ComponentContext& context, const Params& params) {
    context_ = context;
    (void)params;
  }
  /// Called once, after every component of the graph is configured.
  virtual void start() {}
  /// Called at the component's rate; never concurrently with another tick.
  virtual void tick(const TickContext& tick) { (void)tick; }
  /// Called once at the end, also after a failed tick; must not throw.
  virtual void stop() noexcept {}
  /// The rate the component wants when the graph does not set one. 0: never ticked.
  virtual double default_rate_hz() const { return 0; }

  const ComponentContext& context() const { return context_; }
  /// The component's logger (a null sink before configure).
  spdlog::logger& log() const;

 private:
  ComponentContext context_;
};

}  // namespace rhr::sdk
