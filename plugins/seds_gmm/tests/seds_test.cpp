// SEDS: analytic gradients against finite differences, and a fitted model that is
// certified and converges.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "gmm.hpp"
#include "seds.hpp"

namespace {

// Demonstrations of a curved 2-D motion ending at `target`.
void demos(Eigen::MatrixXd& X, Eigen::MatrixXd& Xd, const Eigen::Vector2d& target, int n_demos,
           int n_points) {
  X.resize(2, n_demos * n_points);
  Xd.resize(2, n_demos * n_points);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0, 0.01);
  for (int d = 0; d < n_demos; ++d) {
    const double a = 0.8 + 0.2 * d;
    for (int i = 0; i < n_points; ++i) {
      const double t = 3.0 * i / (n_points - 1);
      const double s = std::exp(-1.5 * t);
      const int c = d * n_points + i;
      X.col(c) << target.x() + a * s * std::cos(2 * t),
          target.y() + a * s * std::sin(2 * t) + noise(rng);
      Xd.col(c) << a * s * (-1.5 * std::cos(2 * t) - 2 * std::sin(2 * t)),
          a * s * (-1.5 * std::sin(2 * t) + 2 * std::cos(2 * t));
    }
  }
}

// The analytic gradient of the objective at `th` against central finite differences.
void expect_gradient_matches(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Xd, Eigen::Index K,
                             rhr::learn::SedsObjective objective, const Eigen::VectorXd& th) {
  Eigen::VectorXd grad, dummy;
  const double f = rhr::learn::detail::seds_objective(X, Xd, K, objective, th, grad);
  ASSERT_TRUE(std::isfinite(f));
  ASSERT_EQ(grad.size(), th.size());
  for (Eigen::Index i = 0; i < th.size(); ++i) {
    const double h = 1e-6;
    Eigen::VectorXd p = th, m = th;
    p[i] += h;
    m[i] -= h;
    const double fd = (rhr::learn::detail::seds_objective(X, Xd, K, objective, p, dummy) -
                       rhr::learn::detail::seds_objective(X, Xd, K, objective, m, dummy)) /
                      (2 * h);
    EXPECT_NEAR(grad[i], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "parameter " << i;
  }
}

}  // namespace

class SedsGradient : public ::testing::TestWithParam<rhr::learn::SedsObjective> {};

TEST_P(SedsGradient, MatchesFiniteDifferences) {
  Eigen::MatrixXd X, Xd;
  demos(X, Xd, Eigen::Vector2d::Zero(), 2, 40);
  const Eigen::Index K = 3;
  const auto n = rhr::learn::detail::seds_parameter_count(2, K, GetParam());
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0, 0.3);
  Eigen::VectorXd th(n);
  for (Eigen::Index i = 0; i < n; ++i) th[i] = g(rng);
  expect_gradient_matches(X, Xd, K, GetParam(), th);
}

// The objective has fixed-size kernels for some dimensions and a general one for the rest
// (5 here); each must give the gradient finite differences give.
TEST(SedsGradientKernels, EveryDimensionMatchesFiniteDifferences) {
  for (auto objective : {rhr::learn::SedsObjective::Mse, rhr::learn::SedsObjective::Likelihood}) {
    for (const Eigen::Index d : {1, 3, 5, 7}) {
      SCOPED_TRACE("d = " + std::to_string(d));
      std::mt19937_64 rng(static_cast<std::uint64_t>(11 + d));
      std::normal_distribution<double> g(0, 1);
      Eigen::MatrixXd X(d, 30), Xd(d, 30);
      for (Eigen::Index i = 0; i < X.size(); ++i) {
        X.data()[i] = g(rng);
        Xd.data()[i] = -0.5 * X.data()[i] + 0.1 * g(rng);
      }
      const Eigen::Index K = 2;
      Eigen::VectorXd th(rhr::learn::detail::seds_parameter_count(d, K, objective));
      for (Eigen::Index i = 0; i < th.size(); ++i) th[i] = 0.3 * g(rng);
      expect_gradient_matches(X, Xd, K, objective, th);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Objectives, SedsGradient,
                         ::testing::Values(rhr::learn::SedsObjective::Mse,
                                           rhr::learn::SedsObjective::Likelihood));

TEST(Seds, FittedModelIsCertifiedAndConverges) {
  for (auto objective : {rhr::learn::SedsObjective::Mse, rhr::learn::SedsObjective::Likelihood}) {
    Eigen::MatrixXd X, Xd;
    const Eigen::Vector2d target(0.3, -0.2);
    demos(X, Xd, target, 3, 100);
    Eigen::MatrixXd joint(4, X.cols());
    joint << X, Xd;
    rhr::learn::EmOptions em;
    em.k = 4;
    const auto init = rhr::learn::fit_gmm(joint, em);
    rhr::learn::SedsOptions so;
    so.objective = objective;
    const auto m = rhr::learn::fit_seds(X, Xd, target, init.gmm, so);
    for (double margin : m.stability_margins()) EXPECT_LT(margin, 0);
    // The field is zero at the target and brings far-away starts home.
    EXPECT_LT(rhr::learn::seds_velocity(m, target).norm(), 1e-12);
    for (const Eigen::Vector2d& start :
         {Eigen::Vector2d(1.1, -0.2), Eigen::Vector2d(-3, 4), Eigen::Vector2d(10, 10)}) {
      Eigen::VectorXd x = start;
      for (int i = 0; i < 20000; ++i) x += 0.005 * rhr::learn::seds_velocity(m, x);
      EXPECT_LT((x - target).norm(), 1e-3 * (start - target).norm()) << start.transpose();
    }
    // It fits the demonstrations: velocity error well below the velocities' size.
    double se = 0;
    for (Eigen::Index i = 0; i < X.cols(); ++i) {
      se += (rhr::learn::seds_velocity(m, X.col(i)) - Xd.col(i)).squaredNorm();
    }
    EXPECT_LT(std::sqrt(se / X.cols()), 0.2 * std::sqrt(Xd.squaredNorm() / X.cols()));
  }
}
