#pragma once
/// @file
/// Manipulation: reach, grasp, release, and reproduce a skill policy with an arm.

#include <memory>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/types.hpp"

namespace rhr::sdk {

/// What an arm is asked to do.
struct ManipulationRequest {
  enum Type { Reach, Grasp, Release, Reproduce, Stop } type = Stop;
  std::string arm = "right";  ///< "right" or "left"
  /// Reach: the hand's target pose in the robot's base frame. Reproduce: the target
  /// frame in which `policy` is expressed.
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  std::shared_ptr<const Policy> policy;  ///< Reproduce only
};

/// Contract (checked by the manipulation contract suite): requests run to Completed,
/// Stopped (by a Stop request) or Failed (e.g. an unreachable target); a Reproduce without
/// a policy, or an unknown arm, throws std::invalid_argument; update() only commands
/// controlled_joints(). A Reproduce policy's state is the hand position in the target
/// frame (3-D) or position and axis-angle orientation (7-D, seed §4.2.3).
class Manipulation : public Component {
 public:
  static constexpr Kind kind = Kind::Manipulation;
  static constexpr Version interface_version{1, 0};
  static constexpr const char* interface_name = "rhr.manipulation";
  ~Manipulation() override;

  virtual std::vector<std::string> controlled_joints() const = 0;
  virtual void request(const ManipulationRequest& request) = 0;
  virtual JointCommand update(const JointState& state,
                              const std::vector<std::string>& joint_names) = 0;
  virtual MotionStatus status() const = 0;
};

}  // namespace rhr::sdk
