#pragma once
// ZMP preview control of the cart-table model (Kajita et al. 2003), one horizontal axis.
//
// State x = (c, ċ, c̈) of the centre of mass, input the jerk u, sampled every T:
//   x_{k+1} = A x_k + B u_k,   p_k = C x_k = c_k − (z_c / g) c̈_k   (the ZMP).
// The cost Σ Q (p − p_ref)² + R u² over an infinite horizon gives
//   u_k = −K x_k + Σ_{j=1..N} f_j p_ref(k + j),
// with K and f_j from the discrete algebraic Riccati equation, solved here by iteration.

#include <Eigen/Core>
#include <vector>

namespace rhr::lipm {

class PreviewControl {
 public:
  /// `period_s` T, `com_height_m` z_c, `gravity` g (m/s²), `preview_s` N·T, weights Q, R.
  PreviewControl(double period_s, double com_height_m, double gravity, double preview_s,
                 double q_zmp = 1.0, double r_jerk = 1e-6);

  double period() const { return period_; }
  /// Number of future samples of the reference the controller wants.
  std::size_t horizon() const { return gains_.size(); }
  /// The jerk for state `x` and the reference p_ref(k+1) .. p_ref(k+N) in `future`.
  double jerk(const Eigen::Vector3d& x, const double* future) const;
  /// The state after `tau` s (0 ≤ tau ≤ T) of constant jerk `u` from `x`.
  static Eigen::Vector3d advance(const Eigen::Vector3d& x, double u, double tau);
  /// The ZMP of state `x`.
  double zmp(const Eigen::Vector3d& x) const { return x[0] - height_over_g_ * x[2]; }
  /// Share of the infinite preview's weight the horizon held, before the gains were scaled
  /// to track a constant reference exactly (1: the horizon is long enough).
  double captured() const { return captured_; }
  /// Riccati iterations the gains took to converge.
  int iterations() const { return iterations_; }

 private:
  double period_;
  double height_over_g_;
  Eigen::RowVector3d state_gain_;  // K
  std::vector<double> gains_;      // f_1 .. f_N
  int iterations_ = 0;
  double captured_ = 1;
};

}  // namespace rhr::lipm
