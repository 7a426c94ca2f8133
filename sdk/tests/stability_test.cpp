#include "rhr/sdk/stability.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <stdexcept>

#include "rhr/sdk/skill_io.hpp"

namespace {

using rhr::sdk::certify;
using rhr::sdk::SkillModel;

// One component of a mixture over [x; ẋ] whose regression is ẋ = A (x − x*) + drift at the
// state mean `mu`: the joint covariance a SEDS learner writes, [Σ, ΣAᵀ; AΣ, AΣAᵀ + N].
void add_component(SkillModel& m, const Eigen::MatrixXd& a, const Eigen::VectorXd& mu,
                   const Eigen::VectorXd& drift = Eigen::VectorXd()) {
  const Eigen::Index d = a.rows();
  const Eigen::MatrixXd sigma = 0.04 * Eigen::MatrixXd::Identity(d, d);
  Eigen::VectorXd mean(2 * d);
  mean << mu, a * (mu - m.target) + (drift.size() ? drift : Eigen::VectorXd::Zero(d));
  Eigen::MatrixXd cov(2 * d, 2 * d);
  cov << sigma, sigma * a.transpose(), a * sigma,
      a * sigma * a.transpose() + 1e-3 * Eigen::MatrixXd::Identity(d, d);
  m.means.push_back(mean);
  m.covariances.push_back(cov);
  m.priors = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(m.means.size()),
                                       1.0 / static_cast<double>(m.means.size()));
}

SkillModel planar(const Eigen::Vector2d& target) {
  SkillModel m;
  m.method = "seds";
  m.state_names = {"x", "y"};
  m.frame = "target";
  m.target = target;
  return m;
}

TEST(StabilityCertificate, AStableMixtureIsCertifiedWithItsEigenvalues) {
  SkillModel m = planar({0.3, -0.1});
  Eigen::Matrix2d spiral;
  spiral << -1, 2, -2, -1;  // symmetric part −I: eigenvalue −2 of A + Aᵀ
  Eigen::Matrix2d sink;
  sink << -3, 0.5, 0.5, -0.5;
  add_component(m, spiral, Eigen::Vector2d(0.8, 0.4));
  add_component(m, sink, Eigen::Vector2d(0.5, 0.2));
  const auto c = certify(m);
  EXPECT_TRUE(c.certified) << c.reason;
  EXPECT_TRUE(c.reason.empty());
  ASSERT_EQ(c.max_eigenvalues.size(), 2u);
  EXPECT_NEAR(c.max_eigenvalues[0], -2, 1e-12);
  const Eigen::Matrix2d s = sink + sink.transpose();
  EXPECT_NEAR(c.max_eigenvalues[1],
              Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(s).eigenvalues().maxCoeff(), 1e-12);
  for (double off : c.attractor_offsets) EXPECT_LT(off, c.attractor_tolerance);
  // Written and read back, the document certifies the same.
  m.stability_margins = c.max_eigenvalues;
  EXPECT_TRUE(certify(rhr::sdk::from_document(rhr::sdk::to_document(m))).certified);
}

TEST(StabilityCertificate, APositiveEigenvalueIsNamedWhateverTheMarginsClaim) {
  SkillModel m = planar({0, 0});
  add_component(m, -Eigen::Matrix2d::Identity(), Eigen::Vector2d(0.4, 0.1));
  Eigen::Matrix2d unstable;
  unstable << 0.5, 0, 0, -1;
  add_component(m, unstable, Eigen::Vector2d(0.2, 0.3));
  m.stability_margins = {-2, -2};  // the claim: certified
  EXPECT_TRUE(rhr::sdk::is_certified(m));
  const auto c = certify(m);
  EXPECT_FALSE(c.certified);
  EXPECT_NEAR(c.max_eigenvalues[1], 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(c.attractor_offsets[1]));
  EXPECT_EQ(c.reason, "component 1: the largest eigenvalue of A_1 + A_1^T is 1, not negative");
}

TEST(StabilityCertificate, AnAttractorAwayFromTheTargetIsRefused) {
  SkillModel m = planar({0.1, 0.1});
  add_component(m, -Eigen::Matrix2d::Identity(), Eigen::Vector2d(0.4, 0.1));
  // ẋ = −2 (x − x*) + (0.04, 0): the field vanishes 0.02 from the target.
  add_component(m, -2 * Eigen::Matrix2d::Identity(), Eigen::Vector2d(0.6, 0.3),
                Eigen::Vector2d(0.04, 0));
  const auto c = certify(m);
  EXPECT_FALSE(c.certified);
  EXPECT_LT(c.attractor_offsets[0], c.attractor_tolerance);
  EXPECT_NEAR(c.attractor_offsets[1], 0.02, 1e-12);
  EXPECT_EQ(c.reason.rfind("component 1: its field vanishes 0.02 from the target, not at it", 0),
            0u)
      << c.reason;
  // A round-off-sized offset is not a failure.
  SkillModel close = planar({0.1, 0.1});
  add_component(close, -Eigen::Matrix2d::Identity(), Eigen::Vector2d(0.4, 0.1),
                Eigen::Vector2d(1e-12, 0));
  EXPECT_TRUE(certify(close).certified);
}

TEST(StabilityCertificate, AnIncompleteModelIsAnError) {
  SkillModel m = planar({0, 0});
  EXPECT_THROW(certify(m), std::invalid_argument);  // no components
  add_component(m, -Eigen::Matrix2d::Identity(), Eigen::Vector2d(0.4, 0.1));
  m.covariances[0](0, 0) = -1;  // state covariance not positive definite
  EXPECT_THROW(certify(m), std::invalid_argument);
}

}  // namespace
