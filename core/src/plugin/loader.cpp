#include "rhr/core/plugin/loader.hpp"

#include <boost/dll/library_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <cstring>
#include <sstream>

#include "rhr/core/plugin/abi.hpp"
#include "rhr/sdk/console.hpp"
#include "rhr/sdk/demonstrator.hpp"
#include "rhr/sdk/detail/descriptor.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/plugin.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr/sdk/transport.hpp"

namespace rhr::core {

namespace fs = std::filesystem;
using sdk::detail::ComponentDescriptor;

const char* to_string(LoadErrorCode code) {
  switch (code) {
    case LoadErrorCode::NotFound:
      return "not found";
    case LoadErrorCode::Duplicate:
      return "duplicate plugin name";
    case LoadErrorCode::ManifestInvalid:
      return "invalid manifest";
    case LoadErrorCode::LibraryMissing:
      return "library missing";
    case LoadErrorCode::NotALibrary:
      return "not a shared library";
    case LoadErrorCode::UnresolvedSymbol:
      return "unresolved symbol";
    case LoadErrorCode::LoaderFailed:
      return "dynamic loader failed";
    case LoadErrorCode::NoDescriptor:
      return "no component descriptor";
    case LoadErrorCode::NoFactory:
      return "no factory symbol";
    case LoadErrorCode::DescriptorInvalid:
      return "invalid descriptor";
    case LoadErrorCode::SdkVersionMismatch:
      return "SDK version mismatch";
    case LoadErrorCode::AbiMismatch:
      return "ABI mismatch";
    case LoadErrorCode::InterfaceMismatch:
      return "interface version mismatch";
    case LoadErrorCode::KindMismatch:
      return "wrong kind";
    case LoadErrorCode::ManifestMismatch:
      return "manifest disagrees with binary";
    case LoadErrorCode::ConstructorThrew:
      return "constructor threw";
  }
  return "?";
}

namespace {
std::string compose(LoadErrorCode code, const std::string& plugin, const std::string& reason,
                    const std::vector<SearchedLocation>& searched, const std::string& found,
                    const std::string& loader_message) {
  std::ostringstream os;
  os << "cannot load plugin";
  if (!plugin.empty()) os << " '" << plugin << "'";
  os << ": " << to_string(code) << ": " << reason;
  if (!searched.empty()) {
    os << "\n  searched:";
    for (const auto& s : searched) {
      os << "\n    " << s.dir.string() << " (" << s.origin << "): " << s.status;
    }
  }
  if (!found.empty()) os << "\n  found: " << found;
  if (!loader_message.empty()) os << "\n  loader said: " << loader_message;
  return os.str();
}
}  // namespace

LoadError::LoadError(LoadErrorCode code, std::string plugin, std::string reason,
                     std::vector<SearchedLocation> searched, std::string found,
                     std::string loader_message)
    : std::runtime_error(compose(code, plugin, reason, searched, found, loader_message)),
      code_(code),
      plugin_(std::move(plugin)),
      reason_(std::move(reason)),
      searched_(std::move(searched)),
      found_(std::move(found)),
      loader_message_(std::move(loader_message)) {}

sdk::Version interface_version(sdk::Kind kind) {
  switch (kind) {
#define RHR_KIND(kind, name) \
  case sdk::Kind::kind:      \
    return sdk::kind::interface_version;
#include "rhr/sdk/detail/kinds.def"
#undef RHR_KIND
  }
  return {};
}

const char* interface_name(sdk::Kind kind) {
  switch (kind) {
#define RHR_KIND(kind, name) \
  case sdk::Kind::kind:      \
    return sdk::kind::interface_name;
#include "rhr/sdk/detail/kinds.def"
#undef RHR_KIND
  }
  return "?";
}

// The runtime passes images (it includes every interface), so its tag has OpenCV's part.
const char* runtime_abi_tag() { return RHR_IMAGE_ABI_TAG; }

namespace {
// A tag split into what every component carries and its OpenCV part ("opencv4", or empty).
struct AbiParts {
  std::string_view common;
  std::string_view opencv;
};

AbiParts split_abi(std::string_view tag) {
  const std::string_view marker = RHR_DETAIL_IMAGE_ABI_MARKER;
  const auto at = tag.rfind(marker);
  if (at == std::string_view::npos) return {tag, {}};
  return {tag.substr(0, at), tag.substr(at + 1)};
}
}  // namespace

std::string abi_mismatch(sdk::Kind kind, std::string_view built, std::string_view runtime) {
  const AbiParts b = split_abi(built);
  const AbiParts r = split_abi(runtime);
  const std::string both = "built with ABI '" + std::string(built) + "'; this runtime has '" +
                           std::string(runtime) + "'";
  if (b.common != r.common) return both;
  if (!b.opencv.empty() && !r.opencv.empty() && b.opencv != r.opencv) {
    return both + " (" + std::string(b.opencv) + " against " + std::string(r.opencv) +
           ": cv::Mat differs between OpenCV's major versions)";
  }
  if (b.opencv.empty() && sdk::detail::passes_images(kind)) {
    return both + " (a " + sdk::to_string(kind) +
           " passes images, so its tag must carry OpenCV's major version; this one carries none)";
  }
  return {};
}

namespace detail {
struct LoadedLibrary {
  boost::dll::shared_library library;
  fs::path path;
};
}  // namespace detail

ComponentHandle::ComponentHandle(ComponentHandle&& o) noexcept
    : component_(o.component_),
      destroy_(o.destroy_),
      info_(std::move(o.info_)),
      library_(std::move(o.library_)) {
  o.component_ = nullptr;
}

ComponentHandle& ComponentHandle::operator=(ComponentHandle&& o) noexcept {
  if (this != &o) {
    this->~ComponentHandle();
    new (this) ComponentHandle(std::move(o));
  }
  return *this;
}

ComponentHandle::~ComponentHandle() {
  // The component goes before the library that holds its code.
  if (component_ && destroy_) destroy_(component_);
  component_ = nullptr;
  library_.reset();
}

struct PluginLoader::Resolved {
  ComponentInfo info;
  sdk::detail::FactoryFn* factory = nullptr;
  void (*destroy)(sdk::Component*) noexcept = nullptr;
  std::shared_ptr<detail::LoadedLibrary> library;
};

PluginLoader::PluginLoader(PluginCatalog catalog) : catalog_(std::move(catalog)) {}
PluginLoader::~PluginLoader() = default;

namespace {

// Boost.DLL words a failure "... (dlerror system message: <dlerror>): <errno text>"; the
// errno text is unrelated (dlopen does not set errno), so only dlerror's message is kept.
std::string dl_message(const std::exception& e) {
  std::string what = e.what();
  const std::string marker = "dlerror system message: ";
  auto at = what.find(marker);
  if (at == std::string::npos) return what;
  std::string msg = what.substr(at + marker.size());
  if (const auto end = msg.rfind("): "); end != std::string::npos) {
    msg.erase(end);
  } else if (!msg.empty() && msg.back() == ')') {
    msg.pop_back();
  }
  return msg;
}

// dlerror's message without the library path it starts with (the error names it already).
std::string dl_cause(const std::string& message, const std::string& library) {
  if (message.rfind(library + ": ", 0) == 0) return message.substr(library.size() + 2);
  return message;
}

LoadErrorCode classify_dl_failure(const std::string& message) {
  if (message.find("undefined symbol") != std::string::npos) return LoadErrorCode::UnresolvedSymbol;
  if (message.find("invalid ELF header") != std::string::npos ||
      message.find("file too short") != std::string::npos ||
      message.find("not an ELF") != std::string::npos ||
      message.find("wrong ELF class") != std::string::npos ||
      message.find("ELF file") != std::string::npos) {
    return LoadErrorCode::NotALibrary;
  }
  return LoadErrorCode::LoaderFailed;
}

// Checks a descriptor before anything passes C++ types across the boundary.
void check_descriptor(const ComponentDescriptor* d, const std::string& name,
                      const std::string& where, ComponentInfo& info) {
  auto fail = [&](LoadErrorCode code, const std::string& why) {
    throw LoadError(code, name, why, {}, where);
  };
  if (!d) fail(LoadErrorCode::DescriptorInvalid, "the descriptor function returned null");
  // Fields are only added at the end, so any size from SDK 1.0's on is readable.
  if (d->layout != sdk::detail::kDescriptorLayout || d->size < sdk::detail::kDescriptorSize10) {
    fail(LoadErrorCode::DescriptorInvalid,
         "descriptor layout " + std::to_string(d->layout) + " (size " + std::to_string(d->size) +
             "); this runtime reads layout " + std::to_string(sdk::detail::kDescriptorLayout) +
             " (size " + std::to_string(sdk::detail::kDescriptorSize10) + " to " +
             std::to_string(sizeof(ComponentDescriptor)) + ")");
  }
  if (!d->abi_tag || !d->kind || !d->interface_name || !d->name || !d->plugin_version ||
      !d->parameters || !d->destroy) {
    fail(LoadErrorCode::DescriptorInvalid, "descriptor has null fields");
  }
  const sdk::Version built_sdk{d->sdk_major, d->sdk_minor};
  if (!sdk::kSdkVersion.accepts(built_sdk)) {
    fail(LoadErrorCode::SdkVersionMismatch, "built against SDK " + built_sdk.str() +
                                                "; this runtime provides SDK " +
                                                sdk::kSdkVersion.str());
  }
  // The ABI tag's OpenCV part depends on the kind, so the kind is read first.
  auto kind = sdk::kind_from_string(d->kind);
  if (!kind) fail(LoadErrorCode::DescriptorInvalid, std::string("unknown kind '") + d->kind + "'");
  if (const std::string why = abi_mismatch(*kind, d->abi_tag, runtime_abi_tag()); !why.empty()) {
    fail(LoadErrorCode::AbiMismatch, why);
  }
  if (name != d->name) {
    fail(LoadErrorCode::ManifestMismatch,
         std::string("the descriptor names the component '") + d->name + "'");
  }
  const sdk::Version built_iface{d->interface_major, d->interface_minor};
  const sdk::Version have_iface = interface_version(*kind);
  if (std::strcmp(d->interface_name, interface_name(*kind)) != 0 ||
      !have_iface.accepts(built_iface)) {
    fail(LoadErrorCode::InterfaceMismatch, std::string("implements ") + d->interface_name + " " +
                                               built_iface.str() + "; this runtime provides " +
                                               interface_name(*kind) + " " + have_iface.str());
  }
  info.name = d->name;
  info.kind = *kind;
  info.interface_name = d->interface_name;
  info.interface_version = built_iface;
  info.sdk_version = built_sdk;
  info.plugin_version = d->plugin_version;
  info.abi_tag = d->abi_tag;
  // SDK 1.1 added validate; an older plugin's descriptor ends before it.
  const bool has_validate =
      d->size >= offsetof(ComponentDescriptor, validate) + sizeof(d->validate);
  info.validate = has_validate ? d->validate : nullptr;
}

}  // namespace

std::vector<std::string> PluginLoader::exported_by(const fs::path& library) const {
  std::vector<std::string> names;
  try {
    boost::dll::library_info li(library, false);
    const std::string prefix = RHR_DETAIL_DESCRIPTOR_PREFIX;
    for (const auto& s : li.symbols(RHR_DETAIL_SECTION_NAME)) {
      if (s.rfind(prefix, 0) == 0) names.push_back(s.substr(prefix.size()));
    }
  } catch (const std::exception&) {
    // Not an ELF file we can read: it exports nothing we know.
  }
  return names;
}

PluginLoader::Resolved PluginLoader::resolve(const std::string& name,
                                             std::optional<sdk::Kind> kind) const {
  Resolved r;
  const sdk::detail::StaticComponent* linked = nullptr;
  for (const auto& s : sdk::detail::static_components()) {
    const ComponentDescriptor* d = s.describe();
    if (d && d->name && name == d->name) linked = &s;
  }
  bool in_catalog = false;
  for (const auto& e : catalog_.entries()) in_catalog = in_catalog || e.name == name;

  if (linked && in_catalog) {
    throw LoadError(LoadErrorCode::Duplicate, name,
                    "the executable links a component named '" + name +
                        "' and a plugin library provides one too",
                    catalog_.searched(), catalog_.find(name).library.string());
  }
  if (linked) {
    check_descriptor(linked->describe(), name, "linked into the executable", r.info);
    r.factory = linked->factory;
    r.destroy = linked->describe()->destroy;
  } else {
    const CatalogEntry& entry = catalog_.find(name);
    const std::string where = entry.library.string();
    std::error_code ec;
    if (!fs::exists(entry.library, ec)) {
      throw LoadError(LoadErrorCode::LibraryMissing, name,
                      "manifest " + entry.manifest.string() + " names a library that is not there",
                      catalog_.searched(), where);
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = libraries_.find(where);
      if (it != libraries_.end()) {
        r.library = it->second;
      } else {
        auto lib = std::make_shared<detail::LoadedLibrary>();
        lib->path = entry.library;
        try {
          lib->library.load(entry.library,
                            boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
        } catch (const std::exception& e) {
          std::string msg = dl_message(e);
          throw LoadError(
              classify_dl_failure(msg), name,
              "the dynamic loader could not open the library (" + dl_cause(msg, where) + ")",
              catalog_.searched(), where, msg);
        }
        libraries_[where] = lib;
        r.library = lib;
      }
    }
    auto& lib = r.library->library;
    const std::string descriptor_symbol = RHR_DETAIL_DESCRIPTOR_PREFIX + name;
    if (!lib.has(descriptor_symbol)) {
      auto exported = exported_by(entry.library);
      if (exported.empty()) {
        throw LoadError(LoadErrorCode::NoDescriptor, name,
                        "the library exports no rhr component (no " + descriptor_symbol +
                            "); was it built with RHR_REGISTER_COMPONENT?",
                        catalog_.searched(), where);
      }
      std::string list;
      for (const auto& n : exported) list += (list.empty() ? "" : ", ") + n;
      throw LoadError(LoadErrorCode::ManifestMismatch, name,
                      "manifest " + entry.manifest.string() + " declares '" + name +
                          "' but the library does not export it",
                      catalog_.searched(), where + " exports: " + list);
    }
    const ComponentDescriptor* d = nullptr;
    try {
      d = lib.get_alias<sdk::detail::DescribeFn>(descriptor_symbol)();
    } catch (const std::exception& e) {
      throw LoadError(LoadErrorCode::DescriptorInvalid, name,
                      std::string("reading the descriptor failed: ") + e.what(), {}, where);
    }
    check_descriptor(d, name, where, r.info);
    if (entry.kind != d->kind) {
      throw LoadError(LoadErrorCode::ManifestMismatch, name,
                      "manifest " + entry.manifest.string() + " says kind '" + entry.kind +
                          "'; the binary says '" + d->kind + "'",
                      {}, where);
    }
    if (!entry.plugin_version.empty() && entry.plugin_version != d->plugin_version) {
      throw LoadError(LoadErrorCode::ManifestMismatch, name,
                      "manifest " + entry.manifest.string() + " says version '" +
                          entry.plugin_version + "'; the binary says '" + d->plugin_version + "'",
                      {}, where);
    }
    const std::string factory_symbol = RHR_DETAIL_FACTORY_PREFIX + name;
    if (!lib.has(factory_symbol)) {
      throw LoadError(LoadErrorCode::NoFactory, name,
                      "the library has a descriptor but no factory symbol " + factory_symbol, {},
                      where);
    }
    r.factory = &lib.get_alias<sdk::detail::FactoryFn>(factory_symbol);
    r.destroy = d->destroy;
    r.info.library = entry.library;
  }
  if (kind && r.info.kind != *kind) {
    throw LoadError(
        LoadErrorCode::KindMismatch, name,
        std::string("it is a ") + sdk::to_string(r.info.kind) + ", not a " + sdk::to_string(*kind),
        {}, r.info.library.empty() ? "linked" : r.info.library.string());
  }
  // Only now, with the ABI checked, may C++ types cross the boundary.
  const ComponentDescriptor* d = linked ? linked->describe()
                                        : r.library->library.get_alias<sdk::detail::DescribeFn>(
                                              RHR_DETAIL_DESCRIPTOR_PREFIX + name)();
  try {
    r.info.parameters = d->parameters();
  } catch (const std::exception& e) {
    throw LoadError(LoadErrorCode::DescriptorInvalid, name,
                    std::string("its parameters() threw: ") + e.what(), {},
                    r.info.library.string());
  }
  return r;
}

ComponentInfo PluginLoader::describe(const std::string& name, std::optional<sdk::Kind> kind) const {
  return resolve(name, kind).info;
}

ComponentHandle PluginLoader::create(const std::string& name, std::optional<sdk::Kind> kind) const {
  Resolved r = resolve(name, kind);
  sdk::Component* c = nullptr;
  try {
    c = r.factory();
  } catch (const std::exception& e) {
    throw LoadError(LoadErrorCode::ConstructorThrew, name,
                    std::string("its constructor threw: ") + e.what(), {}, r.info.library.string());
  } catch (...) {
    throw LoadError(LoadErrorCode::ConstructorThrew, name,
                    "its constructor threw a non-standard exception", {}, r.info.library.string());
  }
  if (!c) {
    throw LoadError(LoadErrorCode::ConstructorThrew, name, "its factory returned null", {},
                    r.info.library.string());
  }
  ComponentHandle h;
  h.component_ = c;
  h.destroy_ = r.destroy;
  h.info_ = std::make_shared<const ComponentInfo>(std::move(r.info));
  h.library_ = std::move(r.library);
  return h;
}

}  // namespace rhr::core
