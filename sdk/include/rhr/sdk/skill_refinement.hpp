#pragma once
/// @file
/// Refinement of a learned skill by self-exploration (seed §5.3, second stage): the robot
/// tries perturbed versions of the skill's parameters in its own world, weighs each try by
/// the reward it earned, and moves the parameters towards the well-rewarded tries (PoWER,
/// Kober & Peters 2009: episodic, reward-weighted averaging of the exploration, with
/// importance sampling of the best tries so far).
///
/// The explored parameters are a translation of the whole skill (its attractor and every
/// component's state mean move together) and each component's own state-mean offset. The
/// velocity means are recomputed from each component's own gain, μ_k^ẋ = A_k (μ_k^x − x*),
/// and the covariances are kept, so A_k is unchanged and every explored model keeps the
/// SEDS certificate of the model it came from (stability.hpp).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "rhr/sdk/skill.hpp"

namespace rhr::sdk {

/// How a skill's parameters are moved: a translation of the whole skill (D) and one offset
/// per component's state mean (K × D), in the state's units.
struct SkillOffsets {
  Eigen::VectorXd translation;         ///< D
  std::vector<Eigen::VectorXd> means;  ///< K × D (empty: none)
};

/// `model` moved by `offsets`: the attractor and every state mean translated, each state
/// mean also moved by its own offset, each velocity mean recomputed from the component's
/// gain so that its field still vanishes at the (moved) attractor. Throws
/// std::invalid_argument for a malformed model (as certify() does), for offsets of the wrong
/// size or non-finite ones, or for a model that is not certified (its gains would not make
/// a stable field).
SkillModel offset_skill(const SkillModel& model, const SkillOffsets& offsets);

struct RefinementOptions {
  int iterations = 6;  ///< updates of the parameters
  int rollouts = 8;    ///< tries per iteration
  /// Exploration: standard deviation of the translation per state dimension (D, state
  /// units; 0 leaves a dimension alone).
  Eigen::VectorXd translation_std;
  /// Standard deviation of each component's own mean offset, as a share of translation_std.
  double mean_share = 0.5;
  /// PoWER's importance sampling: the update averages the best `elite` tries of all so far.
  int elite = 8;
  /// Stop early once an iteration's tries all earn at least this reward.
  double target_reward = 1.0;
  std::uint64_t seed = 1;
};

/// One try.
struct RefinementRollout {
  int iteration = 0;
  int index = 0;  ///< over the whole run
  SkillOffsets offsets;
  double reward = 0;
};

struct RefinementResult {
  SkillModel model;      ///< the refined skill, with provenance in its metadata
  SkillOffsets offsets;  ///< where the parameters ended, from the original model
  std::vector<RefinementRollout> rollouts;
  /// Mean reward of each iteration's tries.
  std::vector<double> iteration_rewards;
};

/// The reward of one try of `candidate` (in [0, 1], higher is better; the robot runs it in
/// its world). `index` counts the tries of the run from 0.
using RewardFunction = std::function<double(const SkillModel& candidate, int index)>;

/// PoWER over the skill's translation and mean offsets. Each iteration draws
/// options.rollouts tries around the current parameters, asks `reward` for each, and sets
/// the parameters to the reward-weighted mean of the best `elite` tries of the run. The
/// result's metadata names the method, the tries, the rewards and the parent model
/// (`refined_from`: the model's `version` or `name` metadata when it has one). Throws
/// std::invalid_argument for bad options (non-positive counts, an exploration of the wrong
/// size, negative or non-finite), or what offset_skill() throws; a reward that is not a
/// finite number in [0, 1] is std::invalid_argument too, naming the try.
RefinementResult refine_by_exploration(const SkillModel& model, const RewardFunction& reward,
                                       const RefinementOptions& options);

}  // namespace rhr::sdk
