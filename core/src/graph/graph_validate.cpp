// validate_components: the components' own checks of what their parameters name (files,
// addresses, values that must agree), and the robots' users files, reported at the
// graph's locations before anything is created.
#include <filesystem>

#include "rhr/core/graph/graph.hpp"
#include "rhr/core/plugin/load_error.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/roles/users.hpp"

namespace rhr::core {

namespace {

using Endpoint = sdk::ValidationContext::Endpoint;
using Use = sdk::ValidationContext::Use;

bool same_place(const SourceLocation& a, const SourceLocation& b) {
  return a.file == b.file && a.line == b.line && a.column == b.column;
}

class Validation {
 public:
  Validation(const Graph& graph, const PluginLoader& loader) : graph_(graph), loader_(loader) {}

  std::vector<Diagnostic> diags;

  // Runs the component's hook, if its plugin has one; `link` is set for a link's transport.
  void component(const ComponentSpec& c, const std::string& role,
                 std::vector<Endpoint> endpoints = {}, const LinkSpec* link = nullptr) {
    if (c.plugin.empty()) return;
    ComponentInfo info;
    try {
      info = loader_.describe(c.plugin);
    } catch (const LoadError&) {
      return;  // check_components reported it
    }
    if (!info.validate) return;
    sdk::ValidationContext v;
    v.component.role = role;
    v.component.name = c.name;
    v.component.base_dir = graph_.base_dir;
    v.component.seed = graph_.seed;
    v.endpoints = std::move(endpoints);
    try {
      info.validate(c.params, v);
    } catch (const std::exception& e) {
      diags.push_back(
          {c.where, c.path, "plugin '" + c.plugin + "': its validate() failed: " + e.what()});
    } catch (...) {
      diags.push_back({c.where, c.path,
                       "plugin '" + c.plugin + "': its validate() threw a non-standard exception"});
    }
    for (const auto& p : v.problems()) report(c, link, v, p);
  }

  void users_file(const RoleSpec& r) {
    if (r.users_file.empty()) return;
    const std::filesystem::path p(r.users_file);
    const auto file = p.is_absolute() ? p : graph_.base_dir / p;
    try {
      UserDirectory::load(file);
    } catch (const std::exception& e) {
      diags.push_back({r.users_where.line > 0 ? r.users_where : r.where,
                       "roles." + r.name + ".serves.users", e.what()});
    }
  }

 private:
  void report(const ComponentSpec& c, const LinkSpec* link, const sdk::ValidationContext& v,
              const sdk::ValidationContext::Problem& p) {
    if (p.endpoint >= 0 && link && static_cast<std::size_t>(p.endpoint) < v.endpoints.size()) {
      const bool written = !same_place(link->address_where, link->where);
      diags.push_back({link->address_where, "links." + link->name + ".address",
                       p.message + (written ? "" : " (a link's address defaults to its name)")});
      return;
    }
    if (p.parameter.empty()) {
      diags.push_back({c.where, c.path, p.message});
      return;
    }
    const std::string path = c.path + ".params." + p.parameter;
    for (const RawParam& raw : c.raw_params) {
      if (raw.name == p.parameter) {
        diags.push_back({raw.value_where, path, p.message});
        return;
      }
    }
    // Not written in the graph: the default was used.
    std::string message = p.message;
    if (c.params.has(p.parameter)) {
      message = "the default " + sdk::to_string(c.params.value(p.parameter)) + ": " + message;
    }
    diags.push_back({c.where, path, message});
  }

  const Graph& graph_;
  const PluginLoader& loader_;
};

}  // namespace

void validate_components(const Graph& graph, const PluginLoader& loader,
                         const std::string& only_role) {
  Validation v(graph, loader);
  std::vector<const RoleSpec*> roles;
  for (const auto& r : graph.roles) {
    if (only_role.empty() || r.name == only_role) roles.push_back(&r);
  }
  if (graph.store) v.component(*graph.store, "");
  // A link's transport is made only when a role being run serves or connects to it.
  for (const auto& l : graph.links) {
    std::vector<Endpoint> endpoints;
    for (const RoleSpec* r : roles) {
      if (r->serves_rcp == l.name) endpoints.push_back({l.address, Use::Listen});
      if (r->connects_rcp == l.name) endpoints.push_back({l.address, Use::Connect});
      if (r->serves_video == l.name) endpoints.push_back({l.address, Use::Listen});
      if (r->connects_video == l.name) endpoints.push_back({l.address, Use::Connect});
    }
    if (!endpoints.empty()) v.component(l.transport, "", std::move(endpoints), &l);
  }
  for (const RoleSpec* r : roles) {
    for (const auto& c : r->components) v.component(c, r->name);
    if (r->kind == RoleKind::Robot) v.users_file(*r);
  }
  if (!v.diags.empty()) throw GraphError(std::move(v.diags));
}

}  // namespace rhr::core
