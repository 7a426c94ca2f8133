#pragma once
// One robot and its scene in Simbody, stepped by rhr's own semi-implicit integrator.
//
// Simbody supplies the multibody model: mass matrix, bias forces, station Jacobians and
// kinematics. The stepping is ours: the joint servos, the joint stops and the penalty
// contacts are linearised into one implicit velocity update per step,
//   (M + h C + h^2 K) du = h (f - h K u),
// so stiff servos and stiff contacts stay stable at millisecond steps (see README). Contact
// candidates come from a broad phase (aabb_tree.hpp), and the update is solved per island
// of coupled bodies, so a step's cost grows about linearly with the scene's objects.

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rhr/sdk/plant.hpp"
#include "scene.hpp"

namespace rhr::plugins::simbody {

/// A robot description that cannot be simulated; the message names the file and part.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct WorldOptions {
  double contact_stiffness = 1e5;        ///< N/m per robot contact point
  double contact_damping = 300;          ///< N·s/m per robot contact point, tangential
  double contact_dissipation = 20;       ///< s/m, Hunt-Crossley normal dissipation
  double object_stiffness_per_kg = 4e4;  ///< N/m per object point, per kg of the object
  double object_damping_per_kg = 200;    ///< N·s/m per object point, per kg of the object
  double robot_friction = 0.8;
  double servo_saturation_rad = 0.01;       ///< position error at which a servo reaches its effort
  double servo_damping_s = 0.03;            ///< Kd = Kp · this
  double speed_scale = 1.0;                 ///< fraction of the velocity limit a servo moves at
  double passive_viscous = 0.005;           ///< N·m·s/rad in passive mode
  double passive_coulomb = 0.002;           ///< N·m in passive mode
  double grasp_close_rad = 0.2;             ///< gripper angle below which a hand grasps
  double grasp_open_rad = 0.35;             ///< gripper angle above which it releases
  double grasp_margin_m = 0.012;            ///< how far outside an object a grasp point may be
  std::vector<std::string> contact_frames;  ///< named contact switches (sole corners)
  /// Hands: grasp frame, gripper joint, grip sensor frame, aligned.
  std::vector<std::string> grasp_frames, gripper_joints, grip_frames;
  std::vector<std::string> camera_frames;
  /// Reference modes, for tests and benchmarks: test every contact point against every
  /// solid instead of the broad phase's candidates (the same contacts, found slowly), and
  /// solve the whole implicit system as one dense block instead of island by island (the
  /// same step to rounding).
  bool exhaustive_contacts = false;
  bool single_island = false;
  /// Rest (a quiescent plant): once every mobility has moved slower than `rest_speed`
  /// (rad/s or m/s) and changed its speed by less than `rest_speed` · h per step for
  /// `rest_after_s` of steps in a row, with no wrench acting, every position servo's set
  /// point at its target and no hand closing, a step only advances the time: the state,
  /// the contact forces and the sensors stay as they are. Any command that changes a
  /// joint's mode or target, and any wrench, wakes it at once. 0: never rest.
  double rest_speed = 1e-5;
  double rest_after_s = 0.2;
};

class World {
 public:
  /// Builds the world. `q0` is the initial joint vector in joint_names() order (clamped
  /// into the limits); the base is placed so that the lowest robot point touches the
  /// ground at the scene's robot position.
  World(const std::string& urdf, const std::string& source, Scene scene, WorldOptions options,
        const Eigen::VectorXd& q0);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const std::vector<std::string>& joint_names() const { return joint_names_; }
  const std::vector<sdk::JointLimits>& joint_limits() const { return limits_; }
  const Scene& scene() const { return scene_; }

  /// Validated command (see sdk::Plant::command); throws before changing anything.
  sdk::CommandReport command(const sdk::JointCommand& command);
  void apply_wrench(const sdk::ExternalWrench& wrench);
  /// Advances by h seconds (one implicit step).
  void step(double h);
  double time() const { return time_; }
  /// Whether the last step was a rest step (see WorldOptions::rest_speed), and how many
  /// steps have rested since the world was built.
  bool resting() const { return resting_; }
  long rest_steps() const { return rest_steps_; }
  /// Counts the steps that moved anything: equal revisions, equal scenes (camera images).
  unsigned long revision() const { return revision_; }
  /// Opens Simbody's visualizer (a separate process; needs a display) and shows every
  /// 1/30 s of simulated time from then on.
  void show();

  sdk::JointState joint_state() const;
  sdk::SensorReadings sensors() const;
  sdk::GroundTruth ground_truth() const;
  /// World pose of a URDF link or fixed frame. Unknown: std::out_of_range.
  Eigen::Isometry3d frame_pose(const std::string& frame) const;
  bool has_frame(const std::string& frame) const;
  /// Centre of mass of the robot in the world.
  Eigen::Vector3d robot_com() const;
  /// Deepest penetration of any robot or object point into anything (m, >= 0), last step.
  double max_penetration() const { return max_penetration_; }
  /// Seconds per call of Simbody's own per-step work on this tree (bias forces, mass
  /// matrix, one dense solve), timed over `calls` at the current state: the floor any
  /// Simbody-based implicit step pays, as a benchmark peer.
  double dynamics_floor_seconds(int calls);
  /// Largest difference between the mass matrix the step builds and Simbody's calcM at the
  /// current state, relative to calcM's largest entry (a check for tests).
  double mass_matrix_deviation();
  /// The object a hand holds, or empty.
  std::string held_object(std::size_t hand) const;
  std::size_t hand_count() const { return hands_.size(); }

  /// A solid to draw: its world pose comes from body `body` (-1: static) and `pose`.
  struct Drawable {
    int body = -1;
    Shape shape;
  };
  const std::vector<Drawable>& drawables() const { return drawables_; }
  /// World pose of a body used by drawables(); bodies carrying a camera are listed by
  /// camera_body().
  Eigen::Isometry3d body_pose(int body) const;
  int frame_body(const std::string& frame) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Scene scene_;
  WorldOptions options_;
  std::vector<std::string> joint_names_;
  std::vector<sdk::JointLimits> limits_;
  std::vector<Drawable> drawables_;
  struct Hand {
    std::string grasp_frame, gripper_joint, grip_frame;
    std::size_t gripper = 0;
    bool armed = true;
    int held = -1;  // object index
    Eigen::Isometry3d held_offset = Eigen::Isometry3d::Identity();
  };
  std::vector<Hand> hands_;
  double time_ = 0;
  double max_penetration_ = 0;
  // Rest: the number of still steps in a row, whether the last step rested.
  bool still() const;
  long still_steps_ = 0, rest_steps_ = 0;
  bool resting_ = false;
  unsigned long revision_ = 0;
};

}  // namespace rhr::plugins::simbody
