#include <algorithm>
#include <sstream>

#include "graph_nodes.hpp"
#include "rhr/core/graph/graph.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/text.hpp"

namespace rhr::core {

using namespace graph_text;

namespace {

// Converts a YAML value to the declared type; returns the problem or "".
std::string convert(const YAML::Node& n, const sdk::ParamSpec& spec, sdk::ParamValue& out) {
  using sdk::ParamType;
  auto type_error = [&](const char* expected) {
    return std::string("expected ") + expected + ", got " + node_type(n) +
           (n.IsScalar() ? " '" + n.Scalar() + "'" : "");
  };
  switch (spec.type) {
    case ParamType::Bool:
      if (n.IsScalar() && (n.Scalar() == "true" || n.Scalar() == "false")) {
        out = n.Scalar() == "true";
        return {};
      }
      return type_error("true or false");
    case ParamType::Int:
      if (n.IsScalar()) {
        if (auto v = parse_int(n.Scalar())) {
          out = *v;
          return {};
        }
      }
      return type_error("an integer");
    case ParamType::Double:
      if (n.IsScalar()) {
        if (auto v = parse_double(n.Scalar())) {
          out = *v;
          return {};
        }
      }
      return type_error("a number");
    case ParamType::String:
      if (n.IsScalar()) {
        out = n.Scalar();
        return {};
      }
      return type_error("a string");
    case ParamType::Vector: {
      if (!n.IsSequence()) return type_error("a list of numbers");
      std::vector<double> v;
      for (std::size_t i = 0; i < n.size(); ++i) {
        auto d = n[i].IsScalar() ? parse_double(n[i].Scalar()) : std::nullopt;
        if (!d) return "element " + std::to_string(i) + ": expected a number";
        v.push_back(*d);
      }
      out = std::move(v);
      return {};
    }
    case ParamType::StringList: {
      if (!n.IsSequence()) return type_error("a list of strings");
      std::vector<std::string> v;
      for (std::size_t i = 0; i < n.size(); ++i) {
        if (!n[i].IsScalar()) return "element " + std::to_string(i) + ": expected a string";
        v.push_back(n[i].Scalar());
      }
      out = std::move(v);
      return {};
    }
  }
  return "unsupported parameter type";
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

const std::vector<Slot>& slots_of(RoleKind kind) {
  using K = sdk::Kind;
  static const std::vector<Slot> robot = {{K::Plant, true},
                                          {K::Perception, false},
                                          {K::Locomotion, false},
                                          {K::Manipulation, false},
                                          {K::Learner, false}};
  static const std::vector<Slot> teacher = {
      {K::Plant, true}, {K::Demonstrator, true}, {K::Learner, true}, {K::Manipulation, false}};
  static const std::vector<Slot> op = {{K::Console, true}};
  switch (kind) {
    case RoleKind::Robot:
      return robot;
    case RoleKind::Teacher:
      return teacher;
    case RoleKind::Operator:
      return op;
  }
  return robot;
}

void check_roles(const Graph& graph) {
  std::vector<Diagnostic> diags;
  for (const auto& r : graph.roles) {
    for (const Slot& slot : slots_of(r.kind)) {
      if (!slot.required) continue;
      const bool filled =
          std::any_of(r.components.begin(), r.components.end(),
                      [&](const ComponentSpec& c) { return c.slot_kind == slot.kind; });
      if (filled) continue;
      const char* k = sdk::to_string(slot.kind);
      // A teacher may work on the plant of the robot it teaches.
      if (slot.kind == sdk::Kind::Plant && r.kind == RoleKind::Teacher && !r.teaches.empty()) {
        continue;
      }
      std::string msg = std::string(r.kind == RoleKind::Operator ? "an " : "a ") +
                        to_string(r.kind) + " role needs a " + k + " (a component named '" + k +
                        "' or with kind: " + k + ")";
      if (slot.kind == sdk::Kind::Plant && r.kind == RoleKind::Teacher) {
        msg += ", or 'teaches:' naming the robot whose plant it uses";
      }
      diags.push_back({r.where, "roles." + r.name + ".components", msg});
    }
  }
  if (!diags.empty()) throw GraphError(std::move(diags));
}

void check_components(Graph& graph, const PluginLoader& loader) {
  std::vector<Diagnostic> diags;
  std::vector<ComponentSpec*> all;
  if (graph.store) all.push_back(&*graph.store);
  for (auto& l : graph.links) all.push_back(&l.transport);
  for (auto& r : graph.roles) {
    for (auto& c : r.components) all.push_back(&c);
  }
  const auto names = loader.catalog().names();
  for (ComponentSpec* c : all) {
    if (c->rate_hz > 0 && c->rate_hz * graph.step_s > 1.0 + 1e-9) {
      std::ostringstream os;
      os << "rate " << c->rate_hz << " Hz is faster than the clock step allows ("
         << 1.0 / graph.step_s << " Hz)";
      diags.push_back({c->where, c->path + ".rate_hz", os.str()});
    }
    if (c->plugin.empty()) continue;
    const SourceLocation plugin_at = c->plugin_where.line > 0 ? c->plugin_where : c->where;
    const std::string plugin_path = c->path + ".plugin";
    ComponentInfo info;
    try {
      info = loader.describe(c->plugin);
    } catch (const LoadError& e) {
      if (e.code() == LoadErrorCode::NotFound) {
        std::string where;
        for (const auto& s : e.searched()) where += (where.empty() ? "" : ", ") + s.dir.string();
        diags.push_back({plugin_at, plugin_path,
                         "unknown plugin '" + c->plugin + "'" + did_you_mean(c->plugin, names) +
                             " (searched: " + (where.empty() ? "nothing" : where) + ")"});
      } else {
        diags.push_back({plugin_at, plugin_path, first_line(e.what())});
      }
      continue;
    }
    if (c->slot_kind && info.kind != *c->slot_kind) {
      diags.push_back({plugin_at, plugin_path,
                       "plugin '" + c->plugin + "' is a " + sdk::to_string(info.kind) +
                           "; this slot needs a " + sdk::to_string(*c->slot_kind)});
      continue;
    }
    c->kind = info.kind;
    std::vector<std::string> declared;
    for (const auto& s : info.parameters) declared.push_back(s.name);
    sdk::Params params;
    for (std::size_t pi = 0; pi < c->raw_params.size(); ++pi) {
      const RawParam& raw = c->raw_params[pi];
      const std::string& pname = raw.name;
      const YAML::Node& node = c->nodes->values[pi];
      const std::string ppath = c->path + ".params." + pname;
      const sdk::ParamSpec* spec = nullptr;
      for (const auto& s : info.parameters) {
        if (s.name == pname) spec = &s;
      }
      if (!spec) {
        diags.push_back({raw.key_where, ppath,
                         "unknown parameter '" + pname + "' of plugin '" + c->plugin + "'" +
                             did_you_mean(pname, declared)});
        continue;
      }
      sdk::ParamValue v;
      std::string problem = convert(node, *spec, v);
      if (problem.empty()) problem = spec->check(v);
      if (!problem.empty()) {
        diags.push_back({raw.value_where, ppath, problem});
        continue;
      }
      params.set(pname, std::move(v));
    }
    for (const auto& s : info.parameters) {
      const bool given = std::any_of(c->raw_params.begin(), c->raw_params.end(),
                                     [&](const RawParam& p) { return p.name == s.name; });
      if (!s.default_value && !given) {
        diags.push_back({c->where, c->path + ".params",
                         "missing required parameter '" + s.name + "' (" + sdk::to_string(s.type) +
                             (s.doc.empty() ? "" : ": " + s.doc) + ")"});
      }
    }
    params.apply_defaults(info.parameters);
    c->params = std::move(params);
  }
  if (!diags.empty()) throw GraphError(std::move(diags));
}

}  // namespace rhr::core
