#pragma once
/// @file
/// Robot kinematics from a URDF description: joints, limits, forward kinematics and
/// frame Jacobians, for every robot-side plugin.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rhr/sdk/plant.hpp"

namespace rhr::sdk {

/// Robot descriptions above this size are refused unread (16 MiB); their elements nest
/// at most kMaxInputDepth levels (input_limits.hpp).
inline constexpr std::size_t kMaxUrdfBytes = std::size_t{16} << 20;

/// A URDF that cannot be read or that rhr cannot use; the message names the source.
class KinematicsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// 6 × n geometric Jacobian: rows 0–2 linear velocity, rows 3–5 angular velocity, both
/// in the root frame.
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// The kinematic tree of a fixed-base robot (the URDF's root link is the base).
///
/// Movable joints (revolute, continuous, prismatic) are numbered in depth-first order
/// from the root, siblings by joint name; that order never depends on anything but the
/// description. Fixed joints merge frames (cameras, sole corners, tool tips). Floating
/// and planar joints are refused. A value type: copies are independent.
class RobotModel {
 public:
  /// Reads a URDF file. KinematicsError names the file and what is wrong.
  static RobotModel from_urdf_file(const std::filesystem::path& path);
  /// Parses URDF XML; `source` names it in errors.
  static RobotModel from_urdf_string(const std::string& xml, const std::string& source = "<urdf>");

  const std::string& name() const { return name_; }
  const std::string& root_link() const { return links_.front().name; }
  /// Number of movable joints.
  std::size_t dof() const { return joint_names_.size(); }
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  const std::vector<JointLimits>& joint_limits() const { return limits_; }
  std::vector<std::string> link_names() const;
  bool has_link(const std::string& link) const { return link_index(link).has_value(); }
  std::optional<std::size_t> joint_index(const std::string& joint) const;
  std::optional<std::size_t> link_index(const std::string& link) const;

  /// Pose of every link in the root frame, indexed like link_names().
  std::vector<Eigen::Isometry3d> forward_kinematics(const Eigen::VectorXd& q) const;
  /// Pose of one link in the root frame. Unknown link: std::out_of_range.
  Eigen::Isometry3d link_pose(const Eigen::VectorXd& q, const std::string& link) const;
  /// Jacobian of a point fixed in `link` (given in the link frame) over all joints;
  /// columns of joints off the root→link chain are zero.
  Jacobian jacobian(const Eigen::VectorXd& q, const std::string& link,
                    const Eigen::Vector3d& point = Eigen::Vector3d::Zero()) const;
  /// Movable joints on the path from the root to `link`, root first.
  std::vector<std::size_t> chain(const std::string& link) const;

  /// q with every joint clamped into its limits.
  Eigen::VectorXd clamp(const Eigen::VectorXd& q) const;
  /// True when every joint is within its limits, widened by `tolerance` rad.
  bool within_limits(const Eigen::VectorXd& q, double tolerance = 0) const;

  /// Sum of the links' masses, kg.
  double total_mass() const;
  /// Centre of mass in the root frame.
  Eigen::Vector3d center_of_mass(const Eigen::VectorXd& q) const;

 private:
  struct Link {
    std::string name;
    int parent = -1;  // link index; -1 for the root
    int joint = -1;   // movable joint index, -1 when fixed to the parent
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // parent -> joint frame
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    bool prismatic = false;
    double mass = 0;
    Eigen::Vector3d com = Eigen::Vector3d::Zero();  // in the link frame
  };
  void check_size(const Eigen::VectorXd& q) const;
  std::size_t require_link(const std::string& link) const;

  std::string name_;
  std::vector<Link> links_;  // topological order: a parent before its children
  std::vector<std::string> joint_names_;
  std::vector<JointLimits> limits_;
  std::vector<int> joint_link_;  // movable joint -> the link it moves
};

}  // namespace rhr::sdk
