#include "rhr/core/graph/graph.hpp"

#include "graph_nodes.hpp"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/text.hpp"
#include "rhr/sdk/input_limits.hpp"
#include "rhr/sdk/paths.hpp"

namespace rhr::core {

namespace fs = std::filesystem;

namespace graph_text {

const char* node_type(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Scalar:
      return "a scalar";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "nothing";
  }
}

std::optional<double> parse_double(const std::string& s) {
  if (s.empty()) return std::nullopt;
  const char* b = s.c_str();
  char* end = nullptr;
  errno = 0;
  double v = std::strtod(b, &end);
  if (end != b + s.size() || errno == ERANGE) return std::nullopt;
  if (s.find_first_of("xXpP") != std::string::npos) return std::nullopt;  // no hex floats
  return v;
}

std::optional<std::int64_t> parse_int(const std::string& s) {
  std::int64_t v = 0;
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+') ++b;
  auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || ptr != e || b == e) return std::nullopt;
  return v;
}

}  // namespace graph_text

std::string SourceLocation::str() const {
  if (line <= 0) return file;
  return file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

std::string Diagnostic::str() const {
  std::string out = where.str() + ": ";
  if (!path.empty()) out += path + ": ";
  return out + message;
}

namespace {
std::string join_diagnostics(const std::vector<Diagnostic>& ds) {
  std::string out;
  for (const auto& d : ds) out += (out.empty() ? "" : "\n") + d.str();
  return out;
}
}  // namespace

GraphError::GraphError(std::vector<Diagnostic> diagnostics)
    : std::runtime_error(join_diagnostics(diagnostics)), diagnostics_(std::move(diagnostics)) {}

const char* to_string(RoleKind kind) {
  switch (kind) {
    case RoleKind::Robot:
      return "robot";
    case RoleKind::Teacher:
      return "teacher";
    case RoleKind::Operator:
      return "operator";
  }
  return "?";
}

const RoleSpec* Graph::role(const std::string& n) const {
  for (const auto& r : roles) {
    if (r.name == n) return &r;
  }
  return nullptr;
}

const LinkSpec* Graph::link(const std::string& n) const {
  for (const auto& l : links) {
    if (l.name == n) return &l;
  }
  return nullptr;
}

namespace {

using namespace graph_text;

bool is_identifier(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  if (!(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

// Parses one graph document, collecting every problem rather than stopping at the first.
class Parser {
 public:
  Parser(fs::path file) : file_(std::move(file)) {}

  std::vector<Diagnostic> diags;

  SourceLocation at(const YAML::Node& n) const {
    SourceLocation l;
    l.file = file_.string();
    if (n.IsDefined()) {
      const YAML::Mark m = n.Mark();
      if (m.line >= 0) {
        l.line = m.line + 1;
        l.column = m.column + 1;
      }
    }
    return l;
  }

  void error(const YAML::Node& n, const std::string& path, const std::string& msg) {
    diags.push_back({at(n), path, msg});
    // A value from --set has no place in the file: the --set that put it there is named.
    for (const auto& o : overridden) {
      const bool under = path == o || path.rfind(o + ".", 0) == 0 || path.rfind(o + "[", 0) == 0;
      // A mapping --set added on its way has no place either.
      const bool added = diags.back().where.line == 0 && o.rfind(path + ".", 0) == 0;
      if (under || added) {
        diags.back().where = {file_.string() + " (--set " + o + ")", 0, 0};
      }
    }
  }
  std::vector<std::string> overridden;  ///< the paths --set gave values
  void error(const SourceLocation& where, const std::string& path, const std::string& msg) {
    diags.push_back({where, path, msg});
  }

  // Iterates a mapping's entries in file order, reporting duplicates and unknown keys.
  // Returns (key, key node, value) for each unique, allowed key.
  struct Entry {
    std::string key;
    YAML::Node key_node;
    YAML::Node value;
  };
  std::vector<Entry> entries(const YAML::Node& map, const std::string& path,
                             const std::vector<std::string>* allowed) {
    std::vector<Entry> out;
    std::set<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const YAML::Node key = it->first;
      if (!key.IsScalar()) {
        error(key, path, "keys must be plain names, not " + std::string(node_type(key)));
        continue;
      }
      const std::string k = key.Scalar();
      const std::string sub = path.empty() ? k : path + "." + k;
      if (!seen.insert(k).second) {
        error(key, sub, "duplicate key '" + k + "'");
        continue;
      }
      if (allowed) {
        bool ok = false;
        for (const auto& a : *allowed) ok = ok || a == k;
        if (!ok) {
          error(key, sub, "unknown key '" + k + "'" + did_you_mean(k, *allowed));
          continue;
        }
      }
      out.push_back({k, key, it->second});
    }
    return out;
  }

  // A mapping's first entry per key, without reporting (the keys were checked already).
  std::vector<Entry> entries_quiet(const YAML::Node& map) const {
    std::vector<Entry> out;
    std::set<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      if (!it->first.IsScalar() || !seen.insert(it->first.Scalar()).second) continue;
      out.push_back({it->first.Scalar(), it->first, it->second});
    }
    return out;
  }

  bool expect_map(const YAML::Node& n, const std::string& path, const std::string& what) {
    if (n.IsMap()) return true;
    error(n, path, what + " must be a mapping, not " + node_type(n));
    return false;
  }

  std::optional<std::string> scalar(const YAML::Node& n, const std::string& path,
                                    const std::string& what) {
    if (n.IsScalar()) return n.Scalar();
    error(n, path, what + " must be a scalar, not " + node_type(n));
    return std::nullopt;
  }

  std::optional<double> number(const YAML::Node& n, const std::string& path, double lo, double hi) {
    auto s = scalar(n, path, "the value");
    if (!s) return std::nullopt;
    auto v = parse_double(*s);
    if (!v) {
      error(n, path, "expected a number, got '" + *s + "'");
      return std::nullopt;
    }
    if (!std::isfinite(*v) || *v < lo || *v > hi) {
      std::ostringstream os;
      os << "value " << *s << " is outside [" << lo << ", " << hi << "]";
      error(n, path, os.str());
      return std::nullopt;
    }
    return v;
  }

  std::string name(const YAML::Node& key, const std::string& path, const std::string& k,
                   const std::string& what) {
    if (!is_identifier(k)) {
      error(key, path,
            what + " name '" + k + "' must be an identifier (letters, digits, '_', at most 64)");
    }
    return k;
  }

  // Reads plugin, params and rate_hz; `kind` when allowed; skips `extra` keys, which
  // the caller reads (a link's address and delay).
  ComponentSpec component(const std::string& cname, const YAML::Node& key, const YAML::Node& n,
                          const std::string& path, bool allow_kind_key,
                          const std::vector<std::string>& extra = {}) {
    std::vector<std::string> keys = {"plugin", "params", "rate_hz"};
    if (allow_kind_key) keys.push_back("kind");
    keys.insert(keys.end(), extra.begin(), extra.end());
    ComponentSpec c;
    c.name = cname;
    c.path = path;
    c.where = at(key.IsDefined() ? key : n);
    if (!expect_map(n, path, "a component")) return c;
    bool has_plugin = false;
    for (const auto& e : entries(n, path, &keys)) {
      const std::string sub = path + "." + e.key;
      if (std::find(extra.begin(), extra.end(), e.key) != extra.end()) continue;
      if (e.key == "plugin") {
        has_plugin = true;  // present; a wrong type is reported on its own
        if (auto s = scalar(e.value, sub, "'plugin'")) {
          c.plugin = *s;
          c.plugin_where = at(e.value);
        }
      } else if (e.key == "kind") {
        if (auto s = scalar(e.value, sub, "'kind'")) {
          c.slot_kind = sdk::kind_from_string(*s);
          if (!c.slot_kind) {
            std::vector<std::string> kinds;
            for (auto k : sdk::all_kinds()) kinds.push_back(sdk::to_string(k));
            error(e.value, sub, "unknown kind '" + *s + "'" + did_you_mean(*s, kinds));
          }
        }
      } else if (e.key == "rate_hz") {
        if (auto v = number(e.value, sub, 1e-6, 1e9)) c.rate_hz = *v;
      } else if (e.key == "params") {
        if (e.value.IsNull()) continue;
        if (!expect_map(e.value, sub, "'params'")) continue;
        auto nodes = std::make_shared<detail::ComponentNodes>();
        for (const auto& p : entries(e.value, sub, nullptr)) {
          const std::string text = p.value.IsScalar() ? p.value.Scalar() : YAML::Dump(p.value);
          c.raw_params.push_back({p.key, text, at(p.key_node), at(p.value)});
          nodes->values.push_back(p.value);
        }
        c.nodes = std::move(nodes);
      }
    }
    if (!has_plugin) error(n, path, "missing key 'plugin'");
    return c;
  }

  Graph parse(const YAML::Node& root) {
    Graph g;
    g.file = file_;
    g.base_dir = file_.has_parent_path() ? file_.parent_path() : fs::path(".");
    if (!root.IsMap()) {
      error(root, "", std::string("a role graph must be a mapping, not ") + node_type(root));
      return g;
    }
    static const std::vector<std::string> top = {"rhr",   "name",  "seed",  "plugin_paths", "clock",
                                                 "store", "links", "roles", "report"};
    bool has_version = false;
    YAML::Node roles_node, links_node;
    for (const auto& e : entries(root, "", &top)) {
      if (e.key == "rhr") {
        has_version = true;
        auto s = scalar(e.value, "rhr", "'rhr'");
        if (s && *s != "1")
          error(e.value, "rhr", "unsupported graph version '" + *s + "' (this rhr reads 1)");
      } else if (e.key == "name") {
        if (auto s = scalar(e.value, "name", "'name'")) g.name = *s;
      } else if (e.key == "seed") {
        auto s = scalar(e.value, "seed", "'seed'");
        if (!s) continue;
        std::uint64_t v = 0;
        auto [ptr, ec] = std::from_chars(s->data(), s->data() + s->size(), v);
        if (ec != std::errc() || ptr != s->data() + s->size() || s->empty()) {
          error(e.value, "seed", "expected a non-negative integer below 2^64");
        } else {
          g.seed = v;
        }
      } else if (e.key == "plugin_paths") {
        if (!e.value.IsSequence()) {
          error(e.value, "plugin_paths", "must be a list of directories");
          continue;
        }
        for (std::size_t i = 0; i < e.value.size(); ++i) {
          if (auto s = scalar(e.value[i], "plugin_paths[" + std::to_string(i) + "]", "a path")) {
            fs::path p(*s);
            g.plugin_paths.push_back(p.is_absolute() ? p : g.base_dir / p);
          }
        }
      } else if (e.key == "clock") {
        clock(e.value, g);
      } else if (e.key == "report") {
        report(e.value, g);
      } else if (e.key == "store") {
        g.store = component("store", e.key_node, e.value, "store", false);
        g.store->slot_kind = sdk::Kind::Store;
      } else if (e.key == "links") {
        links_node = e.value;
      } else if (e.key == "roles") {
        roles_node = e.value;
      }
    }
    if (!has_version) error(root, "", "missing key 'rhr' (the graph format version, 1)");
    if (links_node.IsDefined() && !links_node.IsNull()) links(links_node, g);
    if (!roles_node.IsDefined() || roles_node.IsNull()) {
      error(root, "", "missing key 'roles' (a graph needs at least one role)");
    } else {
      roles(roles_node, g);
    }
    cross_check(g);
    return g;
  }

  void clock(const YAML::Node& n, Graph& g) {
    static const std::vector<std::string> keys = {"mode", "step_s"};
    if (!expect_map(n, "clock", "'clock'")) return;
    for (const auto& e : entries(n, "clock", &keys)) {
      if (e.key == "mode") {
        auto s = scalar(e.value, "clock.mode", "'mode'");
        if (!s) continue;
        if (*s == "simulated") {
          g.clock_mode = ClockMode::Simulated;
        } else if (*s == "wall") {
          g.clock_mode = ClockMode::Wall;
        } else {
          error(e.value, "clock.mode",
                "unknown clock mode '" + *s + "' (simulated or wall)" +
                    did_you_mean(*s, {"simulated", "wall"}));
        }
      } else if (e.key == "step_s") {
        if (auto v = number(e.value, "clock.step_s", 1e-6, 1.0)) g.step_s = *v;
      }
    }
  }

  void report(const YAML::Node& n, Graph& g) {
    static const std::vector<std::string> keys = {"map", "subtasks"};
    static const std::vector<std::string> subtask_keys = {"name",  "role", "from",  "to",
                                                          "allow", "on",   "lifted"};
    if (!expect_map(n, "report", "'report'")) return;
    for (const auto& e : entries(n, "report", &keys)) {
      if (e.key == "map") {
        if (auto s = scalar(e.value, "report.map", "'map'")) {
          const fs::path p(*s);
          g.report.map = p.is_absolute() ? p : g.base_dir / p;
        }
        continue;
      }
      if (!e.value.IsSequence()) {
        error(e.value, "report.subtasks", "must be a list of subtasks");
        continue;
      }
      for (std::size_t i = 0; i < e.value.size(); ++i) {
        const std::string path = "report.subtasks[" + std::to_string(i) + "]";
        const YAML::Node t = e.value[i];
        if (!expect_map(t, path, "a subtask")) continue;
        SubtaskSpec st;
        st.where = at(t);
        for (const auto& f : entries(t, path, &subtask_keys)) {
          const std::string sub = path + "." + f.key;
          if (f.key == "on") {
            if (!f.value.IsSequence() || f.value.size() != 2 || !f.value[0].IsScalar() ||
                !f.value[1].IsScalar()) {
              error(f.value, sub, "must be [object, place], two object ids");
              continue;
            }
            st.on_object = f.value[0].Scalar();
            st.on_place = f.value[1].Scalar();
            continue;
          }
          if (f.key == "allow") {
            if (!f.value.IsSequence()) {
              error(f.value, sub, "must be a list of KO codes");
              continue;
            }
            for (std::size_t k = 0; k < f.value.size(); ++k) {
              if (auto v = number(f.value[k], sub + "[" + std::to_string(k) + "]", 400, 599)) {
                st.allow.push_back(static_cast<int>(*v));
              }
            }
            continue;
          }
          auto s = scalar(f.value, sub, "'" + f.key + "'");
          if (!s) continue;
          if (f.key == "name") st.name = *s;
          if (f.key == "role") st.role = *s;
          if (f.key == "from") st.from = *s;
          if (f.key == "to") st.to = *s;
          if (f.key == "lifted") st.lifted = *s;
        }
        if (st.name.empty()) error(t, path, "missing key 'name'");
        if (st.from.empty())
          error(t, path, "missing key 'from' (the line its first command begins with)");
        if (st.to.empty()) st.to = st.from;
        g.report.subtasks.push_back(std::move(st));
      }
    }
  }

  void links(const YAML::Node& n, Graph& g) {
    static const std::vector<std::string> delay_keys = {"one_way_s", "jitter_s", "bandwidth_bps",
                                                        "queue_bytes"};
    if (!expect_map(n, "links", "'links'")) return;
    for (const auto& e : entries(n, "links", nullptr)) {
      const std::string path = "links." + e.key;
      LinkSpec l;
      l.name = name(e.key_node, path, e.key, "link");
      l.address = l.name;
      l.where = at(e.key_node);
      l.address_where = l.where;
      if (!expect_map(e.value, path, "a link")) continue;
      l.transport =
          component(l.name, e.key_node, e.value, path, false, {"address", "delay", "liveness_s"});
      l.transport.slot_kind = sdk::Kind::Transport;
      for (const auto& f : entries_quiet(e.value)) {
        const std::string sub = path + "." + f.key;
        if (f.key == "address") {
          if (auto s = scalar(f.value, sub, "'address'")) {
            l.address = *s;
            l.address_where = at(f.value);
          }
        } else if (f.key == "liveness_s") {
          if (auto v = number(f.value, sub, 0, 86400)) l.liveness_s = *v;
        } else if (f.key == "delay") {
          if (!expect_map(f.value, sub, "'delay'")) continue;
          for (const auto& d : entries(f.value, sub, &delay_keys)) {
            const std::string dp = sub + "." + d.key;
            const bool bytes = d.key == "bandwidth_bps" || d.key == "queue_bytes";
            auto v = number(d.value, dp, d.key == "queue_bytes" ? 1 : 0, bytes ? 1e12 : 86400.0);
            if (!v) continue;
            if (d.key == "one_way_s") l.delay.one_way_s = *v;
            if (d.key == "jitter_s") l.delay.jitter_s = *v;
            if (d.key == "bandwidth_bps") l.delay.bandwidth_bps = *v;
            if (d.key == "queue_bytes") l.delay.queue_bytes = *v;
          }
        }
      }
      g.links.push_back(std::move(l));
    }
  }

  void roles(const YAML::Node& n, Graph& g) {
    static const std::vector<std::string> keys = {"kind", "components", "serves", "connects",
                                                  "teaches"};
    if (!expect_map(n, "roles", "'roles'")) return;
    if (n.size() == 0) error(n, "roles", "a graph needs at least one role");
    for (const auto& e : entries(n, "roles", nullptr)) {
      const std::string path = "roles." + e.key;
      RoleSpec r;
      r.name = name(e.key_node, path, e.key, "role");
      r.where = at(e.key_node);
      if (!expect_map(e.value, path, "a role")) continue;
      bool has_kind = false;
      for (const auto& f : entries(e.value, path, &keys)) {
        const std::string sub = path + "." + f.key;
        if (f.key == "kind") {
          auto s = scalar(f.value, sub, "'kind'");
          if (!s) continue;
          has_kind = true;
          if (*s == "robot") {
            r.kind = RoleKind::Robot;
          } else if (*s == "teacher") {
            r.kind = RoleKind::Teacher;
          } else if (*s == "operator") {
            r.kind = RoleKind::Operator;
          } else {
            has_kind = false;
            error(f.value, sub,
                  "unknown role kind '" + *s + "' (robot, teacher or operator)" +
                      did_you_mean(*s, {"robot", "teacher", "operator"}));
          }
        } else if (f.key == "components") {
          if (f.value.IsNull()) continue;
          if (!expect_map(f.value, sub, "'components'")) continue;
          for (const auto& c : entries(f.value, sub, nullptr)) {
            const std::string cp = sub + "." + c.key;
            ComponentSpec spec =
                component(name(c.key_node, cp, c.key, "component"), c.key_node, c.value, cp, true);
            // A component named after a kind ("plant", "store") must be of that kind.
            if (!spec.slot_kind) spec.slot_kind = sdk::kind_from_string(c.key);
            r.components.push_back(std::move(spec));
          }
        } else if (f.key == "serves" || f.key == "connects") {
          static const std::vector<std::string> link_keys = {"rcp", "video"};
          static const std::vector<std::string> serve_keys = {"rcp", "video", "users", "limits",
                                                              "runtime"};
          if (!expect_map(f.value, sub, "'" + f.key + "'")) continue;
          for (const auto& l :
               entries(f.value, sub, f.key == "serves" ? &serve_keys : &link_keys)) {
            if (l.key == "users") {
              if (auto s = scalar(l.value, sub + ".users", "the users file")) {
                r.users_file = *s;
                r.users_where = at(l.value);
              }
              continue;
            }
            if (l.key == "limits") {
              serving_limits(l.value, sub + ".limits", r.rcp);
              continue;
            }
            if (l.key == "runtime") {
              runtime_params(l.value, sub + ".runtime", r.rcp);
              continue;
            }
            if (l.key == "video") {
              if (auto s = scalar(l.value, sub + ".video", "the link name")) {
                (f.key == "serves" ? r.serves_video : r.connects_video) = *s;
                link_refs_.push_back({*s, at(l.value), sub + ".video"});
              }
              continue;
            }
            if (auto s = scalar(l.value, sub + ".rcp", "the link name")) {
              (f.key == "serves" ? r.serves_rcp : r.connects_rcp) = *s;
              link_refs_.push_back({*s, at(l.value), sub + ".rcp"});
            }
          }
        } else if (f.key == "teaches") {
          if (auto s = scalar(f.value, sub, "'teaches'")) {
            r.teaches = *s;
            teach_refs_.push_back({*s, at(f.value), sub});
          }
        }
      }
      if (!has_kind) {
        if (!e.value["kind"])
          error(e.value, path, "missing key 'kind' (robot, teacher or operator)");
        invalid_roles_.insert(r.name);  // reported already; references to it are not
        continue;
      }
      g.roles.push_back(std::move(r));
    }
  }

  std::optional<std::int64_t> whole(const YAML::Node& n, const std::string& path, std::int64_t lo,
                                    std::int64_t hi) {
    auto s = scalar(n, path, "the value");
    if (!s) return std::nullopt;
    auto v = parse_int(*s);
    if (!v) {
      error(n, path, "expected a whole number, got '" + *s + "'");
      return std::nullopt;
    }
    if (*v < lo || *v > hi) {
      error(n, path,
            "value " + *s + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return std::nullopt;
    }
    return v;
  }

  // serves.limits: the RCP server's connection, login and backoff limits. A limit whose
  // default derives from another (reserved_sessions from max_sessions, ...) follows it.
  void serving_limits(const YAML::Node& n, const std::string& path, RcpServing& out) {
    static const std::vector<std::string> keys = {
        "max_sessions",   "reserved_sessions", "sessions_per_source", "pending_sessions",
        "idle_timeout_s", "pending_logins",    "logins_per_source",   "held_lines",
        "login_failures", "backoff_s",         "backoff_max_s"};
    if (!expect_map(n, path, "'limits'")) return;
    std::map<std::string, YAML::Node> given;
    for (const auto& e : entries(n, path, &keys)) {
      const std::string sub = path + "." + e.key;
      const bool seconds = e.key.size() > 2 && e.key.compare(e.key.size() - 2, 2, "_s") == 0;
      if (seconds) {
        const auto v = number(e.value, sub, 0, 604800);  // a week
        if (!v) continue;
        if (e.key == "idle_timeout_s") out.idle_timeout_s = *v;
        if (e.key == "backoff_s") out.backoff_s = *v;
        if (e.key == "backoff_max_s") out.backoff_max_s = *v;
      } else {
        const std::int64_t lo = e.key == "reserved_sessions" || e.key == "held_lines" ? 0 : 1;
        const std::int64_t hi = e.key == "held_lines" || e.key == "login_failures" ? 100000
                                : e.key == "pending_logins"                        ? 1024
                                                                                   : 65536;
        const auto v = whole(e.value, sub, lo, hi);
        if (!v) continue;
        const auto count = static_cast<std::size_t>(*v);
        if (e.key == "max_sessions") out.max_sessions = count;
        if (e.key == "reserved_sessions") out.reserved_sessions = count;
        if (e.key == "sessions_per_source") out.sessions_per_source = count;
        if (e.key == "pending_sessions") out.pending_sessions = count;
        if (e.key == "pending_logins") out.pending_logins = count;
        if (e.key == "logins_per_source") out.logins_per_source = count;
        if (e.key == "held_lines") out.held_lines = count;
        if (e.key == "login_failures") out.login_failures = count;
      }
      given.emplace(e.key, e.value);
    }
    // Defaults that follow another limit, then the limits that bound one another.
    const std::size_t max = out.max_sessions;
    if (!given.count("reserved_sessions")) out.reserved_sessions = max / 16;
    if (!given.count("pending_sessions")) out.pending_sessions = std::max<std::size_t>(1, max / 4);
    if (!given.count("sessions_per_source")) {
      out.sessions_per_source = std::min<std::size_t>(16, max);
    }
    if (!given.count("logins_per_source")) {
      out.logins_per_source = std::min<std::size_t>(2, out.pending_logins);
    }
    auto above = [&](const char* key, std::size_t value, const char* bound, std::size_t limit,
                     bool strict) {
      if (!given.count(key) || (strict ? value < limit : value <= limit)) return;
      error(given.at(key), path + "." + key,
            std::string(key) + " " + std::to_string(value) + " must be " +
                (strict ? "below " : "at most ") + bound + " (" + std::to_string(limit) + ")");
    };
    above("reserved_sessions", out.reserved_sessions, "max_sessions", max, true);
    above("pending_sessions", out.pending_sessions, "max_sessions", max, false);
    above("sessions_per_source", out.sessions_per_source, "max_sessions", max, false);
    above("logins_per_source", out.logins_per_source, "pending_logins", out.pending_logins, false);
    if (out.backoff_max_s < out.backoff_s) {
      const char* key = given.count("backoff_max_s") ? "backoff_max_s" : "backoff_s";
      std::ostringstream os;
      os << "backoff_max_s (" << out.backoff_max_s << " s) must be at least backoff_s ("
         << out.backoff_s << " s)";
      if (given.count(key)) {
        error(given.at(key), path + "." + key, os.str());
      } else {
        error(n, path, os.str());
      }
    }
  }

  // serves.runtime: each runtime parameter's value at start and the bounds of SET, as
  // `watchdog_s: 0.5` (the value) or `watchdog_s: { value: 0.5, min: 0.1, max: 2 }`.
  void runtime_params(const YAML::Node& n, const std::string& path, RcpServing& out) {
    static const std::vector<std::string> keys = {"head_speed", "watchdog_s", "login_timeout_s"};
    static const std::vector<std::string> fields = {"value", "min", "max"};
    if (!expect_map(n, path, "'runtime'")) return;
    for (const auto& e : entries(n, path, &keys)) {
      const std::string sub = path + "." + e.key;
      RuntimeParam& p = e.key == "head_speed"   ? out.head_speed
                        : e.key == "watchdog_s" ? out.watchdog_s
                                                : out.login_timeout_s;
      const ParamRange range = e.key == "head_speed"   ? kHeadSpeedRange
                               : e.key == "watchdog_s" ? kWatchdogRange
                                                       : kLoginTimeoutRange;
      RuntimeParam v = p;
      // Where the value is written; none: the default value is kept. (An optional, since
      // assigning a YAML::Node writes into the node it refers to.)
      std::optional<YAML::Node> value_node;
      bool ok = true;
      if (e.value.IsMap()) {
        for (const auto& f : entries(e.value, sub, &fields)) {
          const auto x = number(f.value, sub + "." + f.key, range.lo, range.hi);
          ok = ok && x.has_value();
          if (!x) continue;
          (f.key == "value" ? v.value : f.key == "min" ? v.min : v.max) = *x;
          if (f.key == "value") value_node.emplace(f.value);
        }
      } else {
        const auto x = number(e.value, sub, range.lo, range.hi);
        if (!x) continue;
        v.value = *x;
        value_node.emplace(e.value);
      }
      if (!ok) continue;
      const std::string what = value_node ? "value" : "the default value";
      std::ostringstream os;
      if (v.min > v.max) {
        os << "min " << v.min << " is above max " << v.max;
      } else if (v.value < v.min || v.value > v.max) {
        os << what << " " << v.value << " is outside [" << v.min << ", " << v.max << "]"
           << (value_node ? "" : "; give a value within the bounds");
      } else if (e.key == "head_speed" && v.value == 0 && v.max < range.hi) {
        os << what << " 0 (the joints' own limits) is not bounded by max " << v.max
           << "; give a speed within the bounds";
      }
      if (!os.str().empty()) {
        error(value_node ? *value_node : e.value, sub, os.str());
        continue;
      }
      p = v;
    }
  }

  void cross_check(const Graph& g) {
    std::vector<std::string> link_names, robot_names, operator_names;
    for (const auto& l : g.links) link_names.push_back(l.name);
    for (const auto& r : g.roles) {
      if (r.kind == RoleKind::Robot) robot_names.push_back(r.name);
      if (r.kind == RoleKind::Operator) operator_names.push_back(r.name);
    }
    for (std::size_t i = 0; i < g.report.subtasks.size(); ++i) {
      const SubtaskSpec& st = g.report.subtasks[i];
      const RoleSpec* r = st.role.empty() ? nullptr : g.role(st.role);
      if (!st.role.empty() && (!r || r->kind != RoleKind::Operator)) {
        error(st.where, "report.subtasks[" + std::to_string(i) + "].role",
              "no operator role named '" + st.role + "'" + did_you_mean(st.role, operator_names));
      }
    }
    for (const auto& ref : link_refs_) {
      if (!g.link(ref.name)) {
        error(ref.where, ref.path,
              "no link named '" + ref.name + "'" + did_you_mean(ref.name, link_names));
      }
    }
    for (const auto& ref : teach_refs_) {
      if (invalid_roles_.count(ref.name)) continue;
      const RoleSpec* target = g.role(ref.name);
      if (!target) {
        error(ref.where, ref.path,
              "no role named '" + ref.name + "'" + did_you_mean(ref.name, robot_names));
      } else if (target->kind != RoleKind::Robot) {
        error(ref.where, ref.path, "role '" + ref.name + "' is not a robot");
      }
    }
    std::map<std::string, int> servers;
    for (const auto& r : g.roles) {
      const std::string path = "roles." + r.name;
      if (!r.serves_rcp.empty()) {
        if (r.kind != RoleKind::Robot) {
          error(r.where, path + ".serves", "only a robot role serves RCP");
        } else if (++servers[r.serves_rcp] == 2) {
          error(r.where, path + ".serves.rcp",
                "link '" + r.serves_rcp + "' is already served by another role");
        }
      }
      if (!r.connects_rcp.empty() && r.kind != RoleKind::Operator) {
        error(r.where, path + ".connects", "only an operator role connects to a robot");
      }
      if (!r.serves_video.empty()) {
        bool sees = false;
        for (const auto& c : r.components) sees = sees || c.slot_kind == sdk::Kind::Perception;
        if (r.kind != RoleKind::Robot) {
          error(r.where, path + ".serves.video", "only a robot role serves video");
        } else if (r.serves_rcp.empty()) {
          error(r.where, path + ".serves.video", "a robot serves video beside RCP: add 'rcp:'");
        } else if (r.serves_video == r.serves_rcp) {
          error(r.where, path + ".serves.video",
                "the video link must be another link than RCP's '" + r.serves_rcp + "'");
        } else if (!sees) {
          error(r.where, path + ".serves.video",
                "serving video needs a perception component (each frame carries its "
                "detections)");
        } else if (++servers[r.serves_video] == 2) {
          error(r.where, path + ".serves.video",
                "link '" + r.serves_video + "' is already served by another role");
        }
      }
      if (!r.connects_video.empty()) {
        if (r.kind != RoleKind::Operator) {
          error(r.where, path + ".connects.video", "only an operator role connects to video");
        } else if (r.connects_rcp.empty()) {
          error(r.where, path + ".connects.video",
                "an operator connects to video beside RCP: add 'rcp:'");
        }
      }
      if (!r.teaches.empty() && r.kind != RoleKind::Teacher) {
        error(r.where, path + ".teaches", "only a teacher role teaches");
      }
      check_slots(r);
      if (r.kind == RoleKind::Robot) {
        int plants = 0;
        for (const auto& c : r.components) plants += c.slot_kind == sdk::Kind::Plant;
        if (plants == 0) {
          error(r.where, path + ".components",
                "a robot role needs a plant (a component named 'plant' or with kind: plant)");
        }
      }
    }
    for (const auto& r : g.roles) {
      if (!r.connects_rcp.empty() && g.link(r.connects_rcp) && servers[r.connects_rcp] == 0) {
        error(r.where, "roles." + r.name + ".connects.rcp",
              "no robot role serves link '" + r.connects_rcp + "'");
      }
      if (!r.connects_video.empty() && g.link(r.connects_video) && servers[r.connects_video] == 0) {
        error(r.where, "roles." + r.name + ".connects.video",
              "no robot role serves video on link '" + r.connects_video + "'");
      }
    }
  }

  // Each slot is filled at most once, and only with a slot the role's kind has.
  void check_slots(const RoleSpec& r) {
    const std::vector<Slot>& slots = slots_of(r.kind);
    std::map<sdk::Kind, const ComponentSpec*> filled;
    for (const auto& c : r.components) {
      if (!c.slot_kind) continue;
      const sdk::Kind k = *c.slot_kind;
      const bool has =
          std::any_of(slots.begin(), slots.end(), [k](const Slot& slot) { return slot.kind == k; });
      if (!has) {
        std::string names;
        for (const auto& slot : slots)
          names += (names.empty() ? "" : ", ") + std::string(sdk::to_string(slot.kind));
        std::string why = std::string(r.kind == RoleKind::Operator ? "an " : "a ") +
                          to_string(r.kind) + " role has no " + sdk::to_string(k) +
                          " slot (its slots: " + names + ")";
        if (k == sdk::Kind::Store) why += "; the store is the graph's own 'store:'";
        if (k == sdk::Kind::Transport) why += "; a transport belongs to a link under 'links:'";
        error(c.where, c.path, why);
        continue;
      }
      auto [it, fresh] = filled.emplace(k, &c);
      if (!fresh) {
        error(c.where, c.path,
              std::string("the ") + sdk::to_string(k) + " slot is filled twice: by '" +
                  it->second->name + "' (line " + std::to_string(it->second->where.line) +
                  ") and by '" + c.name + "'; a role has one component per slot");
      }
    }
  }

 private:
  struct Ref {
    std::string name;
    SourceLocation where;
    std::string path;
  };
  fs::path file_;
  std::vector<Ref> link_refs_;
  std::vector<Ref> teach_refs_;
  std::set<std::string> invalid_roles_;
};

// First offending byte of text that is not a YAML text file, or npos.
std::size_t find_binary(const std::string& text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == 0 || (c < 0x20 && c != '\n' && c != '\r' && c != '\t')) return i;
  }
  return std::string::npos;
}

// Puts each override into the document; a path through something that is not a mapping,
// or a value that is not YAML, is an error named by its --set.
void apply_overrides(YAML::Node& root, const std::vector<GraphOverride>& overrides,
                     const fs::path& file) {
  std::vector<Diagnostic> diags;
  for (const GraphOverride& o : overrides) {
    const SourceLocation where{file.string() + " (--set " + o.path + ")", 0, 0};
    std::vector<std::string> keys;
    for (std::size_t start = 0;;) {
      const std::size_t dot = o.path.find('.', start);
      keys.push_back(o.path.substr(start, dot == std::string::npos ? dot : dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    if (std::any_of(keys.begin(), keys.end(), [](const std::string& k) { return k.empty(); })) {
      diags.push_back(
          {where, o.path, "a --set path names keys separated by dots, as store.params.url"});
      continue;
    }
    YAML::Node value;
    try {
      value = YAML::Load(o.value);
    } catch (const YAML::Exception& e) {
      diags.push_back({where, o.path, "the value is not valid YAML: " + e.msg});
      continue;
    }
    if (!root.IsMap()) break;  // the parse reports that
    YAML::Node at(root);
    std::string walked;
    bool ok = true;
    for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
      walked += (walked.empty() ? "" : ".") + keys[i];
      YAML::Node next = at[keys[i]];
      if (!next.IsDefined() || next.IsNull()) {
        at[keys[i]] = YAML::Node(YAML::NodeType::Map);
        next.reset(at[keys[i]]);
      } else if (!next.IsMap()) {
        diags.push_back({where, o.path,
                         "'" + walked + "' is not a mapping, so it has no '" + keys[i + 1] + "'"});
        ok = false;
        break;
      }
      at.reset(next);  // follow the key (assignment would replace the node's content)
    }
    if (ok) at[keys.back()] = value;
  }
  if (!diags.empty()) throw GraphError(std::move(diags));
}

}  // namespace

Graph parse_graph_text(const std::string& text, const fs::path& file,
                       const std::vector<GraphOverride>& overrides) {
  SourceLocation whole{file.string(), 0, 0};
  if (text.size() > kMaxGraphBytes) {
    throw GraphError({{whole, "",
                       "graph is " + std::to_string(text.size()) + " bytes; the limit is " +
                           std::to_string(kMaxGraphBytes) + " (4 MiB)"}});
  }
  if (std::size_t at = find_binary(text); at != std::string::npos) {
    std::size_t line = 1 + static_cast<std::size_t>(std::count(
                               text.begin(), text.begin() + static_cast<long>(at), '\n'));
    const std::size_t line_start = text.rfind('\n', at == 0 ? 0 : at - 1);
    const std::size_t column =
        line_start == std::string::npos || at == 0 ? at + 1 : at - line_start;
    throw GraphError({{{file.string(), static_cast<int>(line), static_cast<int>(column)},
                       "",
                       "not a text file: control byte 0x" +
                           [&] {
                             char buf[8];
                             std::snprintf(buf, sizeof buf, "%02x",
                                           static_cast<unsigned char>(text[at]));
                             return std::string(buf);
                           }() +
                           " at byte " + std::to_string(at)}});
  }
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw GraphError({{whole, "", "the graph file is empty"}});
  }
  if (const auto problem = sdk::check_yaml_nesting(text)) {
    throw GraphError(
        {{{file.string(), static_cast<int>(problem->line), static_cast<int>(problem->column)},
          "",
          problem->message}});
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    throw GraphError({{{file.string(), e.mark.line + 1, e.mark.column + 1},
                       "",
                       "nesting is too deep (more than 2000 levels)"}});
  } catch (const YAML::Exception& e) {
    throw GraphError(
        {{{file.string(), e.mark.line + 1, e.mark.column + 1}, "", "not valid YAML: " + e.msg}});
  }
  apply_overrides(root, overrides, file);
  Parser p(file);
  for (const auto& o : overrides) p.overridden.push_back(o.path);
  Graph g = p.parse(root);
  if (!p.diags.empty()) throw GraphError(std::move(p.diags));
  return g;
}

Graph parse_graph(const fs::path& file, const std::vector<GraphOverride>& overrides) {
  SourceLocation whole{file.string(), 0, 0};
  std::error_code ec;
  if (!fs::exists(file, ec)) throw GraphError({{whole, "", "no such file"}});
  if (!fs::is_regular_file(file, ec)) throw GraphError({{whole, "", "not a regular file"}});
  auto size = fs::file_size(file, ec);
  if (ec) throw GraphError({{whole, "", "cannot read: " + ec.message()}});
  if (size > kMaxGraphBytes) {
    throw GraphError({{whole, "",
                       "graph is " + std::to_string(size) + " bytes; the limit is " +
                           std::to_string(kMaxGraphBytes) + " (4 MiB)"}});
  }
  // Checked again on the open file: what was swapped in since (a FIFO) is refused, not read.
  std::string text;
  try {
    text = sdk::read_data_file(file, kMaxGraphBytes);
  } catch (const sdk::DataFileError& e) {
    const std::string what = e.what(), prefix = file.string() + ": ";
    throw GraphError({{whole, "", what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what}});
  }
  return parse_graph_text(text, file, overrides);
}

}  // namespace rhr::core
