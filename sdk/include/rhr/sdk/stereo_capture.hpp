#pragma once
/// @file
/// Building a perception StereoFrame from a plant's head cameras, with the poses the robot
/// itself knows: its encoders through its kinematics (never the plant's ground truth).
/// Header-only: librhr_sdk itself never touches image memory, so a program that links the
/// SDK loads no OpenCV until it handles images (`rhr`'s start-up stays light).

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <stdexcept>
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

/// The model's joint vector from a plant's joint values: by name, joints the model does
/// not have are ignored and the model's joints the plant does not have stay 0.
inline Eigen::VectorXd model_joints(const RobotModel& model,
                                    const std::vector<std::string>& joint_names,
                                    const Eigen::VectorXd& values) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.dof()));
  const auto n = std::min(joint_names.size(), static_cast<std::size_t>(values.size()));
  for (std::size_t i = 0; i < n; ++i) {
    if (const auto j = model.joint_index(joint_names[i])) {
      q[static_cast<Eigen::Index>(*j)] = values[static_cast<Eigen::Index>(i)];
    }
  }
  return q;
}

/// Picks the stereo pair among `cameras` (a plant's cameras()): the first two whose frames
/// the model knows, ordered so that the right camera lies to the left camera's image right
/// (−y) at joint values `values` (index-aligned with `joint_names`). Fewer than two usable
/// cameras: std::invalid_argument naming what is missing.
inline StereoPair find_stereo_pair(const std::vector<CameraInfo>& cameras, const RobotModel& model,
                                   const std::vector<std::string>& joint_names,
                                   const Eigen::VectorXd& values) {
  std::vector<const CameraInfo*> usable;
  std::string unknown;
  for (const auto& c : cameras) {
    if (model.has_link(c.frame)) {
      usable.push_back(&c);
    } else {
      unknown += (unknown.empty() ? "" : ", ") + c.name + " (frame '" + c.frame + "')";
    }
  }
  if (usable.size() < 2) {
    throw std::invalid_argument(
        "stereo: a pair needs two cameras on frames of the robot model; the plant has " +
        std::to_string(cameras.size()) + " camera(s)" +
        (unknown.empty() ? std::string() : ", not in the model: " + unknown));
  }
  const Eigen::VectorXd q = model_joints(model, joint_names, values);
  const Eigen::Isometry3d a = model.link_pose(q, usable[0]->frame);
  const Eigen::Isometry3d b = model.link_pose(q, usable[1]->frame);
  // In the left camera's frame the right camera lies at negative y (image right).
  const bool a_is_left = (a.inverse() * b.translation()).y() < 0;
  StereoPair pair;
  pair.left = a_is_left ? *usable[0] : *usable[1];
  pair.right = a_is_left ? *usable[1] : *usable[0];
  return pair;
}

/// Renders both cameras of `pair` and fills a StereoFrame at the plant's time: the left
/// camera's pose in the base frame and the left→right extrinsics from the encoders through
/// `model`'s forward kinematics, and the ground plane through the sole contacts that touch
/// (a plane fitted through at least three non-collinear contact frames the model knows;
/// else unknown).
inline StereoFrame capture_stereo_frame(const Plant& plant, const RobotModel& model,
                                        const StereoPair& pair) {
  const SensorReadings readings = plant.sensors();
  const Eigen::VectorXd q = model_joints(model, plant.joint_names(), readings.encoders);
  StereoFrame f;
  f.time_s = plant.time_s();
  f.left = plant.render(pair.left.name);
  f.right = plant.render(pair.right.name);
  f.left_info = pair.left;
  f.right_info = pair.right;
  f.left_in_base = model.link_pose(q, pair.left.frame);
  f.right_in_left = f.left_in_base.inverse() * model.link_pose(q, pair.right.frame);

  // The ground through the touching sole corners: their centroid and the direction of
  // least spread, turned to face the base.
  std::vector<Eigen::Vector3d> points;
  for (const auto& c : readings.contacts) {
    if (c.in_contact && model.has_link(c.name)) {
      points.push_back(model.link_pose(q, c.name).translation());
    }
  }
  if (points.size() >= 3) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (const auto& p : points) scatter += (p - mean) * (p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
    // Non-collinear: the second spread is real, so the plane is defined.
    if (eig.info() == Eigen::Success && eig.eigenvalues()[1] > 1e-8) {
      Eigen::Vector3d up = eig.eigenvectors().col(0);
      if (up.dot(-mean) < 0) up = -up;
      f.ground.known = true;
      f.ground.up = up.normalized();
      f.ground.base_height_m = -f.ground.up.dot(mean);
    }
  }
  return f;
}

}  // namespace rhr::sdk
