#pragma once
/// @file
/// The plant: the physical world of one robot (its body, its sensors and the scene).

#include <cstdint>
#include <map>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"
#include "rhr/sdk/types.hpp"

namespace rhr::sdk {

/// How a joint is driven. A plant that lacks a mode refuses it (see Plant::command).
enum class JointMode : std::uint8_t {
  Position,  ///< value: target angle (rad)
  Velocity,  ///< value: target angular velocity (rad/s)
  Torque,    ///< value: torque (N·m)
  Passive,   ///< no actuation, joint friction only (kinaesthetic teaching); value unused
};

const char* to_string(JointMode mode);

/// The limits of one joint, as the robot description gives them.
struct JointLimits {
  double lower = 0;     ///< rad
  double upper = 0;     ///< rad
  double velocity = 0;  ///< rad/s, > 0
  double effort = 0;    ///< N·m, > 0
};

/// Joint state, index-aligned with Plant::joint_names().
struct JointState {
  double time_s = 0;
  Eigen::VectorXd position;  ///< rad
  Eigen::VectorXd velocity;  ///< rad/s
  Eigen::VectorXd effort;    ///< N·m applied by the actuators
};

/// A command for some joints; joints it does not name keep their previous command.
struct JointCommand {
  std::vector<std::size_t> joints;  ///< indices into Plant::joint_names()
  std::vector<JointMode> modes;     ///< one per entry of `joints`
  Eigen::VectorXd values;           ///< one per entry of `joints`

  /// Adds one joint's command.
  JointCommand& add(std::size_t joint, JointMode mode, double value);
  /// Position targets for every joint, in order.
  static JointCommand positions(const Eigen::VectorXd& q);
  /// Velocity targets for every joint, in order.
  static JointCommand velocities(const Eigen::VectorXd& qd);
  std::size_t size() const { return joints.size(); }
};

/// What a plant did with a command.
struct CommandReport {
  /// Indices of joints whose value was clamped to the limits (position to
  /// [lower, upper], velocity to ±velocity, torque to ±effort).
  std::vector<std::size_t> clamped;
};

/// The inertial sensor.
struct ImuReading {
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  ///< rad/s, sensor frame
  /// m/s², sensor frame, including gravity (a robot at rest reads +g upwards).
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();
};

/// A contact switch, e.g. one corner of a sole.
struct ContactReading {
  std::string name;
  bool in_contact = false;
  double normal_force_n = 0;
};

/// A grip sensor, e.g. the thumb of a hand.
struct GripReading {
  std::string name;
  bool holding = false;
  double force_n = 0;
};

/// Everything the robot itself can sense, apart from images. Never ground truth.
struct SensorReadings {
  double time_s = 0;
  Eigen::VectorXd encoders;  ///< rad, index-aligned with joint_names()
  std::optional<ImuReading> imu;
  std::vector<ContactReading> contacts;
  std::vector<GripReading> grips;
};

/// An external wrench applied to a link for some time (a guiding hand, a push).
struct ExternalWrench {
  std::string link;
  Wrench wrench;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< application point in the link frame
  double duration_s = 0;                            ///< 0: for the next step only
};

/// Poses the simulator knows but the robot does not: for evaluation and tests only.
struct GroundTruth {
  double time_s = 0;
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();  ///< root link in the world
  std::map<std::string, Eigen::Isometry3d> objects;        ///< scene objects by id
};

/// Thrown when a plant is asked for something it does not support (see capabilities()).
class Unsupported : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The physical world of one robot.
///
/// Contract (checked by the plant contract suite):
/// - joint names are unique, non-empty and never change after configure;
/// - step(dt) advances time_s() by exactly dt; dt < 0 or not finite throws
///   std::invalid_argument and changes nothing;
/// - command() clamps values outside the limits and reports the clamped joints; a joint
///   index out of range throws std::out_of_range, a non-finite value or lists of unequal
///   lengths std::invalid_argument, a mode the plant lacks Unsupported -- and nothing of
///   that command is applied;
/// - sensors().imu is set when capabilities() has kImu;
/// - the default tick steps the plant by the tick's dt.
class Plant : public Component {
 public:
  static constexpr Kind kind = Kind::Plant;
  static constexpr Version interface_version{1, 0};
  static constexpr const char* interface_name = "rhr.plant";
  ~Plant() override;

  /// Capabilities a plant may have beyond the kinematic minimum.
  enum Capability : std::uint32_t {
    kDynamics = 1u << 0,     ///< forces, gravity and contact are simulated
    kTorqueMode = 1u << 1,   ///< JointMode::Torque
    kPassiveMode = 1u << 2,  ///< JointMode::Passive
    kExternalWrench = 1u << 3,
    kCameras = 1u << 4,
    kSceneObjects = 1u << 5,  ///< GroundTruth::objects is filled
    kImu = 1u << 6,
    kContacts = 1u << 7,
  };

  /// Bitwise OR of Capability values.
  virtual std::uint32_t capabilities() const = 0;
  /// The robot description (URDF XML) the plant simulates, for kinematics in peers.
  virtual std::string robot_description() const = 0;

  virtual const std::vector<std::string>& joint_names() const = 0;
  virtual std::vector<JointLimits> joint_limits() const = 0;
  virtual JointState joint_state() const = 0;
  virtual CommandReport command(const JointCommand& command) = 0;

  virtual void step(double dt_s) = 0;
  virtual double time_s() const = 0;

  virtual SensorReadings sensors() const = 0;
  virtual std::vector<CameraInfo> cameras() const { return {}; }
  /// Renders one camera's image (CV_8UC3, BGR). Unknown camera: std::out_of_range.
  virtual cv::Mat render(const std::string& camera) const;
  /// Applies a wrench; plants without kExternalWrench throw Unsupported.
  virtual void apply_wrench(const ExternalWrench& wrench);

  /// Ground truth for evaluation; never use it to control the robot.
  virtual GroundTruth ground_truth() const = 0;
  /// World pose of a link (ground truth). Unknown link: std::out_of_range.
  virtual Eigen::Isometry3d ground_truth_link_pose(const std::string& link) const = 0;

  /// Index of a joint by name. Unknown name: std::out_of_range naming it.
  std::size_t joint_index(const std::string& name) const;

  void tick(const TickContext& tick) override { step(tick.dt_s); }
  double default_rate_hz() const override { return 1000; }
};

}  // namespace rhr::sdk
