#pragma once
/// @file
/// Locomotion: walk / turn / sidestep / go-to requests -> leg joint commands.
///
/// Interface 2.0 (1.x plugins are refused by the loader): update() is given the sensors
/// and the time step, requests carry the gait (step length and period) and the go-to
/// heading, state() reads back what the walker is doing, and failure() says why a
/// request failed.

#include <optional>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/types.hpp"

namespace rhr::sdk {

/// What the robot is asked to do with its legs (RCP MOVE WALKING / TURNING, GOTO, STOP).
struct LocomotionRequest {
  enum Type { Walk, Turn, GoTo, Sidestep, Stop } type = Stop;
  /// Walk: > 0 forward, < 0 backward. Sidestep: > 0 to the left, < 0 to the right.
  int steps = 0;
  /// Walk, Sidestep: length of one step, m (> 0); unset: the component's own.
  std::optional<double> step_length_m;
  /// Any moving request: duration of one step, s (> 0); unset: the component's own.
  std::optional<double> step_period_s;
  double angle_rad = 0;  ///< Turn: > 0 left (counter-clockwise)
  double x = 0, y = 0;   ///< GoTo: target in the odometry frame, m
  /// GoTo: heading at the target, rad in the odometry frame; unset: any heading.
  std::optional<double> heading_rad;

  /// A Stop request.
  static LocomotionRequest stop() { return LocomotionRequest{}; }
};

/// Which feet carry the robot.
enum class GaitPhase {
  Standing,       ///< both feet down, nothing planned
  DoubleSupport,  ///< both feet down between steps
  LeftSupport,    ///< on the left foot, the right one swinging
  RightSupport,   ///< on the right foot, the left one swinging
};

const char* to_string(GaitPhase phase);

/// One planned foot placement, in the odometry frame.
struct Footstep {
  enum Side { Left, Right } side = Left;
  double x = 0, y = 0;  ///< centre of the sole on the ground, m
  double theta = 0;     ///< heading of the foot, rad
  double land_s = 0;    ///< when the foot is planned to be down (the walker's clock), s
};

/// What the walker is doing, for consoles, tests and reports. Positions are in the
/// odometry frame (x, y on the ground, z up from the ground).
struct LocomotionState {
  GaitPhase phase = GaitPhase::Standing;
  /// Steps not yet completed, the one in progress first.
  std::vector<Footstep> footsteps;
  Eigen::Vector2d zmp_planned = Eigen::Vector2d::Zero();  ///< m
  /// From the sole contacts; unset without contact sensing or with no foot down.
  std::optional<Eigen::Vector2d> zmp_measured;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  ///< planned centre of mass, m
  /// Divergent component of motion, when the walker uses one, m.
  std::optional<Eigen::Vector2d> dcm;
};

/// Why a request failed (status() Failed).
struct LocomotionFailure {
  enum Reason {
    None,         ///< nothing failed
    Fell,         ///< the robot fell or is falling; nothing moves until it is set upright
    Unreachable,  ///< the target cannot be reached (out of range, inside a keep-out area)
    Blocked,      ///< no path reaches the target
    Fault,        ///< the plant or the model does not allow walking (e.g. legs not found)
  } reason = None;
  std::string detail;  ///< human-readable, names what was measured or asked
};

const char* to_string(LocomotionFailure::Reason reason);

/// Contract (checked by the locomotion contract suite):
/// - a request moves status() to Running and eventually Completed; Stop moves it to
///   Stopped, and a stopped walker ends in DoubleSupport or Standing, never mid-swing;
/// - a malformed request (Walk or Sidestep of 0 steps, a non-positive step length or
///   period, non-finite values) throws std::invalid_argument and changes nothing;
/// - update() only commands controlled_joints(), never with a non-finite value; a
///   negative or non-finite dt_s throws std::invalid_argument;
/// - while Running the walker reports its planned footsteps and a phase;
/// - failure() has reason None unless status() is Failed.
class Locomotion : public Component {
 public:
  static constexpr Kind kind = Kind::Locomotion;
  static constexpr Version interface_version{2, 0};
  static constexpr const char* interface_name = "rhr.locomotion";
  ~Locomotion() override;

  /// Joint names the component commands (a subset of the plant's).
  virtual std::vector<std::string> controlled_joints() const = 0;
  virtual void request(const LocomotionRequest& request) = 0;
  /// Next joint command, given the joints, what the robot senses, the time since the
  /// previous update (s) and the plant's joint names (index-aligned with `state`).
  virtual JointCommand update(const JointState& state, const SensorReadings& sensors, double dt_s,
                              const std::vector<std::string>& joint_names) = 0;
  virtual MotionStatus status() const = 0;
  /// Dead-reckoned pose, starting at (0, 0, 0) facing +x, with its confidence.
  virtual Pose2D odometry() const = 0;
  /// What the walker is doing now.
  virtual LocomotionState state() const = 0;
  /// Why the last request failed; reason None unless status() is Failed.
  virtual LocomotionFailure failure() const = 0;
};

}  // namespace rhr::sdk
