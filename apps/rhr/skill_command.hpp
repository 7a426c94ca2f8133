#pragma once
// `rhr skill learn | reproduce | plot`: learning skills from demonstration files.

#include <string>
#include <vector>

namespace rhr::apps {

/// Runs `rhr skill ...` with the words after "skill"; returns the exit code. Plugin
/// directories (--path) are searched before the standard path.
int run_skill_command(const std::vector<std::string>& args);

}  // namespace rhr::apps
