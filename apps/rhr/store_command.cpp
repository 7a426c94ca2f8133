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
#include <sstream>
#include <stdexcept>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/input_limits.hpp"
#include "rhr/sdk/paths.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/store.hpp"

namespace rhr::apps {

namespace {

const char* const kHelp = R"(usage:
  rhr store ls     --url URL
  rhr store show   --url URL OBJECT [TASK [--version N]]
  rhr store export --url URL --out FILE
  rhr store import --url URL --in FILE [--no-validate]
  rhr store rm     --url URL object ID | behaviour NAME

URL is sqlite:PATH (a file, relative to the current directory) or postgres://... /
postgresql://... (a libpq URL); --schema NAME picks the PostgreSQL schema (default rhr).
--path DIRS adds plugin directories.

ls      objects with the latest version of each skill, then behaviours
show    an object with every version of its skills, their provenance and receipts; with
        TASK, that skill's document (the latest, or version N) on stdout
export  writes everything (objects, every skill version with provenance, behaviours,
        acknowledgements) to a self-describing YAML file
import  reads such a file into the store, keeping versions and times; checks the whole
        file, every skill document (unless --no-validate) and that no skill would go back
        in version, before writing anything
rm      removes an object (with its skills and receipts) or a behaviour
)";

constexpr const char* kExportFormat = "rhr-store-export";
constexpr int kExportVersion = 1;
// An export holds every skill version of a store; a few kB each, so 64 MiB is tens of
// thousands of them. yaml-cpp takes many times the file's size in memory.
constexpr std::size_t kMaxExportBytes = std::size_t{64} << 20;

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Options {
  std::map<std::string, std::string> values;
  std::vector<std::string> positional;
  bool no_validate = false;
  std::string get(const std::string& k, const std::string& def = "") const {
    auto it = values.find(k);
    return it == values.end() ? def : it->second;
  }
  bool has(const std::string& k) const { return values.count(k) != 0; }
};

Options parse(const std::vector<std::string>& args) {
  static const std::vector<std::string> with_value = {"--url", "--path", "--schema",
                                                      "--out", "--in",   "--version"};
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
    if (std::find(with_value.begin(), with_value.end(), a) == with_value.end()) {
      throw UsageError("unknown option '" + a + "'");
    }
    if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
    o.values[a] = args[++i];
  }
  if (!o.has("--url")) throw UsageError("--url is required");
  return o;
}

// The store plugin named by the URL, loaded through the runtime and configured.
struct StoreHandle {
  std::unique_ptr<core::PluginLoader> loader;
  core::ComponentHandle handle;
  sdk::Store* store = nullptr;
  std::string url;

  // The 1.1 calls exist only in plugins built against Store 1.1 or later.
  void require_1_1(const char* what) const {
    const sdk::Version v = handle.info().interface_version;
    if (v.major == 1 && v.minor < 1) {
      throw std::runtime_error(std::string(what) + " needs a store plugin of rhr.store 1.1; '" +
                               handle.info().name + "' implements " + v.str());
    }
  }
};

// Fills `h`, which the caller keeps until any exception from the plugin is handled: the
// exception may live in the plugin's library, which must stay loaded meanwhile.
void open_store(const Options& o, StoreHandle& h) {
  const std::string url = o.get("--url");
  std::string plugin;
  sdk::Params p;
  if (url.rfind("sqlite:", 0) == 0) {
    plugin = "sqlite";
    const std::string path = url.substr(7);
    if (path.empty()) throw UsageError("sqlite: URL without a path");
    p.set("path", std::filesystem::absolute(path).string());
  } else if (url.rfind("postgres://", 0) == 0 || url.rfind("postgresql://", 0) == 0) {
    plugin = "postgres";
    p.set("url", url);
    if (o.has("--schema")) p.set("schema", o.get("--schema"));
  } else {
    throw UsageError("unknown store URL '" + url + "' (sqlite:PATH or postgres://...)");
  }
  if (o.has("--schema") && plugin != "postgres") throw UsageError("--schema is for postgres");
  core::SearchPath path;
  path.add_list(o.get("--path"), "--path");
  auto standard = core::SearchPath::standard({});
  path.dirs.insert(path.dirs.end(), standard.dirs.begin(), standard.dirs.end());
  h.url = url;
  h.loader = std::make_unique<core::PluginLoader>(core::PluginCatalog::discover(path));
  h.handle = h.loader->create(plugin, sdk::Kind::Store);
  h.store = h.handle.as<sdk::Store>();
  for (const auto& spec : h.handle.info().parameters) {
    if (!p.has(spec.name)) continue;
    const std::string problem = spec.check(p.value(spec.name));
    if (!problem.empty()) throw UsageError(spec.name + ": " + problem);
  }
  p.apply_defaults(h.handle.info().parameters);
  sdk::ComponentContext ctx;
  ctx.role = "store";
  ctx.name = plugin;
  // On stderr, since `show` writes documents to stdout; warnings only unless the user
  // asked for a level (`rhr --log-level debug store ...`).
  ctx.logger = std::make_shared<spdlog::logger>(
      "rhr.store", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  ctx.logger->set_level(spdlog::get_level() == spdlog::level::info ? spdlog::level::warn
                                                                   : spdlog::get_level());
  ctx.base_dir = std::filesystem::current_path();
  h.store->configure(ctx, p);
}

std::string iso_time(double seconds) {
  const std::time_t t = static_cast<std::time_t>(seconds);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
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

bool valid_utf8(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    const std::size_t n = c < 0x80         ? 1
                          : (c >> 5) == 6  ? 2
                          : (c >> 4) == 14 ? 3
                          : (c >> 3) == 30 ? 4
                                           : 0;
    if (n == 0 || i + n > s.size()) return false;
    for (std::size_t k = 1; k < n; ++k) {
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 2) return false;
    }
    i += n;
  }
  return true;
}

// Whether `text`, written in `style`, reads back byte for byte.
bool survives(const std::string& text, YAML::EMITTER_MANIP style) {
  YAML::Emitter e;
  e << YAML::BeginMap << YAML::Key << "t" << YAML::Value << style << text << YAML::EndMap;
  if (!e.good()) return false;
  try {
    return YAML::Load(e.c_str())["t"].as<std::string>() == text;
  } catch (const YAML::Exception&) {
    return false;
  }
}

// A text field as a readable block when that reads back exactly, else quoted, else (bytes
// that are not UTF-8) base64 under KEY_base64.
void emit_text(YAML::Emitter& e, const std::string& key, const std::string& text) {
  if (valid_utf8(text)) {
    for (const auto style : {YAML::Literal, YAML::DoubleQuoted}) {
      if (survives(text, style)) {
        e << YAML::Key << key << YAML::Value << style << text;
        return;
      }
    }
  }
  e << YAML::Key << key + "_base64" << YAML::Value
    << YAML::Binary(reinterpret_cast<const unsigned char*>(text.data()), text.size());
}

void emit_map(YAML::Emitter& e, const std::string& key,
              const std::map<std::string, std::string>& values) {
  e << YAML::Key << key << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : values) e << YAML::Key << k << YAML::Value << YAML::DoubleQuoted << v;
  e << YAML::EndMap;
}

int cmd_export(const StoreHandle& h, const Options& o) {
  if (!o.has("--out")) throw UsageError("export needs --out FILE");
  h.require_1_1("export");
  YAML::Emitter e;
  e << YAML::Comment("rhr shared knowledge store export: rhr store import --in FILE");
  e << YAML::BeginMap;
  e << YAML::Key << "format" << YAML::Value << kExportFormat;
  e << YAML::Key << "format_version" << YAML::Value << kExportVersion;
  e << YAML::Key << "source" << YAML::Value << YAML::DoubleQuoted << h.url;
  e << YAML::Key << "exported" << YAML::Value << iso_time(static_cast<double>(std::time(nullptr)));
  std::size_t n_objects = 0, n_versions = 0, n_acks = 0;
  e << YAML::Key << "objects" << YAML::Value << YAML::BeginSeq;
  for (const auto& object : h.store->find_objects({})) {
    ++n_objects;
    e << YAML::BeginMap;
    e << YAML::Key << "id" << YAML::Value << YAML::DoubleQuoted << object.id;
    e << YAML::Key << "name" << YAML::Value << YAML::DoubleQuoted << object.name;
    emit_map(e, "attributes", object.attributes);
    e << YAML::Key << "skills" << YAML::Value << YAML::BeginSeq;
    for (const auto& latest : h.store->list_skills(object.id)) {
      e << YAML::BeginMap;
      e << YAML::Key << "task" << YAML::Value << YAML::DoubleQuoted << latest.task;
      e << YAML::Key << "versions" << YAML::Value << YAML::BeginSeq;
      const auto acks = h.store->acknowledgements(object.id, latest.task);
      for (const auto v : h.store->skill_versions(object.id, latest.task)) {
        const auto s = h.store->download_skill(object.id, latest.task, v);
        if (!s) continue;  // removed meanwhile
        ++n_versions;
        e << YAML::BeginMap;
        e << YAML::Key << "version" << YAML::Value << s->version;
        e << YAML::Key << "created_s" << YAML::Value << number(s->created_s);
        e << YAML::Key << "taught_by" << YAML::Value << YAML::DoubleQuoted
          << s->provenance.taught_by;
        e << YAML::Key << "robot" << YAML::Value << YAML::DoubleQuoted << s->provenance.robot;
        e << YAML::Key << "demonstrations" << YAML::Value << s->provenance.demonstrations;
        emit_map(e, "figures", s->provenance.figures);
        e << YAML::Key << "acknowledgements" << YAML::Value << YAML::BeginSeq;
        for (const auto& a : acks) {
          if (a.version != v) continue;
          ++n_acks;
          e << YAML::Flow << YAML::BeginMap << YAML::Key << "robot" << YAML::Value
            << YAML::DoubleQuoted << a.robot << YAML::Key << "time_s" << YAML::Value
            << number(a.time_s) << YAML::EndMap;
        }
        e << YAML::EndSeq;
        emit_text(e, "document", s->document);
        e << YAML::EndMap;
      }
      e << YAML::EndSeq << YAML::EndMap;
    }
    e << YAML::EndSeq << YAML::EndMap;
  }
  e << YAML::EndSeq;
  const auto behaviours = h.store->list_behaviours();
  e << YAML::Key << "behaviours" << YAML::Value << YAML::BeginSeq;
  for (const auto& b : behaviours) {
    e << YAML::BeginMap;
    e << YAML::Key << "name" << YAML::Value << YAML::DoubleQuoted << b.name;
    e << YAML::Key << "goal" << YAML::Value << YAML::DoubleQuoted << b.goal;
    e << YAML::Key << "steps" << YAML::Value << YAML::BeginSeq;
    for (const auto& s : b.steps) {
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "object" << YAML::Value
        << YAML::DoubleQuoted << s.object_id << YAML::Key << "task" << YAML::Value
        << YAML::DoubleQuoted << s.task << YAML::EndMap;
    }
    e << YAML::EndSeq << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  if (!e.good()) throw std::runtime_error("cannot write the export: " + e.GetLastError());
  // Through a temporary file, so a failed export never leaves half a file under the name.
  const std::filesystem::path out = o.get("--out");
  const std::filesystem::path tmp = out.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << e.c_str() << "\n";
    f.close();
    if (!f) throw std::runtime_error(out.string() + ": cannot write");
  }
  std::filesystem::rename(tmp, out);
  std::printf("%s: %zu objects, %zu skill versions, %zu acknowledgements, %zu behaviours from %s\n",
              out.c_str(), n_objects, n_versions, n_acks, behaviours.size(), h.url.c_str());
  return 0;
}

// What an export file holds, read and checked before anything is written.
struct Imported {
  std::vector<sdk::ObjectRecord> objects;
  std::vector<sdk::SkillRecord> versions;  // per skill in ascending version
  std::vector<sdk::Acknowledgement> acks;
  std::vector<sdk::Behaviour> behaviours;
};

class FileReader {
 public:
  explicit FileReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const YAML::Node& n, const std::string& what) const {
    const auto m = n.Mark();
    throw std::runtime_error(file_ + ":" + std::to_string(m.line + 1) + ":" +
                             std::to_string(m.column + 1) + ": " + what);
  }
  const YAML::Node field(const YAML::Node& n, const char* key) const {
    if (!n.IsMap()) fail(n, "expected a mapping");
    const YAML::Node v = n[key];
    if (!v) fail(n, std::string("missing '") + key + "'");
    return v;
  }
  template <class T>
  T as(const YAML::Node& n, const char* key) const {
    const YAML::Node v = field(n, key);
    try {
      return v.as<T>();
    } catch (const YAML::Exception&) {
      fail(v, std::string("'") + key + "' has the wrong type");
    }
  }
  std::map<std::string, std::string> strings(const YAML::Node& n, const char* key) const {
    const YAML::Node v = field(n, key);
    if (!v.IsMap()) fail(v, std::string("'") + key + "' must be a mapping");
    std::map<std::string, std::string> out;
    for (const auto& kv : v) {
      try {
        out[kv.first.as<std::string>()] = kv.second.as<std::string>();
      } catch (const YAML::Exception&) {
        fail(kv.first, std::string("'") + key + "' must map names to text");
      }
    }
    return out;
  }
  const YAML::Node seq(const YAML::Node& n, const char* key) const {
    const YAML::Node v = field(n, key);
    if (!v.IsSequence()) fail(v, std::string("'") + key + "' must be a list");
    return v;
  }
  std::string text(const YAML::Node& n, const char* key) const {
    if (n.IsMap() && n[std::string(key) + "_base64"]) {
      const std::string name = std::string(key) + "_base64";
      // yaml-cpp 0.7's decoder indexes its table with the signed byte: a byte above 0x7f
      // read far outside it (a crash). Only the base64 alphabet may reach it.
      const YAML::Node v = field(n, name.c_str());
      if (v.IsScalar() &&
          v.Scalar().find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmn"
                                       "opqrstuvwxyz0123456789+/= \t\r\n") != std::string::npos) {
        fail(v, "'" + name + "' is not base64");
      }
      const auto b = as<YAML::Binary>(n, name.c_str());
      return std::string(reinterpret_cast<const char*>(b.data()), b.size());
    }
    return as<std::string>(n, key);
  }

 private:
  std::string file_;
};

Imported read_export(const std::string& file) {
  // A FIFO or a device given as the file is refused, not waited on.
  const std::string text = sdk::read_data_file(file, kMaxExportBytes);
  if (const auto problem = sdk::check_yaml_nesting(text)) {
    throw std::runtime_error(problem->str(file));
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file + ": " + e.what());
  }
  const FileReader r(file);
  if (!root.IsMap() || !root["format"] || root["format"].as<std::string>("") != kExportFormat) {
    throw std::runtime_error(file + ": not an rhr store export (format: " + kExportFormat +
                             " missing)");
  }
  const int version = r.as<int>(root, "format_version");
  if (version < 1 || version > kExportVersion) {
    throw std::runtime_error(file + ": export format version " + std::to_string(version) +
                             "; this rhr reads up to " + std::to_string(kExportVersion));
  }
  Imported in;
  for (const auto& o : r.seq(root, "objects")) {
    sdk::ObjectRecord object{r.as<std::string>(o, "id"), r.as<std::string>(o, "name"),
                             r.strings(o, "attributes")};
    for (const auto& s : r.seq(o, "skills")) {
      const std::string task = r.as<std::string>(s, "task");
      std::int64_t previous = 0;
      for (const auto& v : r.seq(s, "versions")) {
        sdk::SkillRecord rec;
        rec.object_id = object.id;
        rec.task = task;
        rec.version = r.as<std::int64_t>(v, "version");
        if (rec.version <= previous) r.fail(v, "versions must increase");
        previous = rec.version;
        rec.created_s = r.as<double>(v, "created_s");
        rec.provenance.taught_by = r.as<std::string>(v, "taught_by");
        rec.provenance.robot = r.as<std::string>(v, "robot");
        rec.provenance.demonstrations = r.as<int>(v, "demonstrations");
        rec.provenance.figures = r.strings(v, "figures");
        rec.document = r.text(v, "document");
        for (const auto& a : r.seq(v, "acknowledgements")) {
          in.acks.push_back({r.as<std::string>(a, "robot"), object.id, task, rec.version,
                             r.as<double>(a, "time_s")});
        }
        in.versions.push_back(std::move(rec));
      }
    }
    in.objects.push_back(std::move(object));
  }
  for (const auto& b : r.seq(root, "behaviours")) {
    sdk::Behaviour behaviour{r.as<std::string>(b, "name"), r.as<std::string>(b, "goal"), {}};
    for (const auto& s : r.seq(b, "steps")) {
      behaviour.steps.push_back({r.as<std::string>(s, "object"), r.as<std::string>(s, "task")});
    }
    in.behaviours.push_back(std::move(behaviour));
  }
  return in;
}

int cmd_import(const StoreHandle& h, const Options& o) {
  if (!o.has("--in")) throw UsageError("import needs --in FILE");
  h.require_1_1("import");
  const Imported in = read_export(o.get("--in"));
  if (!o.no_validate) {
    for (const auto& v : in.versions) {
      try {
        (void)sdk::from_document(
            v.document, v.object_id + "/" + v.task + " version " + std::to_string(v.version));
      } catch (const sdk::SkillDocumentError& e) {
        throw std::runtime_error(std::string("nothing imported: ") + e.what());
      }
    }
  }
  // No skill may go back in version: check them all before writing anything.
  std::map<std::pair<std::string, std::string>, std::int64_t> first;
  for (const auto& v : in.versions) first.emplace(std::make_pair(v.object_id, v.task), v.version);
  for (const auto& [skill, version] : first) {
    const auto have = h.store->skill_versions(skill.first, skill.second);
    if (!have.empty() && have.back() >= version) {
      throw std::runtime_error("nothing imported: " + skill.first + "/" + skill.second +
                               " is at version " + std::to_string(have.back()) + " in " + h.url +
                               "; the file starts at version " + std::to_string(version));
    }
  }
  for (const auto& object : in.objects) h.store->put_object(object);
  for (const auto& v : in.versions) h.store->restore_skill(v);
  for (const auto& a : in.acks) h.store->acknowledge(a);
  for (const auto& b : in.behaviours) h.store->put_behaviour(b);
  std::printf(
      "%s: imported %zu objects, %zu skill versions, %zu acknowledgements, %zu behaviours "
      "from %s\n",
      h.url.c_str(), in.objects.size(), in.versions.size(), in.acks.size(), in.behaviours.size(),
      o.get("--in").c_str());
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

void read_store_export(const std::string& file) { (void)read_export(file); }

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
    open_store(o, h);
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
