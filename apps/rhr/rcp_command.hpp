#pragma once
// `rhr rcp HOST:PORT [--script FILE]`: an RCP console on a robot's tcp link (line framing),
// and `rhr user hash`: the users-file hash line of a password read from stdin.

#include <string>
#include <vector>

namespace rhr::apps {

/// Runs `rhr rcp ...` with the words after "rcp"; returns the exit code.
int run_rcp_command(const std::vector<std::string>& args);
/// Runs `rhr user ...` with the words after "user"; returns the exit code.
int run_user_command(const std::vector<std::string>& args);

}  // namespace rhr::apps
