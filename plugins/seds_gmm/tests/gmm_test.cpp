// EM, k-means and BIC on data with known answers and on degenerate data.
#include <gtest/gtest.h>

#include <random>

#include "gmm.hpp"
#include "gmr.hpp"

using rhr::learn::EmOptions;
using rhr::learn::fit_gmm;
using rhr::learn::GmmError;

namespace {

// Two well-separated Gaussian clusters in 2-D.
Eigen::MatrixXd two_clusters(int n_each, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd X(2, 2 * n_each);
  for (int i = 0; i < n_each; ++i) {
    X.col(i) << -5 + 0.5 * g(rng), 0.3 * g(rng);
    X.col(n_each + i) << 5 + 0.3 * g(rng), 2 + 0.8 * g(rng);
  }
  return X;
}

}  // namespace

TEST(Em, RecoversTwoSeparatedClusters) {
  const auto X = two_clusters(2000, 3);
  EmOptions o;
  o.k = 2;
  o.tol = 1e-8;
  const auto r = fit_gmm(X, o);
  ASSERT_TRUE(r.converged);
  const int left = r.gmm.means(0, 0) < 0 ? 0 : 1, right = 1 - left;
  EXPECT_NEAR(r.gmm.means(0, left), -5, 0.05);
  EXPECT_NEAR(r.gmm.means(1, right), 2, 0.06);
  EXPECT_NEAR(r.gmm.priors[left], 0.5, 1e-6);
  EXPECT_NEAR(std::sqrt(r.gmm.covs[static_cast<std::size_t>(left)](0, 0)), 0.5, 0.03);
  EXPECT_NEAR(std::sqrt(r.gmm.covs[static_cast<std::size_t>(right)](1, 1)), 0.8, 0.04);
  EXPECT_NEAR(r.mean_log_likelihood, rhr::learn::mean_log_likelihood(r.gmm, X), 1e-12);
}

TEST(Em, LikelihoodNeverDecreases) {
  const auto X = two_clusters(500, 5);
  EmOptions o;
  o.k = 4;
  o.tol = 1e-10;
  std::vector<double> ll;
  fit_gmm(X, o, {}, [&](int, double v) {
    ll.push_back(v);
    return true;
  });
  ASSERT_GT(ll.size(), 2u);
  for (std::size_t i = 1; i < ll.size(); ++i) EXPECT_GE(ll[i], ll[i - 1] - 1e-9) << i;
}

TEST(Em, DegenerateDataGiveFiniteModelsOrClearErrors) {
  EmOptions o;
  o.k = 3;
  // Every point the same.
  Eigen::MatrixXd same = Eigen::MatrixXd::Constant(3, 50, 1.5);
  auto r = fit_gmm(same, o);
  EXPECT_TRUE(r.gmm.means.allFinite());
  EXPECT_TRUE(std::isfinite(r.mean_log_likelihood));
  // A constant column among varying ones.
  Eigen::MatrixXd X = two_clusters(100, 1);
  Eigen::MatrixXd withconst(3, X.cols());
  withconst << X, Eigen::RowVectorXd::Constant(X.cols(), 7.0);
  r = fit_gmm(withconst, o);
  EXPECT_TRUE(std::isfinite(r.mean_log_likelihood));
  for (const auto& c : r.gmm.covs) EXPECT_TRUE(c.allFinite());
  // More components than clusters: some collapse and are restarted, never NaN.
  o.k = 12;
  r = fit_gmm(two_clusters(30, 2), o);
  EXPECT_TRUE(r.gmm.priors.allFinite());
  EXPECT_NEAR(r.gmm.priors.sum(), 1, 1e-9);
  // Fewer points than components, NaN, nothing.
  o.k = 5;
  EXPECT_THROW(fit_gmm(Eigen::MatrixXd::Random(2, 3), o), GmmError);
  Eigen::MatrixXd nan = Eigen::MatrixXd::Random(2, 100);
  nan(1, 7) = std::nan("");
  EXPECT_THROW(fit_gmm(nan, o), GmmError);
  EXPECT_THROW(fit_gmm(Eigen::MatrixXd(2, 0), o), GmmError);
  // Fewer points than dimensions still works with the regularisation.
  o.k = 1;
  r = fit_gmm(Eigen::MatrixXd::Random(6, 3), o);
  EXPECT_TRUE(std::isfinite(r.mean_log_likelihood));
}

TEST(Em, IterationCapEndsTheRun) {
  EmOptions o;
  o.k = 6;
  o.tol = 0;  // would never converge on the gain alone
  o.max_iter = 7;
  const auto r = fit_gmm(two_clusters(200, 9), o);
  EXPECT_EQ(r.iterations, 7);
  EXPECT_FALSE(r.converged);
}

TEST(Em, TimeBinnedStartAndBic) {
  const auto X = two_clusters(300, 4);
  Eigen::VectorXd phase(X.cols());
  for (Eigen::Index i = 0; i < X.cols(); ++i) phase[i] = i < 300 ? 0.25 : 0.75;
  EmOptions o;
  o.k = 2;
  o.init = rhr::learn::GmmInit::TimeBins;
  const auto r = fit_gmm(X, o, phase);
  EXPECT_LT(std::abs(std::abs(r.gmm.means(0, 0)) - 5), 0.2);
  EXPECT_THROW(fit_gmm(X, o, Eigen::VectorXd(3)), GmmError);
  const auto b = rhr::learn::fit_gmm_bic(X, 6, EmOptions{});
  EXPECT_EQ(b.gmm.k(), 2u);
}

TEST(Kmeans, SeparatesClustersAndIsDeterministic) {
  const auto X = two_clusters(100, 8);
  const auto a = rhr::learn::kmeans(X, 2, 50, 1), b = rhr::learn::kmeans(X, 2, 50, 1);
  EXPECT_EQ(a, b);
  for (int i = 1; i < 100; ++i) EXPECT_EQ(a[static_cast<std::size_t>(i)], a[0]);
  for (int i = 101; i < 200; ++i) EXPECT_EQ(a[static_cast<std::size_t>(i)], a[100]);
  EXPECT_NE(a[0], a[100]);
}

TEST(Gmr, ConditionalMeanOfOneGaussianIsLinearRegression) {
  rhr::learn::Gmm g;
  g.priors = Eigen::VectorXd::Ones(1);
  g.means = Eigen::MatrixXd(2, 1);
  g.means << 1, 2;
  Eigen::MatrixXd S(2, 2);
  S << 4, 2, 2, 3;
  g.covs = {S};
  const rhr::learn::Gmr gmr(g, 1);
  Eigen::VectorXd x(1);
  x << 3;
  // E[y|x] = mu_y + S_yx / S_xx (x - mu_x) = 2 + 0.5 * 2 = 3; Var = 3 - 2*2/4 = 2.
  EXPECT_NEAR(gmr.velocity(x)[0], 3, 1e-12);
  EXPECT_NEAR(gmr.covariance(x)(0, 0), 2, 1e-12);
  EXPECT_THROW(gmr.velocity(Eigen::VectorXd(2)), std::invalid_argument);
}
