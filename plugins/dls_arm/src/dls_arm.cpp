// dls_arm: both arms of a position-servoed robot by closed-loop inverse kinematics with
// damped least squares (clik.hpp). Reach follows a minimum-jerk path to a pose in a named
// frame; Grasp goes to a pre-grasp pose, approaches, closes the gripper, checks the grip
// sensor and lifts; Release opens the hand in place or at a place; Reproduce runs a learned
// policy in closed loop (seed §4.3): at every tick the measured hand pose in the target's
// frame is the policy's state, its velocity goes through the CLIK to the joints, and the
// target's frame is re-read, so a target that moves is followed. The legs are not touched:
// the robot's locomotion (or the plant's own servos) keeps it standing.

#include <spdlog/spdlog.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "clik.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/paths.hpp"
#include "rhr/sdk/plugin.hpp"
#include "rhr/sdk/task_space.hpp"

namespace rhr::dls {

using sdk::JointCommand;
using sdk::JointMode;
using sdk::ManipulationFailure;
using sdk::ManipulationRequest;
using sdk::MotionStatus;
using sdk::ParamSpec;

namespace {

double smooth(double s) {  // minimum jerk 0 → 1
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}

bool finite(const Eigen::Isometry3d& p) { return p.matrix().allFinite(); }

std::string text(const Eigen::Vector3d& p) {
  return fmt::format("({:.3f}, {:.3f}, {:.3f})", p.x(), p.y(), p.z());
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

}  // namespace

class DlsArm : public sdk::Manipulation {
 public:
  static std::vector<ParamSpec> parameters() {
    return {
        ParamSpec::text("model", "hoap3/hoap3.urdf")
            .describe("URDF file, when the role has no plant to give its own description"),
        ParamSpec::texts("right_joints", {"r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw",
                                          "r_elbow", "r_wrist"})
            .describe("the right arm's joints, shoulder first"),
        ParamSpec::texts("left_joints", {"l_shoulder_pitch", "l_shoulder_roll", "l_shoulder_yaw",
                                         "l_elbow", "l_wrist"})
            .describe("the left arm's joints, shoulder first"),
        ParamSpec::texts("tips", {"r_hand_tip", "l_hand_tip"})
            .describe("the hand frame of the right and the left arm (where it grasps)"),
        ParamSpec::texts("grippers", {"r_gripper", "l_gripper"})
            .describe("the gripper joint of the right and the left hand"),
        ParamSpec::texts("grip_sensors", {"r_grip_sensor", "l_grip_sensor"})
            .describe("the grip sensor of the right and the left hand"),
        ParamSpec::real("gripper_open_rad", 0.45).range(-3.2, 3.2).in("rad").describe("open hand"),
        ParamSpec::real("gripper_closed_rad", 0.0)
            .range(-3.2, 3.2)
            .in("rad")
            .describe("closed hand"),
        ParamSpec::real("gripper_time_s", 0.4)
            .range(0.01, 10)
            .in("s")
            .describe("time to open or close the hand"),
        ParamSpec::real("max_joint_speed_rad_s", 2.0)
            .range(0.01, 50)
            .in("rad/s")
            .describe("speed cap of every arm joint"),
        ParamSpec::real("max_damping_m", 0.04)
            .range(0, 1)
            .in("m")
            .describe("damping λ of the least squares at a singularity"),
        ParamSpec::real("singular_threshold_m", 0.03)
            .range(1e-6, 1)
            .in("m")
            .describe("smallest singular value below which the damping grows"),
        ParamSpec::real("orientation_weight_m", 0.1)
            .range(0, 10)
            .in("m/rad")
            .describe("how much one radian of orientation error weighs against position"),
        ParamSpec::real("limit_margin_rad", 0.15)
            .range(0, 1)
            .in("rad")
            .describe("distance from a joint limit where the push away from it starts"),
        ParamSpec::real("gain_per_s", 20)
            .range(0, 1000)
            .in("1/s")
            .describe("CLIK gain on the pose error"),
        ParamSpec::real("max_lead_rad", 0.15)
            .range(0.001, 3)
            .in("rad")
            .describe("how far the commanded joints may run ahead of the measured ones"),
        ParamSpec::real("reach_speed_m_s", 0.12)
            .range(1e-3, 10)
            .in("m/s")
            .describe("the hand's mean speed when a request gives no duration"),
        ParamSpec::real("turn_speed_rad_s", 1.0)
            .range(1e-3, 50)
            .in("rad/s")
            .describe("the hand's mean turning speed when a request gives no duration"),
        ParamSpec::real("settle_s", 1.5)
            .range(0, 60)
            .in("s")
            .describe("time after a motion's duration to come within tolerance, else it fails"),
        ParamSpec::real("approach_m", 0.04)
            .range(0, 1)
            .in("m")
            .describe("pre-grasp and pre-place distance above the pose (base z)"),
        ParamSpec::real("lift_m", 0.05).range(0, 1).in("m").describe("lift after a grasp"),
        ParamSpec::real("reachable_tolerance_m", 0.01)
            .range(1e-4, 1)
            .in("m")
            .describe("a pose the offline IK misses by more is out of reach"),
        ParamSpec::vector("body_min_m", {-0.10, -0.085, -0.33})
            .length(3)
            .in("m")
            .describe("lower corner of the box around the trunk and legs (base frame), a keep-out"),
        ParamSpec::vector("body_max_m", {0.03, 0.085, 0.30})
            .length(3)
            .in("m")
            .describe("upper corner of that box"),
    };
  }

  void configure(const sdk::ComponentContext& context, const sdk::Params& params) override {
    Manipulation::configure(context, params);
    std::string xml;
    if (auto* plant = context.peer<sdk::Plant>("plant")) xml = plant->robot_description();
    try {
      model_ = std::make_unique<sdk::RobotModel>(
          xml.empty() ? sdk::RobotModel::from_urdf_file(
                            sdk::find_data_file(params.get_string("model"), context))
                      : sdk::RobotModel::from_urdf_string(xml, "the plant's robot description"));
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("dls_arm: parameter 'model': ") + e.what());
    }
    ClikOptions o;
    o.max_damping = params.get_double("max_damping_m");
    o.singular_threshold = params.get_double("singular_threshold_m");
    o.orientation_weight_m = params.get_double("orientation_weight_m");
    o.limit_margin_rad = params.get_double("limit_margin_rad");
    o.max_joint_speed_rad_s = params.get_double("max_joint_speed_rad_s");
    const auto tips = two(params, "tips");
    const auto grippers = two(params, "grippers");
    const auto sensors = two(params, "grip_sensors");
    const char* joint_params[2] = {"right_joints", "left_joints"};
    for (int s = 0; s < 2; ++s) {
      Arm& arm = arms_[static_cast<std::size_t>(s)];
      std::vector<std::size_t> joints;
      for (const auto& name : params.get_strings(joint_params[s])) {
        const auto j = model_->joint_index(name);
        if (!j) {
          throw std::runtime_error(std::string("dls_arm: parameter '") + joint_params[s] +
                                   "': the model '" + model_->name() + "' has no joint '" + name +
                                   "'");
        }
        joints.push_back(*j);
        arm.joint_names.push_back(name);
      }
      if (joints.empty()) {
        throw std::runtime_error(std::string("dls_arm: parameter '") + joint_params[s] +
                                 "' names no joint");
      }
      if (!model_->has_link(tips[s])) {
        throw std::runtime_error("dls_arm: parameter 'tips': the model has no link '" + tips[s] +
                                 "'");
      }
      if (!model_->joint_index(grippers[s])) {
        throw std::runtime_error("dls_arm: parameter 'grippers': the model has no joint '" +
                                 grippers[s] + "'");
      }
      arm.clik = std::make_unique<ArmClik>(*model_, joints, tips[s], o);
      arm.gripper = grippers[s];
      arm.gripper_model = *model_->joint_index(grippers[s]);
      arm.sensor = sensors[s];
    }
    gripper_open_ = params.get_double("gripper_open_rad");
    gripper_closed_ = params.get_double("gripper_closed_rad");
    gripper_time_ = params.get_double("gripper_time_s");
    gain_ = params.get_double("gain_per_s");
    max_lead_ = params.get_double("max_lead_rad");
    reach_speed_ = params.get_double("reach_speed_m_s");
    turn_speed_ = params.get_double("turn_speed_rad_s");
    settle_ = params.get_double("settle_s");
    approach_ = params.get_double("approach_m");
    lift_ = params.get_double("lift_m");
    reachable_tol_ = params.get_double("reachable_tolerance_m");
    const auto lo = params.get_vector("body_min_m"), hi = params.get_vector("body_max_m");
    body_min_ = Eigen::Vector3d(lo[0], lo[1], lo[2]);
    body_max_ = Eigen::Vector3d(hi[0], hi[1], hi[2]);
    q_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model_->dof()));
    log().info("arms of {} and {} joints on '{}'", arms_[0].clik->size(), arms_[1].clik->size(),
               model_->name());
  }

  std::vector<std::string> controlled_joints() const override {
    std::vector<std::string> out;
    for (const Arm& arm : arms_) {
      out.insert(out.end(), arm.joint_names.begin(), arm.joint_names.end());
      out.push_back(arm.gripper);
    }
    return out;
  }

  void request(const ManipulationRequest& r) override {
    if (r.type == ManipulationRequest::Stop) {
      if (status_ == MotionStatus::Running) log().info("stopped");
      plan_.clear();
      failure_ = {};
      status_ = MotionStatus::Stopped;
      hold_ = true;  // the next update holds every joint where it is
      return;
    }
    const int side = side_of(r.arm);
    check(r);
    Arm& arm = arms_[static_cast<std::size_t>(side)];
    if (r.type == ManipulationRequest::Release && !arm.holding) {
      throw std::invalid_argument("dls_arm: Release with nothing held in the " + r.arm + " hand");
    }
    // Accepted: what follows may fail, but as a status with its reason.
    side_ = side;
    request_ = r;
    frame_pose_ = r.frame_pose;
    failure_ = {};
    plan_.clear();
    previous_aa_.reset();
    elapsed_ = 0;
    status_ = MotionStatus::Running;
    switch (r.type) {
      case ManipulationRequest::Reach:
        if (!admissible(r.target, r.position_only, "the reach target")) return;
        plan_.push_back(move(r.target, r.position_only));
        break;
      case ManipulationRequest::Grasp: {
        if (!admissible(r.target, r.position_only, "the grasp pose")) return;
        Step open = gripper(gripper_open_);
        plan_.push_back(open);
        add_approach(r.target, r.position_only, false);
        plan_.push_back(move(r.target, r.position_only));
        plan_.push_back(gripper(gripper_closed_));
        Step check_grip;
        check_grip.kind = Step::CheckGrip;
        plan_.push_back(check_grip);
        Step lift = move(r.target, r.position_only);
        lift.rise_m = lift_;
        lift.holding = true;
        plan_.push_back(lift);
        break;
      }
      case ManipulationRequest::Release:
        if (!r.release_in_place) {
          if (!admissible(r.target, r.position_only, "the place")) return;
          add_approach(r.target, r.position_only, true);
          Step place = move(r.target, r.position_only);
          place.holding = true;
          plan_.push_back(place);
        }
        plan_.push_back(gripper(gripper_open_));
        {
          Step done;
          done.kind = Step::Released;
          plan_.push_back(done);
        }
        if (!r.release_in_place) {
          Step up = move(r.target, r.position_only);
          up.rise_m = approach_;
          plan_.push_back(up);
        }
        break;
      case ManipulationRequest::Reproduce: {
        Step rep;
        rep.kind = Step::Reproduce;
        rep.position_only = r.policy->dimension() == 3 && !r.orientation_policy;
        plan_.push_back(rep);
        break;
      }
      case ManipulationRequest::Stop:
        break;
    }
    log().info("{} arm: {} in frame '{}'", r.arm, type_name(r.type), r.frame);
  }

  void update_frame(const std::string& frame, const Eigen::Isometry3d& pose) override {
    if (!finite(pose)) {
      throw std::invalid_argument("dls_arm: the pose of frame '" + frame + "' is not finite");
    }
    if (status_ == MotionStatus::Running && frame == request_.frame) frame_pose_ = pose;
  }

  JointCommand update(const sdk::JointState& state, const sdk::SensorReadings& sensors, double dt,
                      const std::vector<std::string>& joint_names) override {
    if (!(std::isfinite(dt) && dt >= 0)) {
      throw std::invalid_argument("dls_arm: update with dt " + std::to_string(dt));
    }
    map_joints(joint_names);
    read(state, sensors);
    if (!started_ || hold_) {
      // The first update, and the one after a Stop: command where the joints are.
      for (Arm& arm : arms_) {
        for (std::size_t j : arm.clik->joints()) {
          cmd_[static_cast<Eigen::Index>(j)] = q_[static_cast<Eigen::Index>(j)];
        }
        arm.gripper_cmd = q_[static_cast<Eigen::Index>(arm.gripper_model)];
      }
      started_ = true;
      hold_ = false;
    }
    if (status_ == MotionStatus::Running) {
      elapsed_ += dt;
      step(dt);
    }
    return command(joint_names);
  }

  MotionStatus status() const override { return status_; }
  ManipulationFailure failure() const override {
    return status_ == MotionStatus::Failed ? failure_ : ManipulationFailure{};
  }

  Eigen::Isometry3d hand_pose(const std::string& arm) const override {
    return arms_[static_cast<std::size_t>(side_of(arm))].clik->tip_pose(q_);
  }

  sdk::Reachability reachable(const std::string& arm, const Eigen::Isometry3d& pose,
                              bool position_only) const override {
    const ArmClik& clik = *arms_[static_cast<std::size_t>(side_of(arm))].clik;
    if (!finite(pose)) throw std::invalid_argument("dls_arm: reachable() of a non-finite pose");
    sdk::Reachability out;
    const Eigen::VectorXd q = clik.inverse(q_, pose, position_only);
    out.closest = clik.tip_pose(q);
    out.position_error_m = (out.closest.translation() - pose.translation()).norm();
    out.orientation_error_rad =
        position_only ? 0.0 : angle_between(out.closest.linear(), pose.linear());
    out.reachable = out.position_error_m <= reachable_tol_ &&
                    (position_only || out.orientation_error_rad <= 0.1) &&
                    !inside_body(pose.translation());
    return out;
  }

  bool holding(const std::string& arm) const override {
    return arms_[static_cast<std::size_t>(side_of(arm))].holding;
  }

 private:
  struct Arm {
    std::unique_ptr<ArmClik> clik;
    std::vector<std::string> joint_names;
    std::string gripper, sensor;
    std::size_t gripper_model = 0;
    double gripper_cmd = 0;
    bool holding = false;
    bool has_sensor = false;  // the plant reports this hand's grip
    double grip_force = 0;
  };
  // One stage of a request.
  struct Step {
    enum Kind { Move, Gripper, CheckGrip, Released, Reproduce } kind = Move;
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();  // Move: in the request's frame
    double rise_m = 0;           // Move: this much higher (base z) than the target
    bool position_only = false;  // Move, Reproduce
    bool holding = false;        // Move: the object must stay in the hand
    bool frame_fixed = false;    // Move: `target` is in the base frame, not the request's
    double gripper = 0;          // Gripper: the angle
    // Set when the step starts.
    bool begun = false;
    double t = 0, duration = 0;
    Eigen::Isometry3d from = Eigen::Isometry3d::Identity();  // base frame
    double gripper_from = 0;
  };

  static std::vector<std::string> two(const sdk::Params& params, const char* name) {
    auto v = params.get_strings(name);
    if (v.size() != 2) {
      throw std::runtime_error(std::string("dls_arm: parameter '") + name +
                               "' needs two names, the right hand's then the left's");
    }
    return v;
  }

  static int side_of(const std::string& arm) {
    if (arm == "right") return 0;
    if (arm == "left") return 1;
    throw std::invalid_argument("dls_arm: unknown arm '" + arm + "' (right or left)");
  }

  static const char* type_name(ManipulationRequest::Type t) {
    switch (t) {
      case ManipulationRequest::Reach:
        return "reach";
      case ManipulationRequest::Grasp:
        return "grasp";
      case ManipulationRequest::Release:
        return "release";
      case ManipulationRequest::Reproduce:
        return "reproduce";
      case ManipulationRequest::Stop:
        return "stop";
    }
    return "?";
  }

  // Throws std::invalid_argument for what no robot could do.
  static void check(const ManipulationRequest& r) {
    const auto bad = [](const std::string& why) { throw std::invalid_argument("dls_arm: " + why); };
    if (!finite(r.target)) bad("the target pose is not finite");
    if (!finite(r.frame_pose)) bad("the pose of frame '" + r.frame + "' is not finite");
    if (r.frame.empty()) bad("the request names no frame");
    if (!(std::isfinite(r.tolerance_m) && r.tolerance_m > 0)) bad("tolerance_m must be > 0");
    if (!(std::isfinite(r.tolerance_rad) && r.tolerance_rad > 0)) bad("tolerance_rad must be > 0");
    if (r.duration_s && !(std::isfinite(*r.duration_s) && *r.duration_s > 0)) {
      bad("duration_s must be > 0");
    }
    if (!(std::isfinite(r.speed_scale) && r.speed_scale > 0 && r.speed_scale <= 10)) {
      bad("speed_scale must be in (0, 10]");
    }
    if (!(std::isfinite(r.timeout_s) && r.timeout_s > 0)) bad("timeout_s must be > 0");
    if (r.type == ManipulationRequest::Grasp && r.object.empty()) bad("Grasp names no object");
    if (r.type != ManipulationRequest::Reproduce) return;
    if (!r.policy) bad("Reproduce needs a policy");
    const bool aa = r.orientation == sdk::OrientationCoordinates::AxisAngle;
    const std::size_t d = r.policy->dimension();
    std::size_t total = d;
    if (r.orientation_policy) {
      const std::size_t o = r.orientation_policy->dimension();
      if (d != 3) bad("a decoupled position policy is 3-D, not " + std::to_string(d) + "-D");
      if (o != (aa ? 4u : 3u)) {
        bad("a decoupled orientation policy in " +
            std::string(aa ? "axis-angle" : "rotation-vector") + " coordinates is " +
            (aa ? "4" : "3") + "-D, not " + std::to_string(o) + "-D");
      }
      total = 3 + o;
    } else if (d != 3 && d != (aa ? 7u : 6u)) {
      bad("a policy of the hand's pose is 3-D (position) or " + std::string(aa ? "7" : "6") +
          "-D (position and orientation), not " + std::to_string(d) + "-D");
    }
    if (r.attractor.size() != 0 && static_cast<std::size_t>(r.attractor.size()) != total) {
      bad("the attractor has " + std::to_string(r.attractor.size()) + " entries; the state " +
          std::to_string(total));
    }
    if (!r.attractor.allFinite()) bad("the attractor is not finite");
  }

  bool inside_body(const Eigen::Vector3d& p) const {
    return (p.array() > body_min_.array()).all() && (p.array() < body_max_.array()).all();
  }

  // Fails the request (Unreachable) when its pose is inside the body or out of reach.
  bool admissible(const Eigen::Isometry3d& target, bool position_only, const char* what) {
    const Eigen::Isometry3d goal = frame_pose_ * target;
    if (inside_body(goal.translation())) {
      fail(ManipulationFailure::Unreachable, std::string(what) + " " + text(goal.translation()) +
                                                 " (base frame) is inside the robot's body");
      return false;
    }
    const auto r = reachable(request_.arm, goal, position_only);
    if (r.position_error_m > std::max(reachable_tol_, request_.tolerance_m) ||
        (!position_only && r.orientation_error_rad > std::max(0.1, request_.tolerance_rad))) {
      fail(ManipulationFailure::Unreachable,
           fmt::format("{} {} (base frame) is out of the {} arm's reach: the hand gets within "
                       "{:.3f} m and {:.1f} deg",
                       what, text(goal.translation()), request_.arm, r.position_error_m,
                       r.orientation_error_rad * 180 / sdk::kPi));
      return false;
    }
    return true;
  }

  // The way to a grasp or a place: from a hand below the pose, first up to its height short
  // of it (a hand hanging beside a table would cross the table's edge), then above the
  // pose, from where the next step descends onto it.
  void add_approach(const Eigen::Isometry3d& target, bool position_only, bool holding) {
    Step above = move(target, position_only);
    above.rise_m = approach_;
    above.holding = holding;
    const Eigen::Isometry3d goal = goal_of(above);
    const Eigen::Isometry3d hand = arm().clik->tip_pose(cmd_.size() ? cmd_ : q_);
    const Eigen::Vector3d d = goal.translation() - hand.translation();
    if (d.z() > 0.02 && d.head<2>().norm() > 0.04) {
      Step up = above;
      up.frame_fixed = true;
      up.target = goal;
      up.rise_m = 0;
      up.target.translation().head<2>() -= 0.05 * d.head<2>().normalized();
      up.position_only = true;
      plan_.push_back(up);
    }
    plan_.push_back(above);
  }

  Step move(const Eigen::Isometry3d& target, bool position_only) const {
    Step s;
    s.kind = Step::Move;
    s.target = target;
    s.position_only = position_only;
    return s;
  }
  Step gripper(double angle) const {
    Step s;
    s.kind = Step::Gripper;
    s.gripper = angle;
    return s;
  }

  // The plant's joint numbering, worked out once per list of names.
  void map_joints(const std::vector<std::string>& names) {
    if (names == mapped_names_) return;
    mapped_names_ = names;
    to_model_.assign(names.size(), -1);
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (const auto j = model_->joint_index(names[i])) to_model_[i] = static_cast<int>(*j);
    }
    if (cmd_.size() == 0) cmd_ = q_;
  }

  void read(const sdk::JointState& state, const sdk::SensorReadings& sensors) {
    const auto n = std::min(to_model_.size(), static_cast<std::size_t>(state.position.size()));
    for (std::size_t i = 0; i < n; ++i) {
      const double v = state.position[static_cast<Eigen::Index>(i)];
      if (to_model_[i] >= 0 && std::isfinite(v)) q_[to_model_[i]] = v;
    }
    for (Arm& arm : arms_) {
      arm.has_sensor = false;
      for (const auto& g : sensors.grips) {
        if (g.name != arm.sensor) continue;
        arm.has_sensor = true;
        arm.holding = g.holding;
        arm.grip_force = g.force_n;
      }
    }
  }

  JointCommand command(const std::vector<std::string>& names) const {
    JointCommand c;
    for (std::size_t i = 0; i < names.size(); ++i) {
      const int j = to_model_[i];
      if (j < 0) continue;
      for (const Arm& arm : arms_) {
        const auto& js = arm.clik->joints();
        if (std::find(js.begin(), js.end(), static_cast<std::size_t>(j)) != js.end()) {
          c.add(i, JointMode::Position, cmd_[j]);
        } else if (static_cast<std::size_t>(j) == arm.gripper_model) {
          c.add(i, JointMode::Position, arm.gripper_cmd);
        }
      }
    }
    return c;
  }

  Arm& arm() { return arms_[static_cast<std::size_t>(side_)]; }

  void step(double dt) {
    while (status_ == MotionStatus::Running) {
      if (plan_.empty()) {
        status_ = MotionStatus::Completed;
        log().info("{} arm: {} completed after {:.2f} s", request_.arm, type_name(request_.type),
                   elapsed_);
        return;
      }
      Step& s = plan_.front();
      const bool first = !s.begun;
      if (first) begin(s);
      bool done = false;
      switch (s.kind) {
        case Step::Move:
          done = run_move(s, first ? 0.0 : dt);
          break;
        case Step::Gripper:
          done = run_gripper(s, first ? 0.0 : dt);
          break;
        case Step::CheckGrip:
          if (!arm().has_sensor) arm().holding = true;  // nothing to ask: the hand is closed
          if (!arm().holding) {
            fail(ManipulationFailure::GraspMissed,
                 fmt::format("the {} hand closed on nothing at {} (base frame): {} felt {:.2f} N",
                             request_.arm, text(arm().clik->tip_pose(q_).translation()),
                             arm().sensor, arm().grip_force));
            return;
          }
          done = true;
          break;
        case Step::Released:
          arm().holding = false;
          done = true;
          break;
        case Step::Reproduce:
          done = run_reproduce(s, dt);
          break;
      }
      if (!done) return;
      log().debug("{} arm: step {} done after {:.3f} s at {}", request_.arm,
                  static_cast<int>(s.kind), s.t, text(arm().clik->tip_pose(q_).translation()));
      plan_.pop_front();
      // A step that ended at once leaves this tick to the next one.
      if (!first) return;
    }
  }

  Eigen::Isometry3d goal_of(const Step& s) const {
    Eigen::Isometry3d g = s.frame_fixed ? s.target : frame_pose_ * s.target;
    g.translation().z() += s.rise_m;
    return g;
  }

  void begin(Step& s) {
    s.begun = true;
    s.t = 0;
    s.from = arm().clik->tip_pose(cmd_);
    s.gripper_from = arm().gripper_cmd;
    if (s.kind == Step::Move) {
      const Eigen::Isometry3d g = goal_of(s);
      const double d = (g.translation() - s.from.translation()).norm();
      const double a = s.position_only ? 0.0 : angle_between(s.from.linear(), g.linear());
      s.duration = request_.duration_s ? *request_.duration_s
                                       : std::max({0.3, d / reach_speed_, a / turn_speed_});
    } else if (s.kind == Step::Gripper) {
      s.duration = gripper_time_ *
                   std::min(1.0, std::abs(s.gripper - s.gripper_from) /
                                     std::max(1e-9, std::abs(gripper_open_ - gripper_closed_)));
    }
  }

  // One CLIK tick of the arm towards the base-frame pose `desired` moving at `feed`.
  bool clik_tick(const Eigen::Isometry3d& desired, const Vector6d& feed, bool position_only,
                 double dt) {
    Arm& a = arm();
    const Eigen::Isometry3d now = a.clik->tip_pose(cmd_);
    Vector6d twist = feed + ArmClik::error_twist(desired, now, gain_);
    return integrate(twist, position_only, dt);
  }

  // q_cmd += J⁺ twist · dt, kept in the limits and near the measured joints; false (and the
  // request failed) when the solve gave no finite velocity.
  bool integrate(const Vector6d& twist, bool position_only, double dt) {
    Arm& a = arm();
    const ClikStep st = a.clik->solve(cmd_, twist, position_only);
    if (!st.qdot.allFinite()) {
      fail(ManipulationFailure::Fault, "the inverse kinematics gave a non-finite joint velocity");
      return false;
    }
    const auto& js = a.clik->joints();
    for (std::size_t k = 0; k < js.size(); ++k) {
      const auto j = static_cast<Eigen::Index>(js[k]);
      const double next = cmd_[j] + st.qdot[static_cast<Eigen::Index>(k)] * dt;
      cmd_[j] = std::clamp(next, q_[j] - max_lead_, q_[j] + max_lead_);
    }
    a.clik->clamp(cmd_);
    return true;
  }

  bool run_move(Step& s, double dt) {
    s.t += dt;
    const Eigen::Isometry3d goal = goal_of(s);
    const double u = s.duration > 0 ? s.t / s.duration : 1.0;
    const double m = smooth(u), m_prev = smooth(u - (s.duration > 0 ? dt / s.duration : 1.0));
    const auto at = [&](double k) {
      Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
      p.translation() = s.from.translation() + k * (goal.translation() - s.from.translation());
      p.linear() = Eigen::Quaterniond(s.from.linear())
                       .slerp(k, Eigen::Quaterniond(goal.linear()))
                       .toRotationMatrix();
      return p;
    };
    const Eigen::Isometry3d desired = at(m);
    Vector6d feed = Vector6d::Zero();
    if (dt > 0) feed = ArmClik::error_twist(desired, at(m_prev), 1.0 / dt);
    if (!clik_tick(desired, feed, s.position_only, dt)) return false;
    if (s.holding && arm().has_sensor && !arm().holding) {
      fail(ManipulationFailure::ObjectLost,
           fmt::format("the {} hand lost the object at {} (base frame)", request_.arm,
                       text(arm().clik->tip_pose(q_).translation())));
      return false;
    }
    // Arrived: the measured hand within tolerance of the goal, after the path's time.
    const Eigen::Isometry3d hand = arm().clik->tip_pose(q_);
    const double pe = (hand.translation() - goal.translation()).norm();
    const double oe = s.position_only ? 0.0 : angle_between(hand.linear(), goal.linear());
    if (s.t >= s.duration && pe <= request_.tolerance_m &&
        (s.position_only || oe <= request_.tolerance_rad)) {
      return true;
    }
    if (s.t > s.duration + settle_) {
      const int limit = arm().clik->at_limit(q_, 0.02);
      if (limit >= 0) {
        fail(ManipulationFailure::JointLimit,
             fmt::format("{} is at its limit with the hand {:.3f} m and {:.1f} deg from {}",
                         arm().joint_names[static_cast<std::size_t>(limit)], pe,
                         oe * 180 / sdk::kPi, text(goal.translation())));
      } else {
        fail(ManipulationFailure::Unreachable,
             fmt::format("the hand stayed {:.3f} m and {:.1f} deg from {} (base frame)", pe,
                         oe * 180 / sdk::kPi, text(goal.translation())));
      }
      return false;
    }
    return false;
  }

  bool run_gripper(Step& s, double dt) {
    s.t += dt;
    const double u = s.duration > 0 ? std::min(1.0, s.t / s.duration) : 1.0;
    arm().gripper_cmd = s.gripper_from + u * (s.gripper - s.gripper_from);
    // Done when the measured gripper is there (a slow or blocked finger gets a second more).
    const double g = q_[static_cast<Eigen::Index>(arm().gripper_model)];
    return u >= 1.0 && (std::abs(g - s.gripper) < 0.05 || s.t >= s.duration + 1.0);
  }

  // The measured hand's state in the policy's coordinates, in the target's frame.
  Eigen::VectorXd state_of(const Eigen::Isometry3d& in_frame) {
    const bool aa = request_.orientation == sdk::OrientationCoordinates::AxisAngle;
    const bool orient = request_.orientation_policy || request_.policy->dimension() > 3;
    Eigen::VectorXd x(orient ? (aa ? 7 : 6) : 3);
    x.head<3>() = in_frame.translation();
    if (!orient) return x;
    const sdk::AxisAngle o =
        sdk::continuous_axis_angle(in_frame.linear(), previous_aa_ ? &*previous_aa_ : nullptr);
    previous_aa_ = o;
    if (aa) {
      x.segment<3>(3) = o.axis;
      x[6] = o.angle;
    } else {
      x.tail<3>() = o.axis * o.angle;
    }
    return x;
  }

  Eigen::Matrix3d rotation_of(const Eigen::VectorXd& x) const {
    if (request_.orientation == sdk::OrientationCoordinates::AxisAngle) {
      const Eigen::Vector3d s = x.segment<3>(3);
      const double n = s.norm();
      if (n < 1e-12) return Eigen::Matrix3d::Identity();
      return Eigen::AngleAxisd(x[6], s / n).toRotationMatrix();
    }
    const Eigen::Vector3d r = x.tail<3>();
    const double a = r.norm();
    if (a < 1e-12) return Eigen::Matrix3d::Identity();
    return Eigen::AngleAxisd(a, r / a).toRotationMatrix();
  }

  bool run_reproduce(Step& s, double dt) {
    const Eigen::Isometry3d hand = arm().clik->tip_pose(q_);
    const Eigen::Isometry3d in_frame = frame_pose_.inverse() * hand;
    const Eigen::VectorXd x = state_of(in_frame);
    Eigen::VectorXd v;
    try {
      if (request_.orientation_policy) {
        v.resize(x.size());
        v.head<3>() = request_.policy->velocity(x.head<3>());
        v.tail(x.size() - 3) = request_.orientation_policy->velocity(x.tail(x.size() - 3));
      } else {
        v = request_.policy->velocity(x);
      }
    } catch (const std::exception& e) {
      fail(ManipulationFailure::Fault, std::string("the policy failed: ") + e.what());
      return false;
    }
    if (v.size() != x.size() || !v.allFinite()) {
      fail(ManipulationFailure::Fault, "the policy gave no finite velocity of the state's size");
      return false;
    }
    v *= request_.speed_scale;

    // The velocity in the base frame: linear from the state's, angular from where the
    // orientation coordinates go in one tick.
    const Eigen::Matrix3d rf = frame_pose_.linear();
    Vector6d twist = Vector6d::Zero();
    twist.head<3>() = rf * v.head<3>();
    if (x.size() > 3) {
      const double h = dt > 0 ? dt : 1e-3;
      const Eigen::VectorXd next = x + v * h;
      const Eigen::AngleAxisd turn(rotation_of(next) * rotation_of(x).transpose());
      twist.tail<3>() = rf * (turn.axis() * turn.angle() / h);
    }

    // Ended: within tolerance of the attractor, or at rest (per second) where it has none.
    double pe = 0, oe = 0;
    if (request_.attractor.size()) {
      pe = (x.head<3>() - request_.attractor.head<3>()).norm();
      if (x.size() > 3) oe = angle_between(in_frame.linear(), rotation_of(request_.attractor));
    } else {
      pe = twist.head<3>().norm();
      oe = twist.tail<3>().norm();
    }
    if (pe <= request_.tolerance_m && oe <= request_.tolerance_rad && s.t > 0) {
      log().info(
          "{} arm: reproduction within {:.4f} m and {:.2f} deg of the attractor after "
          "{:.2f} s",
          request_.arm, pe, oe * 180 / sdk::kPi, elapsed_);
      return true;
    }
    s.t += dt;
    if (elapsed_ > request_.timeout_s) {
      fail(ManipulationFailure::Timeout,
           fmt::format("the reproduction is {:.3f} m and {:.1f} deg from the attractor after "
                       "{:.1f} s",
                       pe, oe * 180 / sdk::kPi, elapsed_));
      return false;
    }
    // The measured pose was the state: the policy closes the loop; the CLIK integrates the
    // commanded joints, kept within max_lead_rad of the measured ones.
    integrate(twist, x.size() == 3, dt);
    return false;
  }

  void fail(ManipulationFailure::Reason reason, const std::string& detail) {
    status_ = MotionStatus::Failed;
    failure_ = {reason, detail};
    plan_.clear();
    hold_ = true;
    log().warn("{} arm: {} failed: {}: {}", request_.arm, type_name(request_.type),
               sdk::to_string(reason), detail);
  }

  std::unique_ptr<sdk::RobotModel> model_;
  std::array<Arm, 2> arms_;
  double gripper_open_ = 0.45, gripper_closed_ = 0, gripper_time_ = 0.4;
  double gain_ = 20, max_lead_ = 0.15, reach_speed_ = 0.12, turn_speed_ = 1.0, settle_ = 1.5;
  double approach_ = 0.04, lift_ = 0.05, reachable_tol_ = 0.01;
  Eigen::Vector3d body_min_, body_max_;

  std::vector<std::string> mapped_names_;
  std::vector<int> to_model_;  // plant joint -> model joint, -1 when the model lacks it
  Eigen::VectorXd q_;          // measured, model order
  Eigen::VectorXd cmd_;        // commanded, model order
  bool started_ = false, hold_ = false;

  MotionStatus status_ = MotionStatus::Idle;
  ManipulationFailure failure_;
  ManipulationRequest request_;
  Eigen::Isometry3d frame_pose_ = Eigen::Isometry3d::Identity();
  int side_ = 0;
  std::deque<Step> plan_;
  std::optional<sdk::AxisAngle> previous_aa_;
  double elapsed_ = 0;
};

}  // namespace rhr::dls

RHR_REGISTER_COMPONENT(rhr::dls::DlsArm, dls_arm, "1.0.0")
