#include "preview_control.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rhr::lipm {

PreviewControl::PreviewControl(double period_s, double com_height_m, double gravity,
                               double preview_s, double q_zmp, double r_jerk)
    : period_(period_s), height_over_g_(com_height_m / gravity) {
  if (!(period_s > 0 && com_height_m > 0 && gravity > 0 && preview_s >= period_s && q_zmp > 0 &&
        r_jerk > 0)) {
    throw std::invalid_argument(
        "preview control: period, CoM height, gravity, preview and "
        "weights must be positive (preview at least one period)");
  }
  const double t = period_s;
  Eigen::Matrix3d a;
  a << 1, t, t * t / 2, 0, 1, t, 0, 0, 1;
  const Eigen::Vector3d b(t * t * t / 6, t * t / 2, t);
  const Eigen::RowVector3d c(1, 0, -height_over_g_);

  // P = AᵀPA + CᵀQC − AᵀPB (R + BᵀPB)⁻¹ BᵀPA, iterated from P = CᵀQC until it settles.
  Eigen::Matrix3d p = q_zmp * c.transpose() * c;
  for (iterations_ = 1; iterations_ <= 100000; ++iterations_) {
    const double s = r_jerk + b.dot(p * b);
    const Eigen::Vector3d pb = p * b;
    const Eigen::Matrix3d next = a.transpose() * p * a + q_zmp * c.transpose() * c -
                                 (a.transpose() * pb) * (pb.transpose() * a) / s;
    const double change = (next - p).norm();
    p = next;
    if (change <= 1e-12 * std::max(1.0, p.norm())) break;
  }
  if (!p.allFinite()) throw std::runtime_error("preview control: the Riccati iteration diverged");
  const double s = r_jerk + b.dot(p * b);
  state_gain_ = (b.transpose() * p * a) / s;
  // f_j = (R + BᵀPB)⁻¹ Bᵀ ((A − BK)ᵀ)^{j−1} Cᵀ Q
  const Eigen::Matrix3d closed = a - b * state_gain_;
  Eigen::Vector3d v = c.transpose() * q_zmp;
  const auto n = static_cast<std::size_t>(std::lround(preview_s / period_s));
  gains_.resize(n);
  double sum = 0;
  for (std::size_t j = 0; j < n; ++j) {
    gains_[j] = b.dot(v) / s;
    sum += gains_[j];
    v = closed.transpose() * v;
  }
  // A finite preview drops the tail of the gains, and then a constant reference p is
  // tracked at p · Σf / K₁: on the Moon (z_c / g six times Earth's) 5 % short, 5 cm a metre
  // from the origin. Scaled so that Σf = K₁, the CoM settles on the reference anywhere.
  captured_ = sum / state_gain_[0];
  if (!(captured_ > 0)) throw std::runtime_error("preview control: the preview gains vanish");
  for (double& g : gains_) g /= captured_;
}

double PreviewControl::jerk(const Eigen::Vector3d& x, const double* future) const {
  double u = -state_gain_.dot(x);
  for (std::size_t j = 0; j < gains_.size(); ++j) u += gains_[j] * future[j];
  return u;
}

Eigen::Vector3d PreviewControl::advance(const Eigen::Vector3d& x, double u, double tau) {
  return {x[0] + x[1] * tau + x[2] * tau * tau / 2 + u * tau * tau * tau / 6,
          x[1] + x[2] * tau + u * tau * tau / 2, x[2] + u * tau};
}

}  // namespace rhr::lipm
