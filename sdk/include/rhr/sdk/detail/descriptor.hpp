#pragma once
// The binary contract between a plugin library and the runtime. Users never touch this:
// RHR_REGISTER_COMPONENT fills it. The first fields are plain integers and C strings so
// the runtime can check layout, SDK version, ABI tag and interface version before it
// calls anything that passes C++ types across the boundary.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "rhr/sdk/detail/abi.hpp"
#include "rhr/sdk/parameter.hpp"

namespace rhr::sdk {
class Component;
class ValidationContext;
}  // namespace rhr::sdk

namespace rhr::sdk::detail {

/// Bumped when ComponentDescriptor's existing fields change. Fields are only ever added
/// at the end: a runtime reads an added field only when the plugin's `size` covers it, so
/// a plugin built against an older SDK of the same layout still loads.
inline constexpr std::uint32_t kDescriptorLayout = 1;

using ValidateFn = void(const Params&, ValidationContext&);

struct ComponentDescriptor {
  std::uint32_t layout;  // kDescriptorLayout of the plugin's SDK
  std::uint32_t size;    // sizeof(ComponentDescriptor) in the plugin's SDK
  std::uint32_t sdk_major;
  std::uint32_t sdk_minor;
  std::uint32_t interface_major;
  std::uint32_t interface_minor;
  const char* abi_tag;
  const char* kind;            // to_string(Kind)
  const char* interface_name;  // "rhr.plant"
  const char* name;            // the component's name, an identifier
  const char* plugin_version;  // the plugin's own version, "1.2.0"
  std::vector<ParamSpec> (*parameters)();
  void (*destroy)(Component*) noexcept;
  // ---- SDK 1.1 ----
  ValidateFn* validate;  // the component's static validate(), or null when it has none
};

/// The size of an SDK 1.0 descriptor: the smallest a runtime of this layout accepts.
inline constexpr std::uint32_t kDescriptorSize10 = offsetof(ComponentDescriptor, validate);

using DescribeFn = const ComponentDescriptor*();
using FactoryFn = Component*();

/// Components linked into the executable instead of a plugin library
/// (RHR_STATIC_COMPONENTS builds).
struct StaticComponent {
  DescribeFn* describe;
  FactoryFn* factory;
};
const std::vector<StaticComponent>& static_components();

struct StaticRegistrar {
  StaticRegistrar(DescribeFn* describe, FactoryFn* factory);
};

}  // namespace rhr::sdk::detail

/// Section of the plugin library where the exported aliases live; the runtime lists it
/// without loading the library's code.
#define RHR_DETAIL_SECTION rhrcomp
#define RHR_DETAIL_SECTION_NAME "rhrcomp"
#define RHR_DETAIL_DESCRIPTOR_PREFIX "rhr_descriptor_"
#define RHR_DETAIL_FACTORY_PREFIX "rhr_factory_"
