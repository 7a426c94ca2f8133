#pragma once
/// @file
/// Role graphs: a YAML file naming roles, their components, the links between them and
/// the store, with every node's file, line and column kept for messages.

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rhr/core/roles/rcp_limits.hpp"
#include "rhr/sdk/component.hpp"
#include "rhr/sdk/parameter.hpp"

namespace rhr::core {

class PluginLoader;

/// A place in a graph file (1-based line and column; 0 when unknown).
struct SourceLocation {
  std::string file;
  int line = 0;
  int column = 0;
  std::string str() const;
};

/// One problem found in a graph: `file:line:col: path.to.node: message`.
struct Diagnostic {
  SourceLocation where;
  std::string path;  ///< dotted path of the node ("roles.robot.components.plant")
  std::string message;
  std::string str() const;
};

/// Every problem of a graph at once; what() lists them one per line.
class GraphError : public std::runtime_error {
 public:
  explicit GraphError(std::vector<Diagnostic> diagnostics);
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

enum class RoleKind { Robot, Teacher, Operator };
const char* to_string(RoleKind kind);

enum class ClockMode { Simulated, Wall };

/// A parameter as the graph file writes it, before it is checked against its plugin.
struct RawParam {
  std::string name;
  std::string text;  ///< the value as YAML text ("0.5", "[1, 2]")
  SourceLocation key_where;
  SourceLocation value_where;
};

namespace detail {
struct ComponentNodes;  // the parsed YAML of a component, private to core
}

/// A component of a role, a link's transport or the store: a plugin and its parameters.
/// In a role, `slot_kind` is the slot the component fills: its name when that is a kind's
/// ("plant", "perception", ...), else its `kind:`; a component with neither fills no slot
/// (it ticks and is reachable by name, but its role's own work does not use it).
struct ComponentSpec {
  std::string name;
  std::string plugin;
  std::optional<sdk::Kind> slot_kind;  ///< the kind the graph requires, if any
  sdk::Kind kind = sdk::Kind::Plant;   ///< the plugin's kind (after checking)
  double rate_hz = -1;                 ///< < 0: the component's default
  sdk::Params params;                  ///< checked, defaults filled (after checking)
  SourceLocation where;
  std::string path;  ///< dotted path, for messages
  /// Parameters as written, in file order.
  std::vector<RawParam> raw_params;
  SourceLocation plugin_where;  ///< where the plugin's name is written
  /// The parsed values of raw_params, which check_components converts.
  std::shared_ptr<const detail::ComponentNodes> nodes;
};

/// The delay stage of a link (seed §3.3.1).
struct DelaySpec {
  double one_way_s = 0;      ///< each direction
  double jitter_s = 0;       ///< uniform in [0, jitter_s], never reordering
  double bandwidth_bps = 0;  ///< 0: unlimited
  /// Bytes a direction holds in flight, as a real link's buffers would; beyond it, send
  /// reports Full (a message is always taken when nothing is in flight). A day of Mars
  /// delay at a camera's rate needs more than the default: raise it.
  double queue_bytes = 64.0 * 1024 * 1024;
  bool active() const { return one_way_s > 0 || jitter_s > 0 || bandwidth_bps > 0; }
};

struct LinkSpec {
  std::string name;
  ComponentSpec transport;
  std::string address;  ///< defaults to the link's name
  DelaySpec delay;
  /// The robot's liveness rule on this link (`liveness_s:`): while motions run, a
  /// controller that sends no line for this long loses them and control. 0: off, the
  /// default, for long-delay links whose robot must act on its own (docs/rcp.md).
  double liveness_s = 0;
  SourceLocation where;
  SourceLocation address_where;  ///< where `address:` is written; `where` when it is not
};

struct RoleSpec {
  std::string name;
  RoleKind kind = RoleKind::Robot;
  std::vector<ComponentSpec> components;
  std::string serves_rcp;    ///< robot: the link it serves RCP on
  std::string connects_rcp;  ///< operator: the link it connects to
  /// robot: `serves: { video: LINK }`, the link it streams its head cameras on (needs a
  /// perception component: each frame carries its detections); operator: `connects: {
  /// video: LINK }`, the link it takes them from. Lossy by design (docs/rcp.md, "Video").
  std::string serves_video;
  std::string connects_video;
  std::string users_file;      ///< robot: `serves: { users: FILE }`, relative to the graph
  SourceLocation users_where;  ///< where the users file is named
  /// robot: `serves: { limits: {...}, runtime: {...} }`, the RCP server's limits and the
  /// values and bounds of its runtime parameters (docs/rcp.md, "Limits")
  RcpServing rcp;
  std::string teaches;  ///< teacher: the robot role it teaches
  SourceLocation where;
};

/// A part of a mission, judged from the commands an operator sent (`report: { subtasks:
/// [...] }`): it starts with the first command whose line begins with `from`, ends with the
/// last one after it that begins with `to`, and is done when that command completed and no
/// command between failed with a code outside `allow`.
struct SubtaskSpec {
  std::string name;
  std::string role;  ///< the operator role whose commands count; "" for any
  std::string from, to;
  std::vector<int> allow;  ///< KO codes a command inside may end with (e.g. 452)
  /// What must hold in the plant's ground truth at the end of the run as well (the
  /// commands' word is not enough): `on: [object, place]` — the object rests on the place
  /// (within 0.15 m of its centre on the ground, above it); `lifted: object` — the object
  /// ended at least 3 cm above where it started.
  std::string on_object, on_place, lifted;
  SourceLocation where;
};

/// What `rhr run --report` adds for this graph (`report:`).
struct ReportSpec {
  /// A keep-out map (`rhr_keepout_map: 1`, as lipm_walk reads) drawn under the robots'
  /// paths in the HTML report; relative to the graph's directory.
  std::filesystem::path map;
  std::vector<SubtaskSpec> subtasks;
};

/// A parsed role graph.
struct Graph {
  std::filesystem::path file;
  std::filesystem::path base_dir;  ///< relative paths in the graph resolve here
  std::string name;
  ClockMode clock_mode = ClockMode::Simulated;
  double step_s = 0.001;
  std::uint64_t seed = 1;
  std::vector<std::filesystem::path> plugin_paths;  ///< resolved against base_dir
  std::optional<ComponentSpec> store;
  std::vector<LinkSpec> links;
  std::vector<RoleSpec> roles;
  ReportSpec report;

  const RoleSpec* role(const std::string& name) const;
  const LinkSpec* link(const std::string& name) const;
};

/// Largest graph file accepted.
inline constexpr std::uintmax_t kMaxGraphBytes = 4u << 20;

/// A value put into a graph before it is checked (`rhr run GRAPH --set PATH=VALUE`), so
/// that one file serves several deployments: `store.params.url=postgresql://...`,
/// `links.earth_moon.plugin=tcp`, `roles.robot.components.plant.params.scene=...`. `path`
/// names mapping keys from the top, separated by dots (missing ones are added); `value` is
/// read as YAML (`{ one_way_s: 600 }` is a mapping, `1.3` a number).
struct GraphOverride {
  std::string path;
  std::string value;
};

/// Reads and checks the structure of a graph file (keys, types, names, references), with
/// `overrides` applied in order. Throws GraphError with every problem found.
Graph parse_graph(const std::filesystem::path& file,
                  const std::vector<GraphOverride>& overrides = {});
/// Same, from text; `file` names it in messages and sets base_dir.
Graph parse_graph_text(const std::string& text, const std::filesystem::path& file,
                       const std::vector<GraphOverride>& overrides = {});

/// A slot a role kind has: the kind of component that fills it, and whether the role
/// needs it filled.
struct Slot {
  sdk::Kind kind;
  bool required = false;
};
/// The slots of a role kind, in the order `rhr validate` prints them: a robot has a plant
/// (needed), perception, locomotion, manipulation and a learner; a teacher a plant, a
/// demonstrator and a learner (all needed; the plant may be that of the robot it teaches)
/// and a manipulation (to reproduce what it taught once before uploading it); an operator
/// a console (needed).
const std::vector<Slot>& slots_of(RoleKind kind);

/// Checks every component against its plugin: the plugin exists, is of the slot's kind,
/// and the parameters are known, present, well-typed and in range. Fills kind and
/// params. Loads plugin libraries to read their descriptors but constructs nothing.
/// Throws GraphError with every problem found.
void check_components(Graph& graph, const PluginLoader& loader);

/// Checks that every role has the components its kind needs (slots_of). `rhr validate` and
/// `rhr run` check this after check_components; the parse itself already refuses a slot
/// filled twice and a slot the role's kind does not have. Throws GraphError.
void check_roles(const Graph& graph);

/// Checks what the parameters and files of a checked graph mean, without creating or
/// starting anything, so that what `rhr run` would refuse `rhr validate` reports first, at
/// the graph's file:line:col: each component whose plugin has a validate() hook
/// (sdk::ValidationContext; a transport is told the addresses its link is served and
/// connected on), and each robot role's users file. With `only_role`, only that role, the
/// links it serves or connects to and the store are checked (what `rhr run --role` starts).
/// Call after check_components and check_roles. Throws GraphError with every problem.
void validate_components(const Graph& graph, const PluginLoader& loader,
                         const std::string& only_role = "");

}  // namespace rhr::core
