#pragma once
// `rhr experiment spoon-in-cup|reach-grasp-spoon`: the seed's teaching experiments (§6.2.2)
// in the Simbody lab (apps/experiment), with JSON lines and SVG figures.

#include <string>
#include <vector>

namespace rhr::apps {

/// Runs `rhr experiment ...` with the words after "experiment"; returns the exit code.
int run_experiment_command(const std::vector<std::string>& args);

}  // namespace rhr::apps
