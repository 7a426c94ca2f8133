#pragma once
/// @file
/// Locomotion: walk / turn / go-to requests -> leg joint commands.

#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/types.hpp"

namespace rhr::sdk {

/// What the robot is asked to do with its legs (RCP MOVE WALKING / TURNING, GOTO, STOP).
struct LocomotionRequest {
  enum Type { Walk, Turn, GoTo, Stop } type = Stop;
  int steps = 0;         ///< Walk: > 0 forward, < 0 backward
  double angle_rad = 0;  ///< Turn: > 0 left (counter-clockwise)
  double x = 0, y = 0;   ///< GoTo: target in the odometry frame, m
};

/// Contract (checked by the locomotion contract suite): a request moves status() to
/// Running and eventually Completed; Stop moves it to Stopped; a malformed request
/// (Walk with 0 steps, non-finite values) throws std::invalid_argument; update() only
/// commands controlled_joints().
class Locomotion : public Component {
 public:
  static constexpr Kind kind = Kind::Locomotion;
  static constexpr Version interface_version{1, 0};
  static constexpr const char* interface_name = "rhr.locomotion";
  ~Locomotion() override;

  /// Joint names the component commands (a subset of the plant's).
  virtual std::vector<std::string> controlled_joints() const = 0;
  virtual void request(const LocomotionRequest& request) = 0;
  /// Next joint command, given the current state and the plant's joint names.
  virtual JointCommand update(const JointState& state,
                              const std::vector<std::string>& joint_names) = 0;
  virtual MotionStatus status() const = 0;
  /// Dead-reckoned pose, starting at (0, 0, 0) facing +x, with its confidence.
  virtual Pose2D odometry() const = 0;
};

}  // namespace rhr::sdk
