#include "rhr/sdk/stability.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace rhr::sdk {
namespace {

// Relative to the task's scale: a SEDS model written and read back is exact to
// ~1e-15, while an edited mean moves the equilibrium by a visible fraction of the task.
constexpr double kRelativeAttractorTolerance = 1e-6;

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

StabilityCertificate certify(const SkillModel& model) {
  const auto d = static_cast<Eigen::Index>(model.dimension());
  const std::size_t k = model.components();
  if (d == 0 || k == 0 || model.target.size() != d || model.means.size() != k ||
      model.covariances.size() != k) {
    throw std::invalid_argument(
        "certify: the model is incomplete (it needs a target of its dimension and one mean and "
        "covariance per component)");
  }
  StabilityCertificate c;
  double scale = 0;
  std::vector<Eigen::MatrixXd> gains(k);
  for (std::size_t i = 0; i < k; ++i) {
    const Eigen::VectorXd& mean = model.means[i];
    const Eigen::MatrixXd& cov = model.covariances[i];
    if (mean.size() != 2 * d || cov.rows() != 2 * d || cov.cols() != 2 * d) {
      throw std::invalid_argument("certify: component " + std::to_string(i) +
                                  " does not have 2D means and a 2D x 2D covariance");
    }
    const Eigen::LLT<Eigen::MatrixXd> sxx(cov.topLeftCorner(d, d));
    if (sxx.info() != Eigen::Success) {
      throw std::invalid_argument("certify: component " + std::to_string(i) +
                                  "'s state covariance is not positive definite");
    }
    // A = Σ_ẋx Σ_xx⁻¹, so Aᵀ = Σ_xx⁻¹ Σ_xẋ (Σ_xx is symmetric).
    gains[i] = sxx.solve(cov.topRightCorner(d, d)).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(gains[i] + gains[i].transpose(),
                                                            Eigen::EigenvaluesOnly);
    c.max_eigenvalues.push_back(es.eigenvalues().maxCoeff());
    scale = std::max(
        {scale, (mean.head(d) - model.target).norm(), std::sqrt(cov.topLeftCorner(d, d).trace())});
  }
  c.attractor_tolerance =
      kRelativeAttractorTolerance * std::max(scale, std::numeric_limits<double>::min());

  for (std::size_t i = 0; i < k; ++i) {
    const double e = c.max_eigenvalues[i];
    if (!(e < 0)) {
      c.attractor_offsets.push_back(std::numeric_limits<double>::quiet_NaN());
      if (c.reason.empty()) {
        c.reason = "component " + std::to_string(i) + ": the largest eigenvalue of A_" +
                   std::to_string(i) + " + A_" + std::to_string(i) + "^T is " + number(e) +
                   ", not negative";
      }
      continue;
    }
    // Component i's field A(x − x*) + r vanishes at x* − A⁻¹ r, where r is its velocity at
    // the target.
    const Eigen::VectorXd& mean = model.means[i];
    const Eigen::VectorXd r = mean.tail(d) - gains[i] * (mean.head(d) - model.target);
    const double offset = gains[i].partialPivLu().solve(r).norm();
    c.attractor_offsets.push_back(offset);
    if (!(offset <= c.attractor_tolerance) && c.reason.empty()) {
      c.reason = "component " + std::to_string(i) + ": its field vanishes " + number(offset) +
                 " from the target, not at it (tolerance " + number(c.attractor_tolerance) + ")";
    }
  }
  c.certified = c.reason.empty();
  return c;
}

}  // namespace rhr::sdk
