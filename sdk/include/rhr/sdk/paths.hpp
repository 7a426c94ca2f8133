#pragma once
/// @file
/// Finding data files (robot models, scenes) that parameters name.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"

namespace rhr::sdk {

/// Directories searched for data, in order: the graph's directory, each entry of
/// RHR_MODEL_PATH (colon-separated), then `<prefix>/share/rhr/models` and
/// `<prefix>/share/rhr` (for `config/...`) of the running executable's install prefix
/// (also present in a build tree).
std::vector<std::filesystem::path> data_search_path(const ComponentContext& context);

/// Resolves `name`: an absolute path is taken as it is; a relative one is looked up in
/// data_search_path(). Throws std::runtime_error listing every place tried.
std::filesystem::path find_data_file(const std::string& name, const ComponentContext& context);

}  // namespace rhr::sdk
