#pragma once
/// @file
/// Loading plugin libraries and creating components from them.

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "rhr/core/plugin/catalog.hpp"
#include "rhr/sdk/component.hpp"
#include "rhr/sdk/parameter.hpp"

namespace rhr::core {

/// What the runtime knows of a component after checking its library's descriptor.
struct ComponentInfo {
  std::string name;
  sdk::Kind kind = sdk::Kind::Plant;
  std::string interface_name;
  sdk::Version interface_version;
  sdk::Version sdk_version;
  std::string plugin_version;
  std::string abi_tag;
  std::filesystem::path library;  ///< empty for statically linked components
  std::vector<sdk::ParamSpec> parameters;
  /// The component's static validate() (SDK 1.1, see sdk::ValidationContext), or null when
  /// it has none or was built against SDK 1.0. Its code lives in the plugin's library: call
  /// it only while the loader that described the component lives.
  void (*validate)(const sdk::Params&, sdk::ValidationContext&) = nullptr;
};

namespace detail {
struct LoadedLibrary;
}

/// Owns a component; keeps its library loaded while the component lives and destroys
/// the component with the library's own deleter.
class ComponentHandle {
 public:
  ComponentHandle() = default;
  ComponentHandle(ComponentHandle&&) noexcept;
  ComponentHandle& operator=(ComponentHandle&&) noexcept;
  ~ComponentHandle();

  sdk::Component* get() const { return component_; }
  sdk::Component* operator->() const { return component_; }
  explicit operator bool() const { return component_ != nullptr; }
  const ComponentInfo& info() const { return *info_; }

  /// The component as interface T, or nullptr.
  template <class T>
  T* as() const {
    return dynamic_cast<T*>(component_);
  }

 private:
  friend class PluginLoader;
  sdk::Component* component_ = nullptr;
  void (*destroy_)(sdk::Component*) noexcept = nullptr;
  std::shared_ptr<const ComponentInfo> info_;
  std::shared_ptr<detail::LoadedLibrary> library_;
};

/// Loads components by name from a catalog (and from components linked statically into
/// the executable). Libraries are opened once and shared. Thread-safe.
class PluginLoader {
 public:
  explicit PluginLoader(PluginCatalog catalog);
  ~PluginLoader();
  PluginLoader(const PluginLoader&) = delete;
  PluginLoader& operator=(const PluginLoader&) = delete;

  const PluginCatalog& catalog() const { return catalog_; }

  /// Opens the plugin's library, checks its descriptor against the manifest, the SDK,
  /// the ABI tag and the interface versions, and returns what it declares. When `kind`
  /// is given, a component of another kind is a KindMismatch. Throws LoadError.
  ComponentInfo describe(const std::string& name,
                         std::optional<sdk::Kind> kind = std::nullopt) const;
  /// describe(), then constructs the component. Throws LoadError.
  ComponentHandle create(const std::string& name,
                         std::optional<sdk::Kind> kind = std::nullopt) const;

  /// Components every library on the search path exports (from their descriptors),
  /// with the manifest-declared entries they disagree with; for diagnostics.
  std::vector<std::string> exported_by(const std::filesystem::path& library) const;

 private:
  struct Resolved;
  Resolved resolve(const std::string& name, std::optional<sdk::Kind> kind) const;

  PluginCatalog catalog_;
  mutable std::mutex mutex_;
  mutable std::map<std::string, std::shared_ptr<detail::LoadedLibrary>> libraries_;
};

/// The version every interface kind has in this runtime.
sdk::Version interface_version(sdk::Kind kind);
/// The interface name of a kind ("rhr.plant").
const char* interface_name(sdk::Kind kind);
/// The runtime's own ABI tag.
const char* runtime_abi_tag();

}  // namespace rhr::core
