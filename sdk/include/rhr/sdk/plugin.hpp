#pragma once
/// @file
/// The one macro that makes a class a component of a plugin.
///
/// ```cpp
/// class MyPlant : public rhr::sdk::Plant {
///  public:
///   static std::vector<rhr::sdk::ParamSpec> parameters();
///   ...
/// };
/// RHR_REGISTER_COMPONENT(MyPlant, my_plant, "1.0.0")
/// ```
///
/// CLASS derives from one interface (Plant, Transport, ...), is default-constructible
/// and has a static `parameters()` returning its ParamSpecs. It may also have a static
/// `validate(const Params&, ValidationContext&)` (component.hpp), which `rhr validate`
/// calls to check the files and values its parameters name; the macro finds it. NAME is the
/// component's name in graphs: a C identifier, unique among all plugins the runtime can see.
/// VERSION is the plugin's own version string. A library may register several
/// components. Built normally, the macro exports a Boost.DLL factory alias
/// `rhr_factory_NAME` and a descriptor alias `rhr_descriptor_NAME` carrying the SDK
/// version, the interface version and the ABI tag; built with RHR_STATIC_COMPONENTS
/// defined, it registers the component with the executable instead.

#include <type_traits>
#include <utility>

#include <boost/dll/alias.hpp>

#include "rhr/sdk/component.hpp"
#include "rhr/sdk/detail/descriptor.hpp"
#include "rhr/sdk/version.hpp"

namespace rhr::sdk::detail {

template <class T, class = void>
struct HasValidate : std::false_type {};
template <class T>
struct HasValidate<T, std::void_t<decltype(T::validate(std::declval<const Params&>(),
                                                       std::declval<ValidationContext&>()))>>
    : std::true_type {};

template <class T>
void call_validate(const Params& params, ValidationContext& context) {
  T::validate(params, context);
}

/// True for the kinds whose interface passes images (rhr/sdk/detail/image_kinds.def): their
/// components' ABI tag carries OpenCV's major version.
constexpr bool passes_images(Kind kind) {
  switch (kind) {
#define RHR_IMAGE_KIND(kind, name) \
  case Kind::kind:                 \
    return true;
#include "rhr/sdk/detail/image_kinds.def"
#undef RHR_IMAGE_KIND
    default:
      return false;
  }
}

/// True when an image kind's tag ends in OpenCV's major version, i.e. OpenCV's headers
/// were included where the tag was made.
constexpr bool names_opencv_version(const char* tag) {
  const char* last = tag;
  while (*tag) last = tag++;
  return *last >= '0' && *last <= '9';
}

/// The descriptor's validate entry: T::validate when T declares one, else null.
template <class T>
constexpr ValidateFn* validate_entry() {
  if constexpr (HasValidate<T>::value) {
    return &call_validate<T>;
  } else {
    return nullptr;
  }
}

}  // namespace rhr::sdk::detail

#define RHR_DETAIL_DESCRIBE_BODY(CLASS, NAME, VERSION)                                            \
  static_assert(std::is_base_of_v<::rhr::sdk::Component, CLASS>,                                  \
                #CLASS " must derive from an rhr::sdk interface");                                \
  static_assert(!std::is_abstract_v<CLASS>, #CLASS                                                \
                " is abstract: it does not override every pure virtual call of its "              \
                "interface (the compiler's note above names the missing ones)");                  \
  static_assert(std::is_default_constructible_v<CLASS>, #CLASS " must be default-constructible"); \
  static_assert(!::rhr::sdk::detail::passes_images(CLASS::kind) ||                                \
                    ::rhr::sdk::detail::names_opencv_version(RHR_IMAGE_ABI_TAG),                  \
                #CLASS                                                                            \
                "'s kind passes images: its interface header (which includes OpenCV) "            \
                "must come before RHR_REGISTER_COMPONENT");                                       \
  inline ::rhr::sdk::Component* create() { return new CLASS(); }                                  \
  inline void destroy(::rhr::sdk::Component* c) noexcept { delete c; }                            \
  inline std::vector<::rhr::sdk::ParamSpec> parameters() { return CLASS::parameters(); }          \
  inline const ::rhr::sdk::detail::ComponentDescriptor* describe() {                              \
    static const ::rhr::sdk::detail::ComponentDescriptor d{                                       \
        ::rhr::sdk::detail::kDescriptorLayout,                                                    \
        sizeof(::rhr::sdk::detail::ComponentDescriptor),                                          \
        RHR_SDK_VERSION_MAJOR,                                                                    \
        RHR_SDK_VERSION_MINOR,                                                                    \
        CLASS::interface_version.major,                                                           \
        CLASS::interface_version.minor,                                                           \
        ::rhr::sdk::detail::passes_images(CLASS::kind) ? RHR_IMAGE_ABI_TAG : RHR_ABI_TAG,         \
        ::rhr::sdk::to_string(CLASS::kind),                                                       \
        CLASS::interface_name,                                                                    \
        #NAME,                                                                                    \
        VERSION,                                                                                  \
        &parameters,                                                                              \
        &destroy,                                                                                 \
        ::rhr::sdk::detail::validate_entry<CLASS>()};                                             \
    return &d;                                                                                    \
  }

#if defined(RHR_STATIC_COMPONENTS)
#define RHR_REGISTER_COMPONENT(CLASS, NAME, VERSION)                                \
  namespace rhr_component_##NAME {                                                  \
    RHR_DETAIL_DESCRIBE_BODY(CLASS, NAME, VERSION)                                  \
    static const ::rhr::sdk::detail::StaticRegistrar registrar{&describe, &create}; \
  }
#else
// The non-weak marker turns two registrations of one NAME in a library into a link error.
#define RHR_REGISTER_COMPONENT(CLASS, NAME, VERSION)                               \
  namespace rhr_component_##NAME {                                                 \
    RHR_DETAIL_DESCRIBE_BODY(CLASS, NAME, VERSION)                                 \
  }                                                                                \
  extern "C" BOOST_SYMBOL_EXPORT const int rhr_component_marker_##NAME;            \
  const int rhr_component_marker_##NAME = 1;                                       \
  BOOST_DLL_ALIAS_SECTIONED(rhr_component_##NAME::describe, rhr_descriptor_##NAME, \
                            RHR_DETAIL_SECTION)                                    \
  BOOST_DLL_ALIAS_SECTIONED(rhr_component_##NAME::create, rhr_factory_##NAME, RHR_DETAIL_SECTION)
#endif
