#pragma once
// `rhr perceive --scene FILE ...`: the tool a user points at a scene. The default plant on
// the scene, settled standing, head turned, both cameras rendered, perception run with the
// scene's objects as catalogue, the detections printed (or written as JSON lines).

#include <string>
#include <vector>

namespace rhr::apps {

/// Runs `rhr perceive ...` with the words after "perceive"; returns the exit code (2 for
/// bad usage, 1 when something fails).
int run_perceive_command(const std::vector<std::string>& args);

}  // namespace rhr::apps
