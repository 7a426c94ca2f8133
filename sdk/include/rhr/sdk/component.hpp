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

/// What a component's optional static `validate()` is told, and where it reports what it
/// finds. `rhr validate` and `rhr run` call it after checking the graph's parameters
/// against their ParamSpecs and before creating any component, and print each problem at
/// the graph's file:line:col of the parameter (or address) it names.
///
/// A component opts in by declaring, beside `parameters()` (SDK 1.1; RHR_REGISTER_COMPONENT
/// finds it, see plugin.hpp):
///
/// ```cpp
/// static void validate(const rhr::sdk::Params& params, rhr::sdk::ValidationContext& v);
/// ```
///
/// It checks what the declared types and ranges cannot: that the files a parameter names
/// exist, are regular files and parse; that values agree with each other and with those
/// files; that a transport's addresses are well formed. It gets the parameters configure()
/// would get (defaults filled in) and must not start anything: no sockets, threads or
/// written files, and no waiting on the network. Whatever configure() would refuse it
/// should report, so that a graph `rhr validate` accepts does not fail at `rhr run`.
class ValidationContext {
 public:
  /// The context configure() would get (role, name, base_dir, seed), so that paths resolve
  /// the same way (find_data_file). No logger and no peers: nothing runs yet.
  ComponentContext component;

  /// How the graph uses a transport's address.
  enum class Use : std::uint8_t {
    Listen,   ///< a robot role serves the link
    Connect,  ///< an operator role connects to it
  };
  struct Endpoint {
    std::string address;
    Use use = Use::Listen;
  };
  /// For a transport: each address its link is served or connected on by the roles being
  /// checked. Empty for every other kind.
  std::vector<Endpoint> endpoints;

  /// One problem found.
  struct Problem {
    std::string parameter;  ///< the parameter at fault; empty: the component as a whole
    int endpoint = -1;      ///< the index in `endpoints` when an address is at fault
    std::string message;    ///< why, phrased for a user (may start with a file:line:col)
  };

  /// Reports a problem with `parameter` (empty: with the component as a whole).
  void error(std::string parameter, std::string message) {
    problems_.push_back({std::move(parameter), -1, std::move(message)});
  }
  /// Reports a problem with the address endpoints[index].
  void endpoint_error(std::size_t index, std::string message) {
    problems_.push_back({{}, static_cast<int>(index), std::move(message)});
  }
  const std::vector<Problem>& problems() const { return problems_; }

 private:
  std::vector<Problem> problems_;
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
