#pragma once
// Refinement by self-exploration on the remote robot (seed §5.3, second stage; issue 14 §2),
// measured: a skill taught in the lab is tried in the robot's own world, where the cup
// stands elsewhere; the robot explores perturbed versions of the skill's parameters there
// (sdk::refine_by_exploration, PoWER over the skill's translation and component means,
// every try certified) and the refined skill is measured on fresh trials.

#include <vector>

#include "rhr/experiment/teaching_experiment.hpp"
#include "rhr/sdk/skill_refinement.hpp"

namespace rhr::experiment {

struct RefinementExperimentOptions {
  LabLayout world;             ///< the robot's own world
  int evaluation_trials = 30;  ///< before and after, the same perturbations
  /// Each trial's perturbation is drawn as in the experiment but smaller: the target moved
  /// by up to this much and turned by up to max_turn_rad around where it stands, or the
  /// hand held back.
  double max_shift_m = 0.01;
  double max_turn_rad = 5 * 3.14159265358979323846 / 180;
  sdk::RefinementOptions search;  ///< translation_std empty: 1.5 cm in x and y, 0.5 cm in z
};

struct RefinementExperimentResult {
  std::vector<TrialResult> before, after;  ///< the taught and the refined skill
  int successes_before = 0, successes_after = 0;
  std::vector<TrialResult> tries;        ///< the exploration's trials
  sdk::RefinementResult refinement;      ///< of the explored model
  std::vector<sdk::SkillModel> refined;  ///< the models to use (coupled: one; decoupled: two)
  double wall_time_s = 0;
};

/// Explores the position part of `taught`'s skill (the coupled model's position dimensions,
/// or the decoupled position model) in `options.world` with `lab`, from trials whose
/// perturbations are drawn from the lab's seed (a stream apart from the evaluation's).
RefinementExperimentResult refine_in_world(TeachingLab& lab, const Taught& taught,
                                           const RefinementExperimentOptions& options);

}  // namespace rhr::experiment
