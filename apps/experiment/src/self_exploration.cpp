#include "rhr/experiment/self_exploration.hpp"

#include <chrono>
#include <stdexcept>

namespace rhr::experiment {

RefinementExperimentResult refine_in_world(TeachingLab& lab, const Taught& taught,
                                           const RefinementExperimentOptions& o) {
  const auto w0 = std::chrono::steady_clock::now();
  if (taught.models.empty()) throw std::invalid_argument("refine_in_world: nothing was taught");
  if (o.evaluation_trials < 1) throw std::invalid_argument("refine_in_world: no evaluation trials");
  const std::uint64_t seed = lab.options().seed;
  RefinementExperimentResult out;
  const auto evaluate = [&](const std::vector<sdk::SkillModel>& models,
                            std::vector<TrialResult>& into) {
    int ok = 0;
    for (int i = 0; i < o.evaluation_trials; ++i) {
      // The evaluation's perturbations: one stream, the same before and after.
      into.push_back(lab.trial(
          i, models, draw_perturbation(seed + 7919, i, o.max_shift_m, o.max_turn_rad), o.world));
      ok += into.back().success ? 1 : 0;
    }
    return ok;
  };
  out.successes_before = evaluate(taught.models, out.before);

  // The explored model: the first one (coupled: position and orientation, of which only the
  // position dimensions move; decoupled: the position model).
  const sdk::SkillModel& explored = taught.models.front();
  sdk::RefinementOptions search = o.search;
  if (search.translation_std.size() == 0) {
    search.translation_std = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(explored.dimension()));
    search.translation_std.head<3>() << 0.015, 0.015, 0.005;
  }
  search.seed = seed;
  const auto with = [&](const sdk::SkillModel& candidate) {
    std::vector<sdk::SkillModel> models = taught.models;
    models.front() = candidate;
    return models;
  };
  const sdk::RewardFunction reward = [&](const sdk::SkillModel& candidate, int index) {
    // The exploration's own perturbations (a stream apart from the evaluation's).
    TrialResult t =
        lab.trial(1000 + index, with(candidate),
                  draw_perturbation(seed + 104729, index, o.max_shift_m, o.max_turn_rad), o.world);
    const double r = t.score;
    out.tries.push_back(std::move(t));
    return r;
  };
  out.refinement = sdk::refine_by_exploration(explored, reward, search);
  out.refined = with(out.refinement.model);
  out.successes_after = evaluate(out.refined, out.after);
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  return out;
}

}  // namespace rhr::experiment
