#pragma once
/// @file
/// The SDK's own version. A plugin records the version it was compiled against; the
/// runtime accepts it when the major versions are equal and the plugin's minor is not
/// newer than the runtime's.

#include <cstdint>
#include <string>

#define RHR_SDK_VERSION_MAJOR 1
#define RHR_SDK_VERSION_MINOR 1
#define RHR_SDK_VERSION_PATCH 0

namespace rhr::sdk {

/// A major.minor version of the SDK or of one interface. Majors break compatibility;
/// minors add to it.
struct Version {
  std::uint32_t major = 0;
  std::uint32_t minor = 0;

  /// True when a component built against `built` can be used by code that has `*this`.
  constexpr bool accepts(Version built) const {
    return built.major == major && built.minor <= minor;
  }
  std::string str() const { return std::to_string(major) + "." + std::to_string(minor); }
};

/// The SDK version this header set describes.
inline constexpr Version kSdkVersion{RHR_SDK_VERSION_MAJOR, RHR_SDK_VERSION_MINOR};

}  // namespace rhr::sdk
