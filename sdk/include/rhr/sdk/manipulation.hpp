#pragma once
/// @file
/// Manipulation: reach, grasp, release, and reproduce a skill policy with an arm.
///
/// Interface 2.0 (1.x plugins are refused by the loader): update() is given the sensors
/// (the grip) and the time step; requests name the frame their pose is in (the base, or
/// a detected object's, which update_frame() moves while the motion runs), Reach has a
/// position-only option, a tolerance and a duration, Grasp names the object and the grasp
/// pose, Reproduce takes a coupled or a decoupled policy and a speed scale; the arm is
/// queried for the hand's pose, for whether a pose is reachable and for what it holds;
/// failure() says why a request failed.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/task_space.hpp"
#include "rhr/sdk/types.hpp"

namespace rhr::sdk {

/// The name of the robot's base frame in requests (the robot description's root link).
inline constexpr const char* kBaseFrame = "base";

/// What an arm is asked to do (RCP GRAB, DROP, the reproduction of USE, STOP).
struct ManipulationRequest {
  enum Type { Reach, Grasp, Release, Reproduce, Stop } type = Stop;
  std::string arm = "right";  ///< "right" or "left"
  /// The frame `target` (and a Reproduce policy's state) is expressed in: kBaseFrame, or a
  /// detected object's id.
  std::string frame = kBaseFrame;
  /// That frame's pose in the base frame when the request is made (identity for the base
  /// itself); update_frame() gives its later estimates.
  Eigen::Isometry3d frame_pose = Eigen::Isometry3d::Identity();
  /// Reach: the hand's target pose in `frame`. Grasp: the grasp pose, i.e. where the hand
  /// closes, in the object's frame (from the object's shape and size). Release: where the
  /// held object is put down (the hand's pose in `frame`); ignored with `release_in_place`.
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  /// Reach, Grasp, Release: the hand's orientation is free; only the position counts.
  bool position_only = false;
  /// Reach, Grasp, Release, Reproduce: how close counts as arrived, m and rad (> 0).
  double tolerance_m = 0.005;
  double tolerance_rad = 0.05;
  /// Reach, Grasp, Release: how long the hand's motion to the pose should take, s (> 0);
  /// unset: the component's own pace.
  std::optional<double> duration_s;
  /// Grasp: the object's id (the frame, too, unless the grasp pose is given in another).
  std::string object;
  /// Release: open the hand where it is instead of carrying the object to `target`.
  bool release_in_place = true;
  /// Reproduce: the policy. Coupled (no `orientation_policy`): its state is the hand's
  /// position in `frame` (3-D) or position then orientation in `orientation` coordinates
  /// (7-D axis-angle, 6-D rotation vector; seed §4.2.3). Decoupled: the position policy,
  /// 3-D.
  std::shared_ptr<const Policy> policy;
  /// Reproduce, decoupled (seed §4.3): the orientation policy, 4-D axis-angle or 3-D
  /// rotation vector, run beside `policy` on the same measured pose.
  std::shared_ptr<const Policy> orientation_policy;
  OrientationCoordinates orientation = OrientationCoordinates::AxisAngle;
  /// Reproduce: the policy's attractor in its state's coordinates (the skill model's
  /// target; for a decoupled reproduction position then orientation), where the motion
  /// ends within the tolerances; empty: where the policy's velocity vanishes (below
  /// tolerance_m per second and tolerance_rad per second).
  Eigen::VectorXd attractor;
  /// Reproduce: the policy's velocity is multiplied by this (> 0, at most 10).
  double speed_scale = 1.0;
  /// Reproduce: a motion not within tolerance of the attractor by then fails, s (> 0).
  double timeout_s = 60;

  /// A Stop request.
  static ManipulationRequest stop() { return ManipulationRequest{}; }
};

/// Why a request failed (status() Failed).
struct ManipulationFailure {
  enum Reason {
    None,         ///< nothing failed
    Unreachable,  ///< the pose is out of the arm's reach (or inside the body)
    GraspMissed,  ///< the hand closed and the grip sensor felt nothing
    ObjectLost,   ///< the grip sensor stopped feeling the held object
    JointLimit,   ///< the motion needs a joint beyond its limit
    Timeout,      ///< not arrived within the request's time
    Fault,        ///< the plant, the model or the policy does not allow it
  } reason = None;
  std::string detail;  ///< human-readable: names the pose, the joint or what was measured
};

const char* to_string(ManipulationFailure::Reason reason);

/// How close the hand can get to a pose (Manipulation::reachable).
struct Reachability {
  bool reachable = false;  ///< within the request's default tolerances
  double position_error_m = 0;
  double orientation_error_rad = 0;  ///< 0 for a position-only query
  /// The nearest hand pose the arm reaches, base frame.
  Eigen::Isometry3d closest = Eigen::Isometry3d::Identity();
};

/// Contract (checked by the manipulation contract suite):
/// - requests run to Completed, Stopped (by a Stop request) or Failed, with failure()
///   saying why (an unreachable target: Unreachable);
/// - a malformed request throws std::invalid_argument and changes nothing: an unknown or
///   empty arm, a non-finite pose, frame pose, tolerance, duration or speed scale, a
///   Reproduce without a policy or with one of the wrong dimension, a Grasp without an
///   object, a Release with nothing held;
/// - update() only commands controlled_joints(), never with a non-finite value; a negative
///   or non-finite dt_s throws std::invalid_argument; after a Stop the next update holds
///   the arm where it is;
/// - update_frame() of the running request's frame moves its target (a frame the request
///   does not use is ignored; a non-finite pose throws std::invalid_argument);
/// - hand_pose() and holding() answer for both arms from the last update;
/// - failure() has reason None unless status() is Failed.
class Manipulation : public Component {
 public:
  static constexpr Kind kind = Kind::Manipulation;
  static constexpr Version interface_version{2, 0};
  static constexpr const char* interface_name = "rhr.manipulation";
  ~Manipulation() override;

  /// Joint names the component commands (a subset of the plant's).
  virtual std::vector<std::string> controlled_joints() const = 0;
  virtual void request(const ManipulationRequest& request) = 0;
  /// A new estimate of a frame's pose in the base frame (e.g. the target object seen
  /// again); the running request follows it.
  virtual void update_frame(const std::string& frame, const Eigen::Isometry3d& pose_in_base) = 0;
  /// Next joint command, given the joints, what the robot senses (the grip), the time since
  /// the previous update (s) and the plant's joint names (index-aligned with `state`).
  virtual JointCommand update(const JointState& state, const SensorReadings& sensors, double dt_s,
                              const std::vector<std::string>& joint_names) = 0;
  virtual MotionStatus status() const = 0;
  /// Why the last request failed; reason None unless status() is Failed.
  virtual ManipulationFailure failure() const = 0;

  /// The hand's pose in the base frame from the last update's encoders. Unknown arm:
  /// std::invalid_argument.
  virtual Eigen::Isometry3d hand_pose(const std::string& arm) const = 0;
  /// How near the arm's hand gets to `pose_in_base` from where it is now. Unknown arm or a
  /// non-finite pose: std::invalid_argument.
  virtual Reachability reachable(const std::string& arm, const Eigen::Isometry3d& pose_in_base,
                                 bool position_only) const = 0;
  /// True when that hand's grip sensor feels an object. Unknown arm: std::invalid_argument.
  virtual bool holding(const std::string& arm) const = 0;
};

}  // namespace rhr::sdk
