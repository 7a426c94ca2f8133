#pragma once
// Closed-loop inverse kinematics of one arm (seed §2.1.1.2; Siciliano et al. 2009, §3.7):
// damped least squares whose damping grows as the arm nears a singularity, the
// orientation error of unit quaternions (Chiaverini & Siciliano 1999), a push away from
// the joint limits in the task's null space, and the joints' velocity limits.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "rhr/sdk/kinematics.hpp"

namespace rhr::dls {

using Vector6d = Eigen::Matrix<double, 6, 1>;

struct ClikOptions {
  double max_damping = 0.04;           // λ at a singularity (m)
  double singular_threshold = 0.03;    // smallest singular value below which λ grows (m)
  double orientation_weight_m = 0.1;   // metres one radian of orientation error counts as
  double limit_margin_rad = 0.15;      // the push away from a limit starts this near it
  double limit_gain_per_s = 2.0;       // its strength
  double max_joint_speed_rad_s = 2.0;  // every arm joint's speed cap
};

// The orientation error that turns `current` into `desired`, both unit quaternions, as
// the vector part of desired · current⁻¹ (sign chosen for the shorter way), times 2 so
// that small errors are in radians.
Eigen::Vector3d orientation_error(const Eigen::Quaterniond& desired,
                                  const Eigen::Quaterniond& current);

// What one solve did.
struct ClikStep {
  Eigen::VectorXd qdot;        // arm joints, rad/s
  double damping = 0;          // λ used
  double min_singular = 0;     // smallest singular value of the weighted task Jacobian
  bool speed_limited = false;  // qdot was scaled down to the velocity limits
};

class ArmClik {
 public:
  // `joints`: indices into model.joint_names() of the arm's joints, shoulder first; `tip`
  // the hand's frame.
  ArmClik(const sdk::RobotModel& model, std::vector<std::size_t> joints, std::string tip,
          ClikOptions options);

  const std::vector<std::size_t>& joints() const { return joints_; }
  const std::string& tip() const { return tip_; }
  std::size_t size() const { return joints_.size(); }
  const ClikOptions& options() const { return options_; }

  // The tip's pose in the base frame for the model's joint vector `q`.
  Eigen::Isometry3d tip_pose(const Eigen::VectorXd& q) const;
  // Arm joint velocities that give the tip the base-frame twist [v; ω] (ω ignored when
  // `position_only`), at the model's joint vector `q`.
  // `avoid_limits`: add the push away from the joint limits (per second; off for the
  // iterations of inverse()).
  ClikStep solve(const Eigen::VectorXd& q, const Vector6d& twist, bool position_only,
                 bool avoid_limits = true) const;
  // The twist that closes the error from `current` to `desired` in one second times gain.
  static Vector6d error_twist(const Eigen::Isometry3d& desired, const Eigen::Isometry3d& current,
                              double gain);
  // Offline inverse kinematics from `q` towards `target` (base frame): iterates the CLIK
  // with the joints kept in their limits. Returns the model joint vector reached.
  Eigen::VectorXd inverse(Eigen::VectorXd q, const Eigen::Isometry3d& target, bool position_only,
                          int iterations = 300) const;
  // `q` with the arm joints clamped into their limits.
  void clamp(Eigen::VectorXd& q) const;
  // The arm joint nearest its limit, and how near (rad); -1 when none within `within`.
  int at_limit(const Eigen::VectorXd& q, double within) const;

 private:
  Eigen::VectorXd descend(Eigen::VectorXd q, const Eigen::Isometry3d& target, bool position_only,
                          int iterations) const;

  const sdk::RobotModel* model_;
  std::vector<std::size_t> joints_;
  std::string tip_;
  ClikOptions options_;
  std::vector<sdk::JointLimits> limits_;
};

}  // namespace rhr::dls
