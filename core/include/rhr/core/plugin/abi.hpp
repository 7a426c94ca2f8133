#pragma once
/// @file
/// How the loader compares a component's ABI tag with the runtime's.

#include <string>
#include <string_view>

#include "rhr/sdk/component.hpp"

namespace rhr::core {

/// Why a component of `kind` whose descriptor says ABI `built` cannot run in a runtime of
/// ABI `runtime`; empty when it can. The part before "-opencv" (standard library, Eigen)
/// must be equal. The OpenCV part is compared only when both tags have it; a component of
/// a kind that passes images (rhr/sdk/detail/image_kinds.def) must have it.
std::string abi_mismatch(sdk::Kind kind, std::string_view built, std::string_view runtime);

}  // namespace rhr::core
