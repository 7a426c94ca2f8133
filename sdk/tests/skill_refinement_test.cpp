// Refinement by self-exploration (skill_refinement.hpp): moved skills keep their
// certificate and vanish at the moved attractor; PoWER moves a skill to where the reward is.
#include "rhr/sdk/skill_refinement.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rhr/sdk/stability.hpp"

namespace {

// A certified 2-D SEDS model of two components: ẋ = A_k (x − x*), A_k + A_kᵀ < 0.
rhr::sdk::SkillModel two_component_model() {
  rhr::sdk::SkillModel m;
  m.method = "seds";
  m.state_names = {"x", "y"};
  m.frame = "cup";
  m.target = Eigen::Vector2d(0.1, 0.2);
  m.priors = Eigen::Vector2d(0.4, 0.6);
  const Eigen::Matrix2d a[2] = {(Eigen::Matrix2d() << -2, 0.5, -0.5, -1).finished(),
                                (Eigen::Matrix2d() << -1, 0, 0, -3).finished()};
  const Eigen::Vector2d mu[2] = {{0.3, 0.1}, {0.15, 0.4}};
  for (int k = 0; k < 2; ++k) {
    const Eigen::Matrix2d sxx = (Eigen::Matrix2d() << 0.01, 0.002, 0.002, 0.02).finished();
    Eigen::MatrixXd cov(4, 4);
    cov.topLeftCorner(2, 2) = sxx;
    cov.bottomLeftCorner(2, 2) = a[k] * sxx;
    cov.topRightCorner(2, 2) = (a[k] * sxx).transpose();
    cov.bottomRightCorner(2, 2) =
        a[k] * sxx * a[k].transpose() + 0.001 * Eigen::Matrix2d::Identity();
    Eigen::VectorXd mean(4);
    mean << mu[k], a[k] * (mu[k] - m.target);
    m.means.push_back(mean);
    m.covariances.push_back(cov);
  }
  m.metadata["version"] = "3";
  return m;
}

TEST(OffsetSkill, AMovedSkillKeepsItsCertificateAndVanishesAtTheMovedAttractor) {
  const auto m = two_component_model();
  ASSERT_TRUE(rhr::sdk::certify(m).certified);
  rhr::sdk::SkillOffsets o;
  o.translation = Eigen::Vector2d(0.03, -0.02);
  o.means = {Eigen::Vector2d(0.01, 0.0), Eigen::Vector2d(-0.02, 0.01)};
  const auto moved = rhr::sdk::offset_skill(m, o);
  const auto c = rhr::sdk::certify(moved);
  EXPECT_TRUE(c.certified) << c.reason;
  EXPECT_TRUE(moved.target.isApprox(Eigen::Vector2d(0.13, 0.18)));
  EXPECT_TRUE(moved.means[1].head(2).isApprox(Eigen::Vector2d(0.16, 0.39)));
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_TRUE(moved.covariances[k].isApprox(m.covariances[k])) << "the gains are kept";
    EXPECT_LT(c.attractor_offsets[k], 1e-12);
  }
}

TEST(OffsetSkill, BadOffsetsAndUncertifiedModelsAreRefused) {
  const auto m = two_component_model();
  rhr::sdk::SkillOffsets o;
  o.translation = Eigen::Vector3d::Zero();
  EXPECT_THROW(rhr::sdk::offset_skill(m, o), std::invalid_argument);
  o.translation = Eigen::Vector2d(std::numeric_limits<double>::quiet_NaN(), 0);
  EXPECT_THROW(rhr::sdk::offset_skill(m, o), std::invalid_argument);
  o.translation = Eigen::Vector2d::Zero();
  o.means = {Eigen::Vector2d::Zero()};
  EXPECT_THROW(rhr::sdk::offset_skill(m, o), std::invalid_argument);
  auto unstable = m;
  unstable.means[0].tail(2) += Eigen::Vector2d(0.5, 0);  // its field no longer ends at x*
  o.means.clear();
  try {
    rhr::sdk::offset_skill(unstable, o);
    FAIL() << "an uncertified model was moved";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not certified"), std::string::npos) << e.what();
  }
}

TEST(RefineByExploration, MovesTheSkillToWhereTheRewardIsAndRecordsItsProvenance) {
  const auto m = two_component_model();
  // The world rewards an attractor near (0.16, 0.15): 5 cm off the taught one.
  const Eigen::Vector2d best(0.16, 0.15);
  int calls = 0;
  const auto reward = [&](const rhr::sdk::SkillModel& c, int index) {
    EXPECT_EQ(index, calls++);
    EXPECT_TRUE(rhr::sdk::certify(c).certified) << "every try keeps the certificate";
    return std::exp(-(c.target - best).squaredNorm() / (0.03 * 0.03));
  };
  rhr::sdk::RefinementOptions o;
  o.iterations = 12;
  o.rollouts = 8;
  o.translation_std = Eigen::Vector2d(0.02, 0.02);
  o.target_reward = 2;  // never: run every iteration
  const auto r = rhr::sdk::refine_by_exploration(m, reward, o);
  EXPECT_EQ(calls, 96);
  EXPECT_EQ(r.rollouts.size(), 96u);
  EXPECT_LT((r.model.target - best).norm(), 0.012) << r.model.target.transpose();
  EXPECT_GT(r.iteration_rewards.back(), r.iteration_rewards.front());
  EXPECT_TRUE(rhr::sdk::certify(r.model).certified);
  EXPECT_EQ(r.model.metadata.at("refined_from"), "3");
  EXPECT_EQ(r.model.metadata.at("refinement_tries"), "96");
  EXPECT_NE(r.model.metadata.at("refinement").find("PoWER"), std::string::npos);
  // The same seed repeats the run exactly.
  calls = 0;
  const auto again = rhr::sdk::refine_by_exploration(m, reward, o);
  EXPECT_EQ(again.model.target, r.model.target);
}

TEST(RefineByExploration, BadOptionsAndRewardsAreClearErrors) {
  const auto m = two_component_model();
  const auto one = [](const rhr::sdk::SkillModel&, int) { return 1.0; };
  rhr::sdk::RefinementOptions o;
  o.translation_std = Eigen::Vector3d::Constant(0.01);
  EXPECT_THROW(rhr::sdk::refine_by_exploration(m, one, o), std::invalid_argument);
  o.translation_std = Eigen::Vector2d(-0.01, 0.01);
  EXPECT_THROW(rhr::sdk::refine_by_exploration(m, one, o), std::invalid_argument);
  o.translation_std = Eigen::Vector2d(0.01, 0.01);
  o.rollouts = 0;
  EXPECT_THROW(rhr::sdk::refine_by_exploration(m, one, o), std::invalid_argument);
  o.rollouts = 4;
  const auto nan = [](const rhr::sdk::SkillModel&, int) {
    return std::numeric_limits<double>::quiet_NaN();
  };
  try {
    rhr::sdk::refine_by_exploration(m, nan, o);
    FAIL() << "a NaN reward was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("try 0"), std::string::npos) << e.what();
  }
  // An iteration whose tries all earn the target reward ends the run.
  const auto r = rhr::sdk::refine_by_exploration(m, one, o);
  EXPECT_EQ(r.rollouts.size(), 4u);
}

}  // namespace
