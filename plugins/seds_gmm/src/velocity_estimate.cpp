#include "velocity_estimate.hpp"

#include <Eigen/Dense>
#include <algorithm>

namespace rhr::learn {

Eigen::MatrixXd estimate_velocity(const Eigen::MatrixXd& positions, const Eigen::VectorXd& time_s,
                                  int half_window) {
  const Eigen::Index n = positions.cols();
  Eigen::MatrixXd v = Eigen::MatrixXd::Zero(positions.rows(), n);
  if (n < 2) return v;
  const Eigen::Index h = std::max(1, half_window);
  for (Eigen::Index i = 0; i + 1 < n; ++i) {
    const Eigen::Index lo = std::max<Eigen::Index>(0, i - h), hi = std::min(n - 1, i + h);
    const Eigen::Index m = hi - lo + 1;
    // Fit p(t) = c0 + c1 (t - t_i) + c2 (t - t_i)^2; the derivative at t_i is c1. With
    // only two samples the fit is a line.
    const Eigen::Index order = m >= 3 ? 2 : 1;
    Eigen::MatrixXd T(m, order + 1);
    for (Eigen::Index r = 0; r < m; ++r) {
      const double dt = time_s[lo + r] - time_s[i];
      T(r, 0) = 1;
      T(r, 1) = dt;
      if (order == 2) T(r, 2) = dt * dt;
    }
    const Eigen::MatrixXd coeffs =
        T.colPivHouseholderQr().solve(positions.middleCols(lo, m).transpose());
    v.col(i) = coeffs.row(1).transpose();
  }
  return v;
}

}  // namespace rhr::learn
