#pragma once
// Velocities from sampled positions, robust to noise and to uneven sampling.

#include <Eigen/Core>

namespace rhr::learn {

/// Derivative of each row of `positions` (D × N) at each sample time (N, increasing), by a
/// local quadratic least-squares fit over up to `half_window` samples on each side (a
/// Savitzky-Golay filter that works on uneven time steps). The last sample's velocity is
/// set to zero: a demonstration ends at rest on its target.
Eigen::MatrixXd estimate_velocity(const Eigen::MatrixXd& positions, const Eigen::VectorXd& time_s,
                                  int half_window = 3);

}  // namespace rhr::learn
