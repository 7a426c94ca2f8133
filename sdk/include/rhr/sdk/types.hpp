#pragma once
/// @file
/// Value types shared by several interfaces.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace rhr::sdk {

/// π, for every angle the SDK and its users convert.
inline constexpr double kPi = 3.14159265358979323846;

/// A force and torque applied at a point of a link, expressed in the world frame.
struct Wrench {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   ///< N
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  ///< N·m, about `point`
};

/// A planar pose with the estimate's confidence in [0, 1] (RCP's POSITION x y confidence).
struct Pose2D {
  double x = 0;      ///< m
  double y = 0;      ///< m
  double theta = 0;  ///< rad, counter-clockwise from +x
  double confidence = 0;
};

/// Progress of a long action (walking, reaching, reproducing a skill).
enum class MotionStatus {
  Idle,       ///< nothing requested yet
  Running,    ///< working on the current request
  Completed,  ///< reached what was asked
  Stopped,    ///< pre-empted by a stop request
  Failed,     ///< cannot complete; see the component's log
};

const char* to_string(MotionStatus status);

/// A pinhole camera: image size, intrinsics and the robot frame it is mounted on. The
/// optical axis is the frame's +x, image right is -y, image down is -z. A plant lists its
/// cameras (Plant::cameras); perception reads them from a StereoFrame.
struct CameraInfo {
  std::string name;
  std::string frame;
  int width = 320;
  int height = 240;
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< px
};

}  // namespace rhr::sdk
