#include "rhr/sdk/skill_refinement.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <stdexcept>

#include "rhr/sdk/stability.hpp"

namespace rhr::sdk {

namespace {

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

SkillOffsets zero_offsets(Eigen::Index d, std::size_t k) {
  SkillOffsets o;
  o.translation = Eigen::VectorXd::Zero(d);
  o.means.assign(k, Eigen::VectorXd::Zero(d));
  return o;
}

}  // namespace

SkillModel offset_skill(const SkillModel& model, const SkillOffsets& offsets) {
  const StabilityCertificate cert = certify(model);  // throws for a malformed model
  if (!cert.certified) {
    throw std::invalid_argument("offset_skill: the model is not certified stable (" + cert.reason +
                                "), so its gains do not give a stable field when moved");
  }
  const auto d = static_cast<Eigen::Index>(model.dimension());
  const std::size_t k = model.components();
  if (offsets.translation.size() != d || !offsets.translation.allFinite()) {
    throw std::invalid_argument("offset_skill: the translation needs " + std::to_string(d) +
                                " finite numbers");
  }
  if (!offsets.means.empty() && offsets.means.size() != k) {
    throw std::invalid_argument("offset_skill: " + std::to_string(offsets.means.size()) +
                                " mean offsets for " + std::to_string(k) + " components");
  }
  SkillModel out = model;
  out.target = model.target + offsets.translation;
  for (std::size_t i = 0; i < k; ++i) {
    const Eigen::MatrixXd& cov = model.covariances[i];
    Eigen::VectorXd shift = offsets.translation;
    if (!offsets.means.empty()) {
      if (offsets.means[i].size() != d || !offsets.means[i].allFinite()) {
        throw std::invalid_argument("offset_skill: component " + std::to_string(i) +
                                    "'s mean offset needs " + std::to_string(d) +
                                    " finite numbers");
      }
      shift += offsets.means[i];
    }
    // The component's gain A = Σ_ẋx Σ_xx⁻¹ (as certify() reads it), kept.
    const Eigen::MatrixXd gain = Eigen::LLT<Eigen::MatrixXd>(cov.topLeftCorner(d, d))
                                     .solve(cov.topRightCorner(d, d))
                                     .transpose();
    out.means[i].head(d) = model.means[i].head(d) + shift;
    out.means[i].tail(d) = gain * (out.means[i].head(d) - out.target);
  }
  return out;
}

RefinementResult refine_by_exploration(const SkillModel& model, const RewardFunction& reward,
                                       const RefinementOptions& o) {
  const auto d = static_cast<Eigen::Index>(model.dimension());
  const std::size_t k = model.components();
  if (o.iterations < 1 || o.rollouts < 1 || o.elite < 1) {
    throw std::invalid_argument(
        "refine_by_exploration: iterations, rollouts and elite must be > 0");
  }
  if (o.translation_std.size() != d || !o.translation_std.allFinite() ||
      (o.translation_std.array() < 0).any()) {
    throw std::invalid_argument("refine_by_exploration: translation_std needs " +
                                std::to_string(d) + " finite numbers >= 0");
  }
  if (!(o.mean_share >= 0) || !std::isfinite(o.mean_share)) {
    throw std::invalid_argument("refine_by_exploration: mean_share must be a finite number >= 0");
  }
  if (!reward) throw std::invalid_argument("refine_by_exploration: no reward function");
  offset_skill(model, zero_offsets(d, k));  // refuses a malformed or uncertified model

  std::mt19937_64 rng(o.seed * 2654435761u + 7u);
  std::normal_distribution<double> normal(0.0, 1.0);
  RefinementResult res;
  SkillOffsets current = zero_offsets(d, k);
  int index = 0;
  for (int it = 0; it < o.iterations; ++it) {
    double sum = 0;
    bool all_good = true;
    for (int r = 0; r < o.rollouts; ++r) {
      RefinementRollout roll;
      roll.iteration = it;
      roll.index = index;
      roll.offsets = current;
      for (Eigen::Index j = 0; j < d; ++j)
        roll.offsets.translation[j] += o.translation_std[j] * normal(rng);
      for (auto& m : roll.offsets.means) {
        for (Eigen::Index j = 0; j < d; ++j)
          m[j] += o.mean_share * o.translation_std[j] * normal(rng);
      }
      const SkillModel candidate = offset_skill(model, roll.offsets);
      roll.reward = reward(candidate, index);
      if (!std::isfinite(roll.reward) || roll.reward < 0 || roll.reward > 1) {
        throw std::invalid_argument("refine_by_exploration: try " + std::to_string(index) +
                                    " earned a reward of " + num(roll.reward) +
                                    "; rewards are numbers in [0, 1]");
      }
      sum += roll.reward;
      all_good = all_good && roll.reward >= o.target_reward;
      res.rollouts.push_back(std::move(roll));
      ++index;
    }
    res.iteration_rewards.push_back(sum / o.rollouts);
    // PoWER: the parameters become the reward-weighted mean of the best tries so far.
    std::vector<std::size_t> order(res.rollouts.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return res.rollouts[a].reward > res.rollouts[b].reward;
    });
    const std::size_t n = std::min<std::size_t>(order.size(), static_cast<std::size_t>(o.elite));
    double w = 0;
    SkillOffsets next = zero_offsets(d, k);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& roll = res.rollouts[order[i]];
      w += roll.reward;
      next.translation += roll.reward * roll.offsets.translation;
      for (std::size_t c = 0; c < k; ++c) next.means[c] += roll.reward * roll.offsets.means[c];
    }
    if (w > 0) {
      next.translation /= w;
      for (auto& m : next.means) m /= w;
      current = next;
    }  // with no reward at all the search stays where it is and explores again
    if (all_good) break;
  }
  res.offsets = current;
  res.model = offset_skill(model, current);
  auto& meta = res.model.metadata;
  const auto parent = model.metadata.count("version") ? model.metadata.at("version")
                      : model.metadata.count("name")  ? model.metadata.at("name")
                                                      : std::string("unnamed");
  meta["refined_from"] = parent;
  meta["refinement"] = "self-exploration (PoWER) over the translation and the component means";
  meta["refinement_tries"] = std::to_string(res.rollouts.size());
  meta["refinement_iterations"] = std::to_string(res.iteration_rewards.size());
  std::string rewards;
  for (double r : res.iteration_rewards) rewards += (rewards.empty() ? "" : ",") + num(r);
  meta["refinement_mean_rewards"] = rewards;
  std::string t;
  for (Eigen::Index j = 0; j < d; ++j) t += (j ? "," : "") + num(current.translation[j]);
  meta["refinement_translation"] = t;
  return res;
}

}  // namespace rhr::sdk
