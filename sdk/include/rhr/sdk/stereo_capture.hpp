#pragma once
/// @file
/// Building a perception StereoFrame from a plant's head cameras, with the poses the robot
/// itself knows: its encoders through its kinematics (never the plant's ground truth).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/plant.hpp"

namespace rhr::sdk {

/// The head's two cameras, left first.
struct StereoPair {
  CameraInfo left, right;
};

/// Picks the stereo pair among `cameras` (a plant's cameras()): the first two whose frames
/// the model knows, ordered so that the right camera lies to the left camera's image right
/// (−y) at joint angles `q` (index-aligned with `joint_names`). Fewer than two usable
/// cameras: std::invalid_argument naming what is missing.
StereoPair find_stereo_pair(const std::vector<CameraInfo>& cameras, const RobotModel& model,
                            const std::vector<std::string>& joint_names, const Eigen::VectorXd& q);

/// The model's joint vector from a plant's joint values: by name, joints the plant does not
/// have stay 0.
Eigen::VectorXd model_joints(const RobotModel& model, const std::vector<std::string>& joint_names,
                             const Eigen::VectorXd& values);

/// Renders both cameras of `pair` and fills a StereoFrame at the plant's time: the left
/// camera's pose in the base frame and the left→right extrinsics from the encoders through
/// `model`'s forward kinematics, and the ground plane through the sole contacts that touch
/// (a plane fitted through at least three contact frames the model knows; else unknown).
StereoFrame capture_stereo_frame(const Plant& plant, const RobotModel& model,
                                 const StereoPair& pair);

}  // namespace rhr::sdk
