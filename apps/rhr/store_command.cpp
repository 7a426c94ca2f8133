#include "store_command.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr/sdk/store_support.hpp"
#include "store_export.hpp"

namespace rhr::apps {

namespace {

const char* const kHelp = R"(usage:
  rhr store ls     STORE
  rhr store show   STORE OBJECT [TASK [--version N]]
  rhr store export STORE --out FILE [--skip-damaged]
  rhr store import STORE --in FILE [--no-validate]
  rhr store rm     STORE object ID | behaviour NAME

STORE is any store plugin, --plugin NAME [--param NAME=VALUE]... (its parameters, as
`rhr describe NAME` lists them; relative paths are taken from the current directory), or
one of two shorthands: --url sqlite:PATH (the sqlite plugin's path) and --url
postgres://... / postgresql://... (the postgres plugin's url; --schema NAME picks the
PostgreSQL schema, default rhr). --path DIRS adds plugin directories, searched before
RHR_PLUGIN_PATH and <prefix>/lib/rhr/plugins.

A store that is not there is refused, not created: a mistyped path is an error. Give
--create to make a new one (for sqlite:PATH, the file), except for import, which creates
the store it imports into (and, when it refuses the file, creates nothing).

ls      objects with the latest version of each skill, then behaviours
show    an object with every version of its skills, their provenance and receipts; with
        TASK, that skill's document (the latest, or version N) on stdout
export  writes everything (objects, every skill version with provenance, behaviours,
        acknowledgements) to a self-describing YAML file (at most 64 MiB). A damaged
        store (skill versions whose object is gone, receipts of versions it does not
        have, faults the storage reports) is not exported: the command names what an
        export would leave out and exits 1, writing nothing; with --skip-damaged it
        writes the rest, lists what it left out on stderr and exits 0
import  reads such a file into the store, keeping versions and times, all or nothing.
        First it checks the whole file with the store's own limits: every skill document
        (unless --no-validate, which the store then skips too), names (no NUL byte,
        UTF-8, at most 256 bytes), no object, task, version, receipt or behaviour given
        twice, no skill going back in version, an expansion through YAML aliases of at
        most twice the file's size plus 1 MiB; then the store writes it in one
        transaction. A refusal names the file, line and column, the record and why
rm      removes an object (with its skills and receipts) or a behaviour
)";

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Options {
  std::map<std::string, std::string> values;
  std::vector<std::string> positional;
  std::vector<std::pair<std::string, std::string>> params;  // --param NAME=VALUE, in order
  bool no_validate = false;
  bool skip_damaged = false;
  bool create = false;
  std::string get(const std::string& k, const std::string& def = "") const {
    auto it = values.find(k);
    return it == values.end() ? def : it->second;
  }
  bool has(const std::string& k) const { return values.count(k) != 0; }
};

Options parse(const std::vector<std::string>& args) {
  static const std::vector<std::string> with_value = {"--url", "--plugin", "--path",   "--schema",
                                                      "--out", "--in",     "--version"};
  Options o;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("--", 0) != 0) {
      o.positional.push_back(a);
      continue;
    }
    if (a == "--no-validate") {
      o.no_validate = true;
      continue;
    }
    if (a == "--skip-damaged") {
      o.skip_damaged = true;
      continue;
    }
    if (a == "--create") {
      o.create = true;
      continue;
    }
    if (a == "--param") {
      if (i + 1 >= args.size()) throw UsageError("--param needs NAME=VALUE");
      const std::string item = args[++i];
      const auto eq = item.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw UsageError("--param '" + item + "' is not NAME=VALUE");
      }
      o.params.emplace_back(item.substr(0, eq), item.substr(eq + 1));
      continue;
    }
    if (std::find(with_value.begin(), with_value.end(), a) == with_value.end()) {
      throw UsageError("unknown option '" + a + "'");
    }
    if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
    o.values[a] = args[++i];
  }
  if (o.has("--url") == o.has("--plugin")) {
    throw UsageError("name the store with --plugin NAME or with --url URL (one of them)");
  }
  if (o.has("--url") && !o.params.empty()) {
    throw UsageError("--param is for --plugin; --url " + o.get("--url") + " sets them itself");
  }
  return o;
}

// The store plugin named by the URL, loaded through the runtime and configured.
struct StoreHandle {
  std::unique_ptr<core::PluginLoader> loader;
  core::ComponentHandle handle;
  sdk::Store* store = nullptr;
  std::string url;
  sdk::Params params;  // as the store is configured
  std::string name;    // the plugin's component

  // Whether the plugin was built against Store major.minor or later: later calls are not
  // in the vtable of an older one.
  bool at_least(std::uint32_t major, std::uint32_t minor) const {
    const sdk::Version v = handle.info().interface_version;
    return v.major > major || (v.major == major && v.minor >= minor);
  }

  void require_1_1(const char* what) const {
    const sdk::Version v = handle.info().interface_version;
    if (!at_least(1, 1)) {
      throw std::runtime_error(std::string(what) + " needs a store plugin of rhr.store 1.1; '" +
                               handle.info().name + "' implements " + v.str());
    }
  }
};

// Loads the store plugin into `h` and sets its parameters, without configuring it (which
// opens or creates the store). `h` is kept by the caller until any exception from the
// plugin is handled: the exception may live in the plugin's library, which must stay
// loaded meanwhile.
// A --param VALUE as the type the plugin declares for it.
sdk::ParamValue typed_value(const sdk::ParamSpec& spec, const std::string& text) {
  using sdk::ParamType;
  const std::string what = "--param " + spec.name + ": '" + text + "' is not ";
  auto split = [](const std::string& list) {
    std::vector<std::string> out;
    std::size_t start = 0;
    for (std::size_t comma; (comma = list.find(',', start)) != std::string::npos;
         start = comma + 1) {
      out.push_back(list.substr(start, comma - start));
    }
    if (!list.empty()) out.push_back(list.substr(start));
    return out;
  };
  auto number = [&](const std::string& t, const char* kind) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(t, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != t.size()) throw UsageError(what + kind);
    return v;
  };
  switch (spec.type) {
    case ParamType::Bool:
      if (text == "true" || text == "1") return true;
      if (text == "false" || text == "0") return false;
      throw UsageError(what + "true or false");
    case ParamType::Int: {
      std::size_t used = 0;
      std::int64_t v = 0;
      try {
        v = std::stoll(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != text.size()) throw UsageError(what + "an integer");
      return v;
    }
    case ParamType::Double:
      return number(text, "a number");
    case ParamType::Vector: {
      std::vector<double> out;
      for (const auto& item : split(text))
        out.push_back(number(item, "numbers separated by commas"));
      return out;
    }
    case ParamType::StringList:
      return split(text);
    default:
      return text;
  }
}

// Loads the store plugin into `h` and sets its parameters, without configuring it (which
// opens or creates the store). `h` is kept by the caller until any exception from the
// plugin is handled: the exception may live in the plugin's library, which must stay
// loaded meanwhile.
void load_store(const std::string& verb, const Options& o, StoreHandle& h) {
  std::string plugin;
  sdk::Params p;
  // Whether a store that is not there may be made (the sqlite shorthand's `create`).
  const bool create = o.create || verb == "import";
  if (o.has("--plugin")) {
    plugin = o.get("--plugin");
    h.url = "--plugin " + plugin;
  } else {
    const std::string url = o.get("--url");
    h.url = url;
    if (url.rfind("sqlite:", 0) == 0) {
      plugin = "sqlite";
      const std::string path = url.substr(7);
      if (path.empty()) throw UsageError("sqlite: URL without a path");
      std::error_code ec;
      if (!create && !std::filesystem::exists(path, ec)) {
        throw std::runtime_error(url + ": no such store file; give --create to make a new store");
      }
      p.set("path", std::filesystem::absolute(path).string());
      p.set("create", create);
    } else if (url.rfind("postgres://", 0) == 0 || url.rfind("postgresql://", 0) == 0) {
      plugin = "postgres";
      p.set("url", url);
      if (o.has("--schema")) p.set("schema", o.get("--schema"));
    } else {
      throw UsageError("unknown store URL '" + url +
                       "' (sqlite:PATH or postgres://...; any other store: --plugin NAME "
                       "[--param NAME=VALUE]...)");
    }
  }
  if (o.has("--schema") && plugin != "postgres") throw UsageError("--schema is for postgres");
  core::SearchPath path;
  path.add_list(o.get("--path"), "--path");
  auto standard = core::SearchPath::standard({});
  path.dirs.insert(path.dirs.end(), standard.dirs.begin(), standard.dirs.end());
  h.loader = std::make_unique<core::PluginLoader>(core::PluginCatalog::discover(path));
  h.handle = h.loader->create(plugin, sdk::Kind::Store);
  h.store = h.handle.as<sdk::Store>();
  const auto& declared = h.handle.info().parameters;
  for (const auto& param : o.params) {
    const std::string& name = param.first;
    const std::string& text = param.second;
    // A structured binding cannot be captured in C++17 (clang refuses it).
    auto spec = std::find_if(declared.begin(), declared.end(),
                             [&name](const sdk::ParamSpec& s) { return s.name == name; });
    if (spec == declared.end()) {
      std::string names;
      for (const auto& s : declared) names += (names.empty() ? "" : ", ") + s.name;
      throw UsageError("--param " + name + ": store '" + plugin + "' has no such parameter (" +
                       (names.empty() ? "it has none" : "it has " + names) + ")");
    }
    p.set(name, typed_value(*spec, text));
  }
  // A store's `create` parameter follows --create (and import), whatever its default.
  const bool has_create = std::any_of(
      declared.begin(), declared.end(),
      [](const sdk::ParamSpec& s) { return s.name == "create" && s.type == sdk::ParamType::Bool; });
  if (has_create && !p.has("create")) p.set("create", create);
  if (o.create && !has_create) {
    throw UsageError("--create: store '" + plugin +
                     "' has no parameter 'create'; it makes a new store as its own "
                     "parameters say");
  }
  for (const auto& spec : h.handle.info().parameters) {
    if (!p.has(spec.name)) continue;
    const std::string problem = spec.check(p.value(spec.name));
    if (!problem.empty()) throw UsageError(spec.name + ": " + problem);
  }
  // --no-validate is the store's validate_documents for this import: the command and the
  // store then check documents alike.
  const auto& specs = h.handle.info().parameters;
  const bool validates = std::any_of(specs.begin(), specs.end(), [](const sdk::ParamSpec& s) {
    return s.name == "validate_documents";
  });
  if (verb == "import" && o.no_validate && validates) p.set("validate_documents", false);
  p.apply_defaults(h.handle.info().parameters);
  h.params = p;
  h.name = plugin;
}

// Configures the loaded store: opens it, creating it if it is new.
void open_store(StoreHandle& h) {
  sdk::ComponentContext ctx;
  ctx.role = "store";
  ctx.name = h.name;
  // On stderr, since `show` writes documents to stdout; warnings only unless the user
  // asked for a level (`rhr --log-level debug store ...`).
  ctx.logger = std::make_shared<spdlog::logger>(
      "rhr.store", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  ctx.logger->set_level(spdlog::get_level() == spdlog::level::info ? spdlog::level::warn
                                                                   : spdlog::get_level());
  ctx.base_dir = std::filesystem::current_path();
  h.store->configure(ctx, h.params);
}

std::string iso_time(double seconds) {
  const std::time_t t = static_cast<std::time_t>(seconds);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string attributes_line(const std::map<std::string, std::string>& attributes) {
  std::string out;
  for (const auto& [k, v] : attributes) out += (out.empty() ? "" : " ") + k + "=" + v;
  return out;
}

int cmd_ls(const StoreHandle& h) {
  const auto objects = h.store->find_objects({});
  std::printf("%s: %zu object%s\n", h.url.c_str(), objects.size(), objects.size() == 1 ? "" : "s");
  for (const auto& o : objects) {
    std::printf("  %s  \"%s\"  %s\n", o.id.c_str(), o.name.c_str(),
                attributes_line(o.attributes).c_str());
    for (const auto& s : h.store->list_skills(o.id)) {
      std::printf("    %-16s v%lld  taught by %s on %s, %d demonstrations, %s\n", s.task.c_str(),
                  static_cast<long long>(s.version), s.provenance.taught_by.c_str(),
                  s.provenance.robot.c_str(), s.provenance.demonstrations,
                  iso_time(s.created_s).c_str());
    }
  }
  const auto behaviours = h.store->list_behaviours();
  std::printf("%zu behaviour%s\n", behaviours.size(), behaviours.size() == 1 ? "" : "s");
  for (const auto& b : behaviours) {
    std::string steps;
    for (const auto& s : b.steps) steps += (steps.empty() ? "" : ", ") + s.task + " " + s.object_id;
    std::printf("  %s: %s  [%s]\n", b.name.c_str(), b.goal.c_str(), steps.c_str());
  }
  return 0;
}

int cmd_show(const StoreHandle& h, const Options& o) {
  if (o.positional.empty() || o.positional.size() > 2) {
    throw UsageError("show needs OBJECT [TASK]");
  }
  const std::string& id = o.positional[0];
  if (o.positional.size() == 2) {
    std::optional<std::int64_t> version;
    if (o.has("--version")) version = std::stoll(o.get("--version"));
    const auto s = h.store->download_skill(id, o.positional[1], version);
    if (!s) {
      std::fprintf(stderr, "rhr store show: %s has no skill '%s'%s\n", id.c_str(),
                   o.positional[1].c_str(),
                   version ? (" version " + std::to_string(*version)).c_str() : "");
      return 1;
    }
    std::fwrite(s->document.data(), 1, s->document.size(), stdout);
    return 0;
  }
  const auto object = h.store->get_object(id);
  if (!object) {
    std::fprintf(stderr, "rhr store show: no object '%s' in %s\n", id.c_str(), h.url.c_str());
    return 1;
  }
  std::printf("object %s  \"%s\"\n", object->id.c_str(), object->name.c_str());
  for (const auto& [k, v] : object->attributes) std::printf("  %s: %s\n", k.c_str(), v.c_str());
  for (const auto& latest : h.store->list_skills(id)) {
    std::printf("skill %s (latest v%lld)\n", latest.task.c_str(),
                static_cast<long long>(latest.version));
    const auto acks = h.store->acknowledgements(id, latest.task);
    for (const auto v : h.store->skill_versions(id, latest.task)) {
      const auto s = h.store->download_skill(id, latest.task, v);
      if (!s) continue;
      std::printf("  v%lld  %s  taught by %s on %s, %d demonstrations, %zu bytes\n",
                  static_cast<long long>(v), iso_time(s->created_s).c_str(),
                  s->provenance.taught_by.c_str(), s->provenance.robot.c_str(),
                  s->provenance.demonstrations, s->document.size());
      if (!s->provenance.figures.empty()) {
        std::printf("       %s\n", attributes_line(s->provenance.figures).c_str());
      }
      for (const auto& a : acks) {
        if (a.version == v) {
          std::printf("       received by %s at %s\n", a.robot.c_str(), iso_time(a.time_s).c_str());
        }
      }
    }
  }
  return 0;
}

// --- export / import -----------------------------------------------------------------

// At most this many damaged records are named in a message; the counts are always whole.
constexpr std::size_t kNamedDamage = 10;

std::string describe(const sdk::StoreDamage& damage) {
  std::string out;
  const auto list = [&](std::size_t n, const char* what, const auto& name_of, const auto& items) {
    if (n == 0) return;
    out += "\n  " + std::to_string(n) + " " + what + ":";
    for (std::size_t i = 0; i < n && i < kNamedDamage; ++i) out += "\n    " + name_of(items[i]);
    if (n > kNamedDamage) out += "\n    ... and " + std::to_string(n - kNamedDamage) + " more";
  };
  list(
      damage.orphaned_skills.size(), "skill versions of objects the store no longer has",
      [](const sdk::SkillRecord& s) {
        return sdk::quoted(s.object_id) + "/" + sdk::quoted(s.task) + " version " +
               std::to_string(s.version) + " (taught by " + sdk::quoted(s.provenance.taught_by) +
               ", " + iso_time(s.created_s) + ")";
      },
      damage.orphaned_skills);
  list(
      damage.orphaned_acknowledgements.size(),
      "acknowledgements of versions the store does not have",
      [](const sdk::Acknowledgement& a) {
        return sdk::quoted(a.object_id) + "/" + sdk::quoted(a.task) + " version " +
               std::to_string(a.version) + " received by " + sdk::quoted(a.robot) + " at " +
               iso_time(a.time_s);
      },
      damage.orphaned_acknowledgements);
  list(
      damage.faults.size(), "faults of the storage", [](const std::string& f) { return f; },
      damage.faults);
  return out;
}

std::size_t damage_count(const sdk::StoreDamage& d) {
  return d.orphaned_skills.size() + d.orphaned_acknowledgements.size() + d.faults.size();
}

// Everything the store's objects reach, in the order an export lists it.
sdk::StoreContents collect(const StoreHandle& h) {
  sdk::StoreContents c;
  c.objects = h.store->find_objects({});
  for (const auto& object : c.objects) {
    for (const auto& latest : h.store->list_skills(object.id)) {
      std::set<std::int64_t> exported;
      for (const auto v : h.store->skill_versions(object.id, latest.task)) {
        auto s = h.store->download_skill(object.id, latest.task, v);
        if (!s) continue;  // removed meanwhile
        exported.insert(v);
        c.versions.push_back(std::move(*s));
      }
      // A receipt of a version not exported is damage, which find_damage() names.
      for (auto& a : h.store->acknowledgements(object.id, latest.task)) {
        if (exported.count(a.version) != 0) c.acknowledgements.push_back(std::move(a));
      }
    }
  }
  c.behaviours = h.store->list_behaviours();
  return c;
}

int cmd_export(const StoreHandle& h, const Options& o) {
  if (!o.has("--out")) throw UsageError("export needs --out FILE");
  h.require_1_1("export");
  const std::filesystem::path out = o.get("--out");
  // Damage first: what the walk from the objects would leave out.
  sdk::StoreDamage damage;
  if (h.at_least(1, 2)) {
    damage = h.store->find_damage();
  } else {
    std::fprintf(stderr,
                 "rhr store export: warning: %s implements rhr.store %s, which cannot be asked "
                 "for damage; records its objects do not reach are left out unseen\n",
                 h.handle.info().name.c_str(), h.handle.info().interface_version.str().c_str());
  }
  if (!damage.empty() && !o.skip_damaged) {
    throw std::runtime_error(h.url + " is damaged: an export would leave out " +
                             std::to_string(damage_count(damage)) + " records" + describe(damage) +
                             "\nnothing written to " + out.string() +
                             "; --skip-damaged exports the rest and lists what it leaves out");
  }
  const sdk::StoreContents contents = collect(h);
  const std::string text = render_export(contents, h.url, static_cast<double>(std::time(nullptr)));
  if (text.size() > kMaxExportBytes) {
    throw std::runtime_error(out.string() + ": the export would be " + std::to_string(text.size()) +
                             " bytes, above the " + std::to_string(kMaxExportBytes) +
                             " that import reads; nothing written");
  }
  // Through a temporary file, so a failed export never leaves half a file under the name.
  const std::filesystem::path tmp = out.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    f.close();
    if (!f) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw std::runtime_error(out.string() + ": cannot write");
    }
  }
  std::filesystem::rename(tmp, out);
  std::printf("%s: %zu objects, %zu skill versions, %zu acknowledgements, %zu behaviours from %s\n",
              out.c_str(), contents.objects.size(), contents.versions.size(),
              contents.acknowledgements.size(), contents.behaviours.size(), h.url.c_str());
  if (!damage.empty()) {
    std::fprintf(stderr,
                 "rhr store export: warning: %s is damaged: left out %zu skill versions, %zu "
                 "acknowledgements (and %zu storage faults seen)%s\n",
                 h.url.c_str(), damage.orphaned_skills.size(),
                 damage.orphaned_acknowledgements.size(), damage.faults.size(),
                 describe(damage).c_str());
  }
  return 0;
}

std::string at(const std::string& file, const FilePlace& p) {
  return file + ":" + std::to_string(p.line) + ":" + std::to_string(p.column);
}

// The document policy the store was configured with: the command checks what it will.
sdk::DocumentPolicy policy_of(const StoreHandle& h, const Options& o) {
  if (h.params.has("max_document_bytes") && h.params.has("validate_documents")) {
    return sdk::DocumentPolicy::from(h.params);
  }
  return sdk::DocumentPolicy{sdk::kMaxSkillDocumentBytes, !o.no_validate};
}

// Writes with the 1.1 calls, for a store that has no import_contents(): checked first as
// for any store, but not atomic against a failure while writing.
void import_by_record(const StoreHandle& h, const sdk::StoreContents& c) {
  std::fprintf(stderr,
               "rhr store import: warning: %s implements rhr.store %s, which has no "
               "transactional import; writing record by record\n",
               h.handle.info().name.c_str(), h.handle.info().interface_version.str().c_str());
  for (const auto& object : c.objects) h.store->put_object(object);
  for (const auto& v : c.versions) h.store->restore_skill(v);
  for (const auto& a : c.acknowledgements) h.store->acknowledge(a);
  for (const auto& b : c.behaviours) h.store->put_behaviour(b);
}

int cmd_import(StoreHandle& h, const Options& o) {
  if (!o.has("--in")) throw UsageError("import needs --in FILE");
  h.require_1_1("import");
  const std::string file = o.get("--in");
  // The file is read and checked before the store is opened, so a refused import of a
  // new store does not even create it.
  ExportFile in;
  try {
    in = read_export(file);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string(e.what()) + "; nothing imported");
  }
  const sdk::StoreContents& c = in.contents;
  // Every check the store makes on the records themselves, with the same limits, each
  // refusal at its place in the file.
  try {
    sdk::check_contents(file, policy_of(h, o), c);
  } catch (const sdk::ContentsError& e) {
    std::string why = at(file, in.at(e.item())) + ": " + e.reason();
    if (e.first()) why += " (first at " + at(file, in.at(*e.first())) + ")";
    throw std::runtime_error(why + "; nothing imported");
  }
  open_store(h);
  // No skill may go back in version: said here with its place, and checked again by the
  // store in its transaction.
  std::map<std::pair<std::string, std::string>, std::size_t> first;
  for (std::size_t i = 0; i < c.versions.size(); ++i) {
    first.emplace(std::make_pair(c.versions[i].object_id, c.versions[i].task), i);
  }
  for (const auto& [skill, i] : first) {
    const auto have = h.store->skill_versions(skill.first, skill.second);
    if (!have.empty() && have.back() >= c.versions[i].version) {
      throw std::runtime_error(at(file, in.version_at[i]) + ": " + sdk::quoted(skill.first) + "/" +
                               sdk::quoted(skill.second) + " is at version " +
                               std::to_string(have.back()) + " in " + h.url +
                               "; the file starts at version " +
                               std::to_string(c.versions[i].version) + "; nothing imported");
    }
  }
  if (h.at_least(1, 2)) {
    try {
      h.store->import_contents(c);
    } catch (const sdk::ContentsError& e) {
      // A plugin whose limits are not the declared parameters: still at its place.
      throw std::runtime_error(at(file, in.at(e.item())) + ": " + h.url + ": " + e.reason() +
                               "; nothing imported");
    } catch (const sdk::StoreError& e) {
      throw std::runtime_error(std::string(e.what()) + "; nothing imported from " + file);
    }
  } else {
    import_by_record(h, c);
  }
  std::printf(
      "%s: imported %zu objects, %zu skill versions, %zu acknowledgements, %zu behaviours "
      "from %s\n",
      h.url.c_str(), c.objects.size(), c.versions.size(), c.acknowledgements.size(),
      c.behaviours.size(), file.c_str());
  return 0;
}

int cmd_rm(const StoreHandle& h, const Options& o) {
  if (o.positional.size() != 2 || (o.positional[0] != "object" && o.positional[0] != "behaviour")) {
    throw UsageError("rm needs 'object ID' or 'behaviour NAME'");
  }
  const std::string& name = o.positional[1];
  bool removed = false;
  if (o.positional[0] == "object") {
    h.require_1_1("rm object");
    removed = h.store->remove_object(name);
  } else {
    removed = h.store->remove_behaviour(name);
  }
  if (!removed) {
    std::fprintf(stderr, "rhr store rm: no %s '%s' in %s\n", o.positional[0].c_str(), name.c_str(),
                 h.url.c_str());
    return 1;
  }
  std::printf("removed %s '%s'\n", o.positional[0].c_str(), name.c_str());
  return 0;
}

}  // namespace

void read_store_export(const std::string& file) {
  // As import reads it, with the store's default document policy, writing nothing.
  const ExportFile in = read_export(file);
  try {
    sdk::check_contents(file, sdk::DocumentPolicy{}, in.contents);
  } catch (const sdk::ContentsError& e) {
    throw std::runtime_error(at(file, in.at(e.item())) + ": " + e.reason());
  }
}

int run_store_command(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::printf("%s", kHelp);
    return args.empty() ? 2 : 0;
  }
  if (std::find(args.begin(), args.end(), "--help") != args.end()) {
    std::printf("%s", kHelp);
    return 0;
  }
  const std::string& verb = args[0];
  StoreHandle h;  // outlives the handlers below
  try {
    static const std::vector<std::string> verbs = {"ls", "show", "export", "import", "rm"};
    if (std::find(verbs.begin(), verbs.end(), verb) == verbs.end()) {
      throw UsageError("unknown store command '" + verb + "' (ls, show, export, import, rm)");
    }
    const Options o = parse(args);
    if ((verb == "ls" || verb == "export" || verb == "import") && !o.positional.empty()) {
      throw UsageError(verb + " takes no argument '" + o.positional[0] + "'");
    }
    load_store(verb, o, h);
    if (verb != "import") open_store(h);
    int code = 0;
    if (verb == "ls") code = cmd_ls(h);
    if (verb == "show") code = cmd_show(h, o);
    if (verb == "export") code = cmd_export(h, o);
    if (verb == "import") code = cmd_import(h, o);
    if (verb == "rm") code = cmd_rm(h, o);
    h.store->stop();
    return code;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "rhr store: %s\n%s", e.what(), kHelp);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rhr store %s: %s\n", verb.c_str(), e.what());
    return 1;
  }
}

}  // namespace rhr::apps
