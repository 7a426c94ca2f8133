#include "rhr/core/plugin/catalog.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "rhr/core/text.hpp"
#include "rhr/sdk/input_limits.hpp"
#include "rhr/sdk/paths.hpp"

namespace rhr::core {

namespace fs = std::filesystem;

namespace {

constexpr std::uintmax_t kMaxManifestBytes = 1u << 20;
const char* const kManifestSuffix = ".rhr.yaml";

bool is_manifest(const fs::path& p) {
  const std::string name = p.filename().string();
  const std::string suffix = kManifestSuffix;
  return name.size() > suffix.size() &&
         name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string where(const fs::path& file, const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.line < 0) return file.string();
  return file.string() + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

// Reads one manifest; throws LoadError(ManifestInvalid) naming the place.
std::vector<CatalogEntry> read_manifest(const fs::path& file) {
  auto invalid = [&](const std::string& at, const std::string& why) {
    return LoadError(LoadErrorCode::ManifestInvalid, "", at + ": " + why);
  };
  // A FIFO or a device named like a manifest is refused, not waited on.
  std::string text;
  try {
    text = sdk::read_data_file(file, kMaxManifestBytes);
  } catch (const sdk::DataFileError& e) {
    const std::string what = e.what(), prefix = file.string() + ": ";
    throw invalid(file.string(),
                  "cannot read manifest: " +
                      (what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what));
  }
  if (const auto problem = sdk::check_yaml_nesting(text)) {
    throw LoadError(LoadErrorCode::ManifestInvalid, "", problem->str(file.string()));
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw invalid(file.string() + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1),
                  "not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw invalid(file.string(), "manifest must be a mapping");
  YAML::Node version = root["rhr_manifest"];
  if (!version || !version.IsScalar() || version.Scalar() != "1") {
    throw invalid(file.string(), "missing or unsupported 'rhr_manifest' (expected 1)");
  }
  YAML::Node library = root["library"];
  if (!library || !library.IsScalar() || library.Scalar().empty()) {
    throw invalid(where(file, root), "'library' must name the library file");
  }
  const fs::path lib_name = library.Scalar();
  if (lib_name.has_parent_path()) {
    throw invalid(where(file, library), "'library' must be a file name in the same directory");
  }
  std::string plugin_version;
  if (YAML::Node v = root["plugin_version"]; v && v.IsScalar()) plugin_version = v.Scalar();
  YAML::Node components = root["components"];
  if (!components || !components.IsSequence() || components.size() == 0) {
    throw invalid(where(file, root), "'components' must be a non-empty list");
  }
  std::vector<CatalogEntry> out;
  for (const auto& c : components) {
    if (!c.IsMap() || !c["name"] || !c["kind"] || !c["name"].IsScalar() || !c["kind"].IsScalar()) {
      throw invalid(where(file, c), "each component needs 'name' and 'kind'");
    }
    CatalogEntry e;
    e.name = c["name"].Scalar();
    e.kind = c["kind"].Scalar();
    e.plugin_version = plugin_version;
    e.library = fs::absolute(file.parent_path() / lib_name).lexically_normal();
    e.manifest = fs::absolute(file).lexically_normal();
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace

void SearchPath::add(const fs::path& dir, const std::string& origin) {
  if (dir.empty()) return;
  dirs.emplace_back(dir, origin);
}

void SearchPath::add_list(const std::string& list, const std::string& origin) {
  std::size_t start = 0;
  while (start <= list.size()) {
    std::size_t end = list.find(':', start);
    if (end == std::string::npos) end = list.size();
    add(list.substr(start, end - start), origin);
    start = end + 1;
  }
}

fs::path SearchPath::install_plugin_dir() {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  return (exe.parent_path().parent_path() / "lib" / "rhr" / "plugins").lexically_normal();
}

SearchPath SearchPath::standard(const std::vector<fs::path>& explicit_dirs,
                                const std::string& explicit_origin) {
  SearchPath p;
  for (const auto& d : explicit_dirs) p.add(d, explicit_origin);
  if (const char* env = std::getenv("RHR_PLUGIN_PATH")) p.add_list(env, "RHR_PLUGIN_PATH");
  p.add(install_plugin_dir(), "install prefix");
  return p;
}

PluginCatalog PluginCatalog::discover(const SearchPath& path) {
  PluginCatalog cat;
  std::set<fs::path> seen;  // one directory listed twice is read once
  for (const auto& [dir, origin] : path.dirs) {
    SearchedLocation loc{dir, origin, ""};
    std::error_code ec;
    fs::path canonical = fs::weakly_canonical(dir, ec);
    if (ec) canonical = dir;
    if (!seen.insert(canonical).second) {
      loc.status = "already searched";
      cat.searched_.push_back(loc);
      continue;
    }
    if (!fs::exists(dir, ec)) {
      loc.status = "does not exist";
    } else if (!fs::is_directory(dir, ec)) {
      loc.status = "not a directory";
    } else {
      std::vector<fs::path> manifests;
      std::size_t others = 0;
      fs::directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec);
      if (ec) {
        loc.status = "unreadable: " + ec.message();
      } else {
        for (; it != fs::directory_iterator(); it.increment(ec)) {
          if (ec) break;
          if (is_manifest(it->path())) {
            manifests.push_back(it->path());
          } else {
            ++others;
          }
        }
        if (ec) loc.status = "listing stopped: " + ec.message();
        std::sort(manifests.begin(), manifests.end());
        std::size_t good = 0;
        for (const auto& m : manifests) {
          try {
            auto entries = read_manifest(m);
            cat.entries_.insert(cat.entries_.end(), entries.begin(), entries.end());
            ++good;
          } catch (const LoadError& e) {
            cat.problems_.push_back(e);
          }
        }
        if (loc.status.empty()) {
          loc.status = std::to_string(good) + " manifest" + (good == 1 ? "" : "s");
          if (manifests.size() > good) {
            loc.status += ", " + std::to_string(manifests.size() - good) + " invalid";
          }
          if (others) loc.status += ", " + std::to_string(others) + " other files";
        }
      }
    }
    cat.searched_.push_back(loc);
  }
  return cat;
}

const CatalogEntry& PluginCatalog::find(const std::string& name) const {
  std::vector<const CatalogEntry*> hits;
  for (const auto& e : entries_) {
    if (e.name == name) hits.push_back(&e);
  }
  if (hits.empty()) {
    std::string found = names().empty() ? "no plugins at all" : "plugins found: ";
    for (const auto& n : names()) found += n + " ";
    throw LoadError(LoadErrorCode::NotFound, name,
                    "no plugin named '" + name + "'" + did_you_mean(name, names()), searched_,
                    found);
  }
  if (hits.size() > 1) {
    std::string found;
    for (const auto* h : hits) {
      found += "\n    " + h->library.string() + " (manifest " + h->manifest.string() + ")";
    }
    throw LoadError(LoadErrorCode::Duplicate, name,
                    std::to_string(hits.size()) + " libraries provide a plugin named '" + name +
                        "'; remove one or narrow the search path",
                    searched_, "provided by:" + found);
  }
  return *hits.front();
}

std::vector<std::string> PluginCatalog::names() const {
  std::set<std::string> s;
  for (const auto& e : entries_) s.insert(e.name);
  return {s.begin(), s.end()};
}

}  // namespace rhr::core
