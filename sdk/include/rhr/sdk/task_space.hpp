#pragma once
/// @file
/// From joint-space demonstrations to the task-space states a skill is learned in (seed
/// §4.2.3): the end-effector's position x ∈ R³ and orientation in the target's frame, so
/// that the attractor is the origin; and back, from a learned state to a hand pose.
///
/// Orientation as the seed writes it, an axis s and an angle φ, has two traps: at φ = 0
/// the axis is undefined, and (s, φ), (−s, −φ) and (−s, 2π − φ) are the same rotation,
/// so a motion through φ = π (or through the identity) makes a naive conversion jump. Here
/// every sample takes, among those equivalent forms, the one nearest the previous sample,
/// and at φ ≈ 0 the previous axis is kept. The angle therefore leaves [0, 2π] when a
/// motion needs it to stay continuous. RotationVector (r = φ s, 3 numbers) is smooth
/// through the identity and is the better choice for skills that end at it.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/skill.hpp"

namespace rhr::sdk {

/// An axis-angle orientation.
struct AxisAngle {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit
  double angle = 0;                                 ///< rad
};

/// `rotation` as axis-angle, continuous with `previous` (see the file comment). With no
/// previous sample, the angle is in [0, π] and the axis is +z for the identity.
AxisAngle continuous_axis_angle(const Eigen::Matrix3d& rotation,
                                const AxisAngle* previous = nullptr);

/// How orientation enters the state.
enum class OrientationCoordinates {
  AxisAngle,       ///< sx, sy, sz, phi (the seed's choice)
  RotationVector,  ///< rx, ry, rz = phi * s
};

/// Which parts of the hand pose a task-space state holds.
enum class TaskSpaceParts {
  Position,     ///< x, y, z
  Orientation,  ///< the orientation coordinates only
  Both,         ///< position then orientation: the seed's coupled state [x, s, phi]
};

/// State names for the chosen parts and coordinates, in state order.
std::vector<std::string> task_space_names(TaskSpaceParts parts, OrientationCoordinates coords);

/// Joint angles recorded over time (one column per sample), e.g. encoders at 1 kHz.
struct JointTrajectory {
  int id = 0;
  Eigen::VectorXd time_s;  ///< N, increasing
  Eigen::MatrixXd q;       ///< dof × N
};

/// Records a plant's encoders: call sample() at each control tick.
class JointRecorder {
 public:
  explicit JointRecorder(int id = 0) { trajectory_.id = id; }
  void sample(const Plant& plant);
  const JointTrajectory& trajectory() const { return trajectory_; }
  std::size_t size() const { return static_cast<std::size_t>(trajectory_.time_s.size()); }

 private:
  JointTrajectory trajectory_;
  std::vector<double> times_;
  std::vector<Eigen::VectorXd> samples_;
};

/// Maps joint trajectories to task-space demonstrations of `link` expressed in the frame
/// `target` (the target's pose in the robot's base frame), via forward kinematics.
/// Velocities are left empty (the learner estimates them). Throws std::invalid_argument
/// for trajectories of the wrong size and std::out_of_range for an unknown link.
DemonstrationSet to_task_space(const RobotModel& model, const std::string& link,
                               const std::vector<JointTrajectory>& trajectories,
                               const Eigen::Isometry3d& target, TaskSpaceParts parts,
                               OrientationCoordinates coords);

/// The hand pose in the base frame for a task-space state (inverse of to_task_space for
/// Both; parts that the state lacks are taken from `rest`).
Eigen::Isometry3d task_space_pose(const Eigen::VectorXd& state, const Eigen::Isometry3d& target,
                                  TaskSpaceParts parts, OrientationCoordinates coords,
                                  const Eigen::Isometry3d& rest = Eigen::Isometry3d::Identity());

/// The seed's decoupled controller: a position policy and an orientation policy run side
/// by side on the concatenated state [position; orientation].
class DecoupledPolicy : public Policy {
 public:
  DecoupledPolicy(std::shared_ptr<const Policy> position,
                  std::shared_ptr<const Policy> orientation);
  std::size_t dimension() const override;
  Eigen::VectorXd velocity(const Eigen::VectorXd& x) const override;

 private:
  std::shared_ptr<const Policy> position_, orientation_;
};

}  // namespace rhr::sdk
