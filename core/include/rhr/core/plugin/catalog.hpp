#pragma once
/// @file
/// Plugin discovery: the search path and the manifests found on it.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rhr/core/plugin/load_error.hpp"
#include "rhr/sdk/component.hpp"

namespace rhr::core {

/// One component as a manifest declares it.
struct CatalogEntry {
  std::string name;
  std::string kind;  ///< as written; may not be a valid kind (checked at load)
  std::string plugin_version;
  std::filesystem::path library;   ///< absolute path of the library file
  std::filesystem::path manifest;  ///< the manifest that declared it
};

/// Builds the ordered search path: explicit dirs first (from a graph or --path), then
/// RHR_PLUGIN_PATH (colon-separated), then the install prefix's plugin dir next to the
/// running executable (`<exe>/../lib/rhr/plugins`).
struct SearchPath {
  std::vector<std::pair<std::filesystem::path, std::string>> dirs;  ///< (dir, origin)

  void add(const std::filesystem::path& dir, const std::string& origin);
  /// Adds each entry of a colon-separated list.
  void add_list(const std::string& list, const std::string& origin);
  /// Explicit dirs, then RHR_PLUGIN_PATH, then the install prefix.
  static SearchPath standard(const std::vector<std::filesystem::path>& explicit_dirs,
                             const std::string& explicit_origin = "--path");
  /// The plugin dir of the install prefix this executable belongs to.
  static std::filesystem::path install_plugin_dir();
};

/// What discovery found: every manifest on the search path, and the problems met.
class PluginCatalog {
 public:
  /// Reads every `*.rhr.yaml` manifest in the search path's directories (not recursive).
  /// Never throws: unreadable places and bad manifests are recorded as problems.
  static PluginCatalog discover(const SearchPath& path);

  const std::vector<SearchedLocation>& searched() const { return searched_; }
  /// Every declared component, in search-path order, duplicates included.
  const std::vector<CatalogEntry>& entries() const { return entries_; }
  /// Manifests that could not be used, each with the reason.
  const std::vector<LoadError>& problems() const { return problems_; }

  /// The single entry for `name`. Throws LoadError NotFound (with near names) or
  /// Duplicate (with every library that declares it).
  const CatalogEntry& find(const std::string& name) const;
  /// Names of every declared component (sorted, unique).
  std::vector<std::string> names() const;

 private:
  std::vector<SearchedLocation> searched_;
  std::vector<CatalogEntry> entries_;
  std::vector<LoadError> problems_;
};

}  // namespace rhr::core
