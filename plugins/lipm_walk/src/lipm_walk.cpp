// lipm_walk: a biped walker for position-controlled legs (seed §2.1.1.2, Figure 2.8).
//
// Each request becomes footstep placements (footsteps.cpp), timed into steps of double
// and single support. The ZMP reference follows the support foot; ZMP preview control of
// the cart-table model (preview_control.cpp) gives the centre of mass; the swing foot
// lifts and lands with zero velocity; damped least-squares inverse kinematics on the
// URDF model (rhr/sdk/kinematics.hpp) puts the soles where the plan wants them with the
// pelvis upright above the planned CoM. A stabiliser closes the loop on what the robot
// senses: the IMU's attitude and the sole switches' centre of pressure turn the ankles.

#include <spdlog/spdlog.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "footsteps.hpp"
#include "keepout_map.hpp"
#include "preview_control.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/paths.hpp"
#include "rhr/sdk/plugin.hpp"
#include "rhr/sdk/types.hpp"

namespace rhr::lipm {

using sdk::GaitPhase;
using sdk::JointCommand;
using sdk::JointMode;
using sdk::LocomotionFailure;
using sdk::LocomotionRequest;
using sdk::MotionStatus;
using sdk::ParamSpec;

namespace {

using rhr::sdk::kPi;
constexpr int kMaxSteps = 100000;          // placements one request may plan
constexpr double kMaxTurnRad = 100 * kPi;  // 50 turns
constexpr double kMaxDistanceM = 1000;     // a go-to farther than this is refused
constexpr double kFallTiltRad = 45 * kPi / 180;

double smooth(double s) {  // minimum jerk 0 → 1
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}

void require_finite(double v, const char* what) {
  if (!std::isfinite(v))
    throw std::invalid_argument(std::string("lipm_walk: ") + what + " is not finite");
}

void require_positive(const std::optional<double>& v, const char* what) {
  if (v && !(std::isfinite(*v) && *v > 0)) {
    throw std::invalid_argument(std::string("lipm_walk: ") + what + " must be positive and finite");
  }
}

// `v` with `digits` decimals, as error messages and the model's text show it.
std::string fixed(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

Eigen::Vector3d rotation_error(const Eigen::Matrix3d& want, const Eigen::Matrix3d& have) {
  const Eigen::AngleAxisd aa(want * have.transpose());
  return aa.angle() * aa.axis();
}

}  // namespace

class LipmWalk : public sdk::Locomotion {
 public:
  static std::vector<ParamSpec> parameters() {
    return {
        ParamSpec::text("model", "hoap3/hoap3.urdf")
            .describe("URDF of the robot; the plant peer's own description is used when the role "
                      "has a plant named `plant`"),
        ParamSpec::text("left_sole", "l_sole").describe("frame at the centre of the left sole"),
        ParamSpec::text("right_sole", "r_sole").describe("frame at the centre of the right sole"),
        ParamSpec::real("gravity", 0)
            .range(0, 100)
            .in("m/s²")
            .describe("gravity of the plant; 0: measured by the IMU when the first request "
                      "arrives (9.81 without an IMU)"),
        ParamSpec::real("com_height_m", 0.28)
            .range(0.1, 1)
            .in("m")
            .describe("CoM height while walking"),
        ParamSpec::real("step_length_m", 0.05).range(0.005, 0.15).in("m").describe("forward step"),
        ParamSpec::real("side_step_m", 0.03).range(0.005, 0.08).in("m").describe("sideways step"),
        ParamSpec::real("turn_step_rad", 0.3)
            .range(0.05, 0.5)
            .in("rad")
            .describe("largest turn per step"),
        ParamSpec::real("separation_m", 0.088)
            .range(0.06, 0.2)
            .in("m")
            .describe("distance between the soles' centres"),
        ParamSpec::real("hip_roll_compensation_rad", 0.015)
            .range(0, 0.1)
            .in("rad")
            .describe("extra roll of the stance hip in single support, against its servo's give, "
                      "at 9.81 m/s² (in proportion to the gravity)"),
        ParamSpec::real("zmp_inward_m", 0.005)
            .range(0, 0.03)
            .in("m")
            .describe("ZMP in single support, inward of the sole's centre"),
        ParamSpec::real("single_support_s", 0.7).range(0.1, 5).in("s").describe("swing duration"),
        ParamSpec::real("double_support_s", 0.1).range(0.02, 5).in("s").describe("between swings"),
        ParamSpec::real("start_s", 0.8)
            .range(0.1, 5)
            .in("s")
            .describe("first weight shift from standing"),
        ParamSpec::real("settle_s", 0.6)
            .range(0, 5)
            .in("s")
            .describe("standing still after the last step"),
        ParamSpec::real("ready_s", 1.0)
            .range(0, 10)
            .in("s")
            .describe("from the plant's posture to the walking one"),
        ParamSpec::real("swing_height_m", 0.04).range(0, 0.1).in("m").describe("foot lift"),
        ParamSpec::real("lift_share", 0.0)
            .range(0, 0.4)
            .describe("share of the swing at each end in which the foot only rises or lands; "
                      "0: a cycloid"),
        ParamSpec::real("preview_s", 1.6).range(0.2, 5).in("s").describe("preview horizon"),
        ParamSpec::real("preview_period_s", 0.01)
            .range(0.001, 0.05)
            .in("s")
            .describe("preview sample time"),
        ParamSpec::real("attitude_gain", 0.0)
            .range(0, 5)
            .describe("ankle rotation per radian of torso tilt (IMU)"),
        ParamSpec::real("torso_gain", 0.3)
            .range(0, 5)
            .describe("pelvis rotation in the IK per radian of torso tilt (IMU)"),
        ParamSpec::real("attitude_damping_s", 0.05)
            .range(0, 1)
            .in("s")
            .describe("ankle rotation per rad/s of tilt rate, as a time constant"),
        ParamSpec::real("cop_gain", 0.0)
            .range(0, 50)
            .in("rad/m")
            .describe("ankle rotation per metre of CoP error (sole switches)"),
        ParamSpec::real("swing_mass_kg", 0.75)
            .range(0, 100)
            .in("kg")
            .describe("mass that moves with the swing foot (HOAP-3: foot, ankle, shank and half "
                      "the thigh), whose accelerations the CoM plan makes up for; 0: none"),
        ParamSpec::real("swing_mass_height_m", 0.08)
            .range(0, 1)
            .in("m")
            .describe("height of that mass above the swing sole"),
        ParamSpec::text("map", "").describe(
            "YAML file of keep-out circles in the odometry frame that go-to walks around; "
            "empty: none"),
        ParamSpec::real("map_clearance_m", 0.15)
            .range(0, 1)
            .in("m")
            .describe("distance the robot's middle keeps from each keep-out circle"),
        ParamSpec::real("model_mass_error", 0)
            .range(-0.5, 0.5)
            .describe("the controller's model is wrong by this fraction: trunk, arms and head "
                      "(1 + e) times their mass, the legs (1 - e); for tests of model error"),
        ParamSpec::real("drift_per_m", 0.05)
            .at_least(0)
            .describe("odometry confidence lost per metre"),
        ParamSpec::real("drift_per_rad", 0.02)
            .at_least(0)
            .describe("odometry confidence lost per radian"),
    };
  }

  void configure(const sdk::ComponentContext& context, const sdk::Params& params) override {
    Locomotion::configure(context, params);
    model_param_ = params.get_string("model");
    left_sole_ = params.get_string("left_sole");
    right_sole_ = params.get_string("right_sole");
    gravity_param_ = params.get_double("gravity");
    com_height_ = params.get_double("com_height_m");
    limits_.length_m = params.get_double("step_length_m");
    limits_.side_m = params.get_double("side_step_m");
    limits_.turn_rad = params.get_double("turn_step_rad");
    limits_.separation_m = params.get_double("separation_m");
    zmp_inward_ = params.get_double("zmp_inward_m");
    hip_roll_comp_ = params.get_double("hip_roll_compensation_rad");
    single_ = params.get_double("single_support_s");
    double_ = params.get_double("double_support_s");
    start_ = params.get_double("start_s");
    settle_ = params.get_double("settle_s");
    ready_ = params.get_double("ready_s");
    swing_height_ = params.get_double("swing_height_m");
    lift_share_ = params.get_double("lift_share");
    preview_s_ = params.get_double("preview_s");
    preview_period_ = params.get_double("preview_period_s");
    attitude_gain_ = params.get_double("attitude_gain");
    attitude_damping_ = params.get_double("attitude_damping_s");
    torso_gain_ = params.get_double("torso_gain");
    cop_gain_ = params.get_double("cop_gain");
    drift_per_m_ = params.get_double("drift_per_m");
    drift_per_rad_ = params.get_double("drift_per_rad");
    clearance_ = params.get_double("map_clearance_m");
    swing_mass_ = params.get_double("swing_mass_kg");
    swing_mass_height_ = params.get_double("swing_mass_height_m");
    mass_error_ = params.get_double("model_mass_error");
    load_model(context);
    load_map(context, params.get_string("map"));
  }

  std::vector<std::string> controlled_joints() const override {
    std::vector<std::string> out;
    for (std::size_t j : legs_) out.push_back(model_->joint_names()[j]);
    return out;
  }

  void request(const LocomotionRequest& r) override {
    require_positive(r.step_length_m, "step length");
    require_positive(r.step_period_s, "step period");
    std::vector<Placement> plan;
    // Plans start from where the feet will be when the step in progress ends.
    FootPose left = left_, right = right_;
    if (auto k = current_step()) (steps_[*k].side == Side::Left ? left : right) = steps_[*k].to;
    StepLimits limits = limits_;
    switch (r.type) {
      case LocomotionRequest::Walk:
      case LocomotionRequest::Sidestep: {
        if (r.steps == 0 || std::abs(r.steps) > kMaxSteps) {
          throw std::invalid_argument("lipm_walk: a walk takes 1 to " + std::to_string(kMaxSteps) +
                                      " steps, not " + std::to_string(r.steps));
        }
        const bool walk = r.type == LocomotionRequest::Walk;
        const double length = r.step_length_m.value_or(walk ? limits.length_m : limits.side_m);
        const double most = walk ? 0.1 : 0.06;  // of the leg's reach
        if (length > most) {
          throw std::invalid_argument("lipm_walk: a step of " + std::to_string(length) +
                                      " m is beyond the leg's reach (" + std::to_string(most) +
                                      " m)");
        }
        plan = walk ? plan_walk(left, right, r.steps, length, limits)
                    : plan_sidestep(left, right, r.steps, length, limits);
        break;
      }
      case LocomotionRequest::Turn:
        require_finite(r.angle_rad, "turn angle");
        if (std::abs(r.angle_rad) > kMaxTurnRad) {
          throw std::invalid_argument("lipm_walk: a turn of " + std::to_string(r.angle_rad) +
                                      " rad is more than 50 turns");
        }
        plan = plan_turn(left, right, r.angle_rad, limits);
        break;
      case LocomotionRequest::GoTo: {
        require_finite(r.x, "go-to x");
        require_finite(r.y, "go-to y");
        if (r.heading_rad) require_finite(*r.heading_rad, "go-to heading");
        const FootPose c = middle(left, right);
        if (std::hypot(r.x - c.x, r.y - c.y) > kMaxDistanceM) {
          throw std::invalid_argument("lipm_walk: go-to target is more than 1 km away");
        }
        if (map_.circles.empty()) {
          plan = plan_go_to(left, right, r.x, r.y, r.heading_rad.has_value(),
                            r.heading_rad.value_or(0), limits);
          break;
        }
        const Eigen::Vector2d target(r.x, r.y);
        if (const KeepOut* k = keepout_at(map_, target, clearance_)) {
          refuse(LocomotionFailure::Unreachable,
                 "target (" + fixed(r.x, 3) + ", " + fixed(r.y, 3) + ") is inside keep-out area '" +
                     k->name + "' (radius " + fixed(k->radius, 2) + " m, clearance " +
                     fixed(clearance_, 2) + " m) of " + map_.source);
          return;
        }
        const auto path = plan_path(map_, {c.x, c.y}, target, clearance_);
        if (!path) {
          refuse(LocomotionFailure::Blocked, "no path reaches (" + fixed(r.x, 3) + ", " +
                                                 fixed(r.y, 3) + ") around the keep-out areas of " +
                                                 map_.source);
          return;
        }
        for (std::size_t i = 0; i < path->size(); ++i) {
          const bool last = i + 1 == path->size();
          const auto leg =
              plan_go_to(left, right, (*path)[i].x(), (*path)[i].y(),
                         last && r.heading_rad.has_value(), r.heading_rad.value_or(0), limits);
          for (const auto& p : leg) (p.side == Side::Left ? left : right) = p.to;
          plan.insert(plan.end(), leg.begin(), leg.end());
        }
        if (path->size() > 1)
          log().info("go-to around the keep-out areas: {} corners", path->size() - 1);
        break;
      }
      case LocomotionRequest::Stop:
        if (status_ == MotionStatus::Running) {
          pending_.clear();
          if (started_) replan(closing_step(), std::max(time_, ready_until_));
          planned_ = true;
          stopping_ = true;
        } else if (status_ != MotionStatus::Failed) {
          status_ = MotionStatus::Stopped;
        }
        log().info("stop requested at {:.2f} s", time_);
        return;
    }
    if (status_ == MotionStatus::Failed && failure_.reason == LocomotionFailure::Fell) {
      throw std::invalid_argument("lipm_walk: the robot has fallen; set it upright first");
    }
    const double period = r.step_period_s.value_or(single_ + double_);
    ss_now_ = std::max(0.1, period * single_ / (single_ + double_));
    ds_now_ = std::max(0.02, period - ss_now_);
    failure_ = {};
    stopping_ = false;
    status_ = MotionStatus::Running;
    pending_ = std::move(plan);
    planned_ = false;  // timed at the next update, when the walker knows the time
  }

  JointCommand update(const sdk::JointState& state, const sdk::SensorReadings& sensors, double dt,
                      const std::vector<std::string>& joint_names) override {
    if (!(std::isfinite(dt) && dt >= 0)) {
      throw std::invalid_argument("lipm_walk: update with dt " + std::to_string(dt));
    }
    map_joints(joint_names);
    if (status_ == MotionStatus::Idle) return {};
    if (state.position.size() != static_cast<Eigen::Index>(joint_names.size())) {
      throw std::invalid_argument("lipm_walk: joint state has " +
                                  std::to_string(state.position.size()) + " positions for " +
                                  std::to_string(joint_names.size()) + " joints");
    }
    if (!started_ && status_ != MotionStatus::Running) return {};
    if (!started_) begin(state, sensors);
    time_ += dt;
    sense(sensors, dt);
    if (status_ == MotionStatus::Failed && failure_.reason == LocomotionFailure::Fell) {
      return hold(joint_names);
    }
    if (!planned_) {
      replan(pending_, std::max(time_, ready_until_));
      planned_ = true;
    }
    advance_com();
    land_feet();
    const Eigen::VectorXd q = posture();
    if (status_ == MotionStatus::Running && time_ >= end_ + settle_) {
      status_ = stopping_ ? MotionStatus::Stopped : MotionStatus::Completed;
      log().info("{} at {:.2f} s; odometry ({:.3f}, {:.3f}, {:.1f}°)",
                 stopping_ ? "stopped" : "completed", time_, odometry().x, odometry().y,
                 odometry().theta * 180 / kPi);
    }
    return command_for(q, joint_names);
  }

  MotionStatus status() const override { return status_; }

  sdk::Pose2D odometry() const override {
    const FootPose c = middle(left_, right_);
    return {c.x, c.y, c.theta, 1.0 / (1.0 + drift_per_m_ * walked_ + drift_per_rad_ * turned_)};
  }

  sdk::LocomotionState state() const override {
    sdk::LocomotionState s;
    s.phase = phase();
    for (const auto& st : steps_) {
      if (st.start + st.ds + st.ss <= time_) continue;
      sdk::Footstep f;
      f.side = st.side == Side::Left ? sdk::Footstep::Left : sdk::Footstep::Right;
      f.x = st.to.x;
      f.y = st.to.y;
      f.theta = st.to.theta;
      f.land_s = st.start + st.ds + st.ss;
      s.footsteps.push_back(f);
    }
    s.zmp_planned = zmp_ref(time_);
    s.zmp_measured = zmp_measured_;
    s.com = Eigen::Vector3d(cx_[0], cy_[0], com_height_);
    return s;
  }

  LocomotionFailure failure() const override {
    return status_ == MotionStatus::Failed ? failure_ : LocomotionFailure{};
  }

 private:
  struct Step {
    Side side;          // the swinging foot
    FootPose from, to;  // of the swinging foot
    Eigen::Vector2d zmp_from, support;
    double start, ds, ss;  // double support begins at `start`, then the swing
  };

  // A stop mid-swing: after the swing foot lands, the other one steps beside it, so that the
  // CoM has a step's time to come to rest over both feet.
  std::vector<Placement> closing_step() const {
    const auto k = current_step();
    if (!k) return {};
    const Step& s = steps_[*k];
    const Side stance = other(s.side);
    const FootPose& now = stance == Side::Left ? left_ : right_;
    const FootPose beside =
        offset(s.to, 0, stance == Side::Left ? limits_.separation_m : -limits_.separation_m);
    if (std::hypot(beside.x - now.x, beside.y - now.y) < 1e-3 &&
        std::abs(wrap_angle(beside.theta - now.theta)) < 1e-3) {
      return {};
    }
    return {{stance, beside}};
  }

  // A request that cannot be met: the walk in progress comes to a stand, and the walker
  // says why (the command server's 551).
  void refuse(LocomotionFailure::Reason reason, const std::string& detail) {
    log().warn("{}: {}", sdk::to_string(reason), detail);
    if (status_ == MotionStatus::Running && started_) {
      pending_.clear();
      replan(closing_step(), std::max(time_, ready_until_));
      planned_ = true;
    }
    failure_ = {reason, detail};
    status_ = MotionStatus::Failed;
  }

  void load_map(const sdk::ComponentContext& context, const std::string& name) {
    if (name.empty()) return;
    try {
      map_ = load_keepout_map(sdk::find_data_file(name, context));
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("lipm_walk: parameter 'map': ") + e.what());
    }
    log().info("keep-out map {}: {} circles", map_.source, map_.circles.size());
  }

  // The model with the trunk's links (1 + e) and the legs' (1 - e) times their URDF mass.
  std::string perturb_masses(const std::string& xml) const {
    std::string out = xml;
    std::size_t at = 0;
    while ((at = out.find("<link", at)) != std::string::npos) {
      const std::size_t tag_end = out.find('>', at);
      if (tag_end == std::string::npos) break;
      if (out[tag_end - 1] == '/') {  // <link name="..."/>: a frame without mass
        at = tag_end;
        continue;
      }
      const std::size_t name_at = out.find("name=\"", at);
      const std::size_t end = out.find("</link>", at);
      if (name_at == std::string::npos || name_at > tag_end || end == std::string::npos) break;
      const std::size_t name_end = out.find('"', name_at + 6);
      const std::string name = out.substr(name_at + 6, name_end - name_at - 6);
      const std::size_t mass = out.find("<mass", at);
      if (mass != std::string::npos && mass < end) {
        const std::size_t v = out.find("value=\"", mass) + 7;
        const std::size_t v_end = out.find('"', v);
        const double m = std::stod(out.substr(v, v_end - v));
        const auto chain = model_->chain(name);
        const bool leg =
            !chain.empty() && (std::find(legs_.begin(), legs_.end(), chain.front()) != legs_.end());
        const double scaled = m * (leg ? 1 - mass_error_ : 1 + mass_error_);
        out.replace(v, v_end - v, fixed(scaled, 9));
      }
      at = end;
    }
    return out;
  }

  void load_model(const sdk::ComponentContext& context) {
    std::string xml;
    if (auto* plant = context.peer<sdk::Plant>("plant")) xml = plant->robot_description();
    try {
      model_ = xml.empty()
                   ? sdk::RobotModel::from_urdf_file(sdk::find_data_file(model_param_, context))
                   : sdk::RobotModel::from_urdf_string(xml, "the plant's robot description");
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("lipm_walk: parameter 'model': ") + e.what());
    }
    find_legs();
    if (mass_error_ != 0) {
      if (xml.empty()) {
        xml = sdk::read_data_file(sdk::find_data_file(model_param_, context), 64 << 20);
      }
      model_ = sdk::RobotModel::from_urdf_string(perturb_masses(xml), "the perturbed model");
      find_legs();
      log().warn(
          "the controller's model masses are perturbed: trunk x{:.3f}, legs x{:.3f} ({:.3f} kg)",
          1 + mass_error_, 1 - mass_error_, model_->total_mass());
    }
  }

  void find_legs() {
    for (const auto* sole : {&left_sole_, &right_sole_}) {
      if (!model_->has_link(*sole)) {
        throw std::runtime_error("lipm_walk: the model '" + model_->name() +
                                 "' has no sole frame '" + *sole + "'");
      }
    }
    left_chain_ = model_->chain(left_sole_);
    right_chain_ = model_->chain(right_sole_);
    if (left_chain_.size() != 6 || right_chain_.size() != 6) {
      throw std::runtime_error("lipm_walk: each leg needs 6 joints from the root to its sole; '" +
                               left_sole_ + "' has " + std::to_string(left_chain_.size()) + ", '" +
                               right_sole_ + "' " + std::to_string(right_chain_.size()));
    }
    legs_ = left_chain_;
    legs_.insert(legs_.end(), right_chain_.begin(), right_chain_.end());
    q_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model_->dof()));
    // Which foot each contact frame of the model belongs to, and where in the sole frame.
    const Eigen::Isometry3d ls = model_->link_pose(q_, left_sole_);
    const Eigen::Isometry3d rs = model_->link_pose(q_, right_sole_);
    for (const auto& link : model_->link_names()) {
      if (link == left_sole_ || link == right_sole_ || model_->chain(link).empty()) continue;
      const auto last = model_->chain(link).back();
      const Eigen::Isometry3d p = model_->link_pose(q_, link);
      if (last == left_chain_.back() && std::abs((ls.inverse() * p).translation().z()) < 1e-6) {
        corners_[link] = {Side::Left, (ls.inverse() * p).translation().head<2>()};
      } else if (last == right_chain_.back() &&
                 std::abs((rs.inverse() * p).translation().z()) < 1e-6) {
        corners_[link] = {Side::Right, (rs.inverse() * p).translation().head<2>()};
      }
    }
  }

  void map_joints(const std::vector<std::string>& names) {
    if (names == plant_names_) return;
    plant_names_ = names;
    plant_index_.assign(model_->dof(), std::nullopt);
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (auto j = model_->joint_index(names[i])) plant_index_[*j] = i;
    }
    for (std::size_t j : legs_) {
      if (!plant_index_[j]) {
        throw std::runtime_error("lipm_walk: the plant has no joint '" + model_->joint_names()[j] +
                                 "' of the model's legs");
      }
    }
  }

  // The first update: the walker takes the posture it finds and its gravity.
  void begin(const sdk::JointState& state, const sdk::SensorReadings& sensors) {
    for (std::size_t j = 0; j < model_->dof(); ++j) {
      if (plant_index_[j])
        q_[static_cast<Eigen::Index>(j)] =
            state.position[static_cast<Eigen::Index>(*plant_index_[j])];
    }
    q_start_ = q_;
    gravity_ = gravity_param_;
    if (gravity_ <= 0) gravity_ = sensors.imu ? sensors.imu->linear_acceleration.norm() : 9.81;
    if (!(gravity_ > 0.1 && gravity_ < 100)) gravity_ = 9.81;
    preview_.emplace(preview_period_, com_height_, gravity_, preview_s_);
    future_.assign(preview_->horizon(), 0.0);
    future_y_.assign(preview_->horizon(), 0.0);
    total_mass_ = model_->total_mass();
    // The odometry frame: the middle of the feet, facing where they face.
    left_ = foot_at({0, 0, 0}, Side::Left, limits_.separation_m);
    right_ = foot_at({0, 0, 0}, Side::Right, limits_.separation_m);
    cx_ = Eigen::Vector3d::Zero();
    cy_ = Eigen::Vector3d::Zero();
    sample_time_ = 0;
    ready_until_ = ready_;
    started_ = true;
    log().info(
        "walking on g = {:.2f} m/s², CoM at {:.3f} m, preview {} samples ({} Riccati "
        "iterations, {:.1f} % of the gains' weight)",
        gravity_, com_height_, preview_->horizon(), preview_->iterations(),
        100 * preview_->captured());
  }

  // Keeps the steps under way at `from`, drops the rest, and times `plan` after them.
  void replan(const std::vector<Placement>& plan, double from) {
    double t = from;
    std::vector<Step> kept;
    for (const auto& s : steps_) {
      if (s.start <= time_) {
        kept.push_back(s);
        t = std::max(t, s.start + s.ds + s.ss);
      }
    }
    const Eigen::Vector2d zmp_now = zmp_ref(t);
    const bool standing = kept.empty() || t > end_ + 1e-9;
    steps_ = std::move(kept);
    FootPose left = left_, right = right_;
    for (const auto& s : steps_) (s.side == Side::Left ? left : right) = s.to;
    Eigen::Vector2d zmp = zmp_now;
    bool first = standing;
    for (const auto& p : plan) {
      Step s;
      s.side = p.side;
      s.from = p.side == Side::Left ? left : right;
      s.to = p.to;
      // The ZMP sits inward of the support sole's centre: less sway, less hip-roll torque.
      const FootPose support = offset(p.side == Side::Left ? right : left, 0,
                                      p.side == Side::Left ? zmp_inward_ : -zmp_inward_);
      s.support = {support.x, support.y};
      s.zmp_from = zmp;
      s.start = t;
      s.ds = first ? std::max(start_, ds_now_) : ds_now_;
      s.ss = ss_now_;
      first = false;
      t += s.ds + s.ss;
      (p.side == Side::Left ? left : right) = p.to;
      zmp = s.support;
      steps_.push_back(s);
    }
    final_zmp_from_ = zmp;
    const FootPose c = middle(left, right);
    final_zmp_ = {c.x, c.y};
    final_start_ = t;
    end_ = t + std::max(start_, 2 * ds_now_);
  }

  std::optional<std::size_t> current_step() const {
    for (std::size_t k = 0; k < steps_.size(); ++k) {
      const Step& s = steps_[k];
      if (s.start <= time_ && time_ < s.start + s.ds + s.ss) return k;
    }
    return std::nullopt;
  }

  Eigen::Vector2d zmp_ref(double t) const {
    for (const auto& s : steps_) {
      if (t < s.start) return s.zmp_from;
      if (t < s.start + s.ds) {
        const double a = (t - s.start) / s.ds;
        return (1 - a) * s.zmp_from + a * s.support;
      }
      if (t < s.start + s.ds + s.ss) return s.support;
    }
    if (t <= final_start_) return final_zmp_from_;
    const double a = std::min(1.0, (t - final_start_) / std::max(1e-9, end_ - final_start_));
    return (1 - a) * final_zmp_from_ + a * final_zmp_;
  }

  // The cart-table state at time_: preview steps at each sample, exact in between.
  void advance_com() {
    const double t_ = preview_->period();
    while (sample_time_ + t_ <= time_ + 1e-12) {
      for (std::size_t j = 0; j < future_.size(); ++j) {
        const double t = sample_time_ + t_ * static_cast<double>(j + 1);
        // The plan's CoM is the cart-table's: the swing leg's own dynamics would move the
        // ZMP off the reference, so the reference the CoM follows is moved the other way.
        const Eigen::Vector2d p = zmp_ref(t) - swing_zmp_error(t);
        future_[j] = p.x();
        future_y_[j] = p.y();
      }
      ux_ = preview_->jerk(sx_, future_.data());
      uy_ = preview_->jerk(sy_, future_y_.data());
      sx_ = PreviewControl::advance(sx_, ux_, t_);
      sy_ = PreviewControl::advance(sy_, uy_, t_);
      sample_time_ += t_;
    }
    const double tau = time_ - sample_time_;
    cx_ = PreviewControl::advance(sx_, ux_, tau);
    cy_ = PreviewControl::advance(sy_, uy_, tau);
  }

  // Where the swinging foot's sole is at `t` (x, y, z), when a foot swings then.
  std::optional<Eigen::Vector3d> swing_at(double t) const {
    for (const auto& s : steps_) {
      const double phi = (t - s.start - s.ds) / s.ss;
      if (phi < 0 || phi >= 1) continue;
      const double h = lift_share_ > 0 ? smooth((phi - lift_share_) / (1 - 2 * lift_share_))
                                       : phi - std::sin(2 * kPi * phi) / (2 * kPi);
      return Eigen::Vector3d(s.from.x + h * (s.to.x - s.from.x), s.from.y + h * (s.to.y - s.from.y),
                             swing_height_ * (1 - std::cos(2 * kPi * phi)) / 2);
    }
    return std::nullopt;
  }

  // How far the swing leg's accelerations move the ZMP from the cart-table's: its mass
  // (`swing_mass_kg`, carried `swing_mass_height_m` above the sole) accelerates
  // horizontally below the CoM height, and vertically beside the support point.
  Eigen::Vector2d swing_zmp_error(double t) const {
    if (swing_mass_ <= 0) return Eigen::Vector2d::Zero();
    constexpr double h = 0.01;
    const auto a = swing_at(t - h), b = swing_at(t), c = swing_at(t + h);
    if (!a || !b || !c) return Eigen::Vector2d::Zero();
    const Eigen::Vector3d acc = (*a - 2 * *b + *c) / (h * h);
    const double z = b->z() + swing_mass_height_;
    const Eigen::Vector2d lever = b->head<2>() - zmp_ref(t);
    return swing_mass_ / (total_mass_ * gravity_) *
           (acc.head<2>() * (com_height_ - z) + acc.z() * lever);
  }

  // Steps whose swing has ended move their foot for good.
  void land_feet() {
    while (landed_ < steps_.size() &&
           steps_[landed_].start + steps_[landed_].ds + steps_[landed_].ss <= time_) {
      const Step& s = steps_[landed_];
      FootPose& f = s.side == Side::Left ? left_ : right_;
      const FootPose before = middle(left_, right_);
      f = s.to;
      const FootPose after = middle(left_, right_);
      walked_ += std::hypot(after.x - before.x, after.y - before.y);
      turned_ += std::abs(wrap_angle(after.theta - before.theta));
      ++landed_;
    }
    // Landed steps are history: the reference only looks ahead.
    steps_.erase(steps_.begin(), steps_.begin() + static_cast<std::ptrdiff_t>(landed_));
    landed_ = 0;
  }

  GaitPhase phase() const {
    if (status_ != MotionStatus::Running || !started_) return GaitPhase::Standing;
    if (auto k = current_step()) {
      const Step& s = steps_[*k];
      if (time_ < s.start + s.ds) return GaitPhase::DoubleSupport;
      return s.side == Side::Left ? GaitPhase::RightSupport : GaitPhase::LeftSupport;
    }
    return GaitPhase::DoubleSupport;
  }

  // The feet now: landed feet where they are, the swing foot on its way.
  void feet_now(Eigen::Isometry3d& left, Eigen::Isometry3d& right) const {
    FootPose l = left_, r = right_;
    double lz = 0, rz = 0;
    if (auto k = current_step()) {
      const Step& s = steps_[*k];
      const double phi = (time_ - s.start - s.ds) / s.ss;
      if (phi > 0) {
        // A cycloid (zero velocity at both ends); with lift_share the foot first rises,
        // then moves, then comes down onto the spot it is over.
        const double h = lift_share_ > 0 ? smooth((phi - lift_share_) / (1 - 2 * lift_share_))
                                         : phi - std::sin(2 * kPi * phi) / (2 * kPi);
        FootPose f;
        f.x = s.from.x + h * (s.to.x - s.from.x);
        f.y = s.from.y + h * (s.to.y - s.from.y);
        f.theta = s.from.theta + h * wrap_angle(s.to.theta - s.from.theta);
        const double z = swing_height_ * (1 - std::cos(2 * kPi * phi)) / 2;
        (s.side == Side::Left ? l : r) = f;
        (s.side == Side::Left ? lz : rz) = z;
      }
    }
    const auto iso = [](const FootPose& f, double z) {
      Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
      t.linear() = Eigen::AngleAxisd(f.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      t.translation() = Eigen::Vector3d(f.x, f.y, z);
      return t;
    };
    left = iso(l, lz);
    right = iso(r, rz);
  }

  // Joint angles for the plan at time_, with the stabiliser's ankle corrections.
  Eigen::VectorXd posture() {
    Eigen::Isometry3d lf, rf;
    feet_now(lf, rf);
    const double yaw_l = std::atan2(lf.linear()(1, 0), lf.linear()(0, 0));
    const double yaw_r = std::atan2(rf.linear()(1, 0), rf.linear()(0, 0));
    const double yaw = yaw_r + wrap_angle(yaw_l - yaw_r) / 2;
    Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
    base.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    if (have_imu_ && torso_gain_ > 0) {
      // The torso is tilted back against what the IMU measures (hip strategy).
      base.linear() = base.linear() *
                      Eigen::AngleAxisd(-torso_gain_ * pitch_, Eigen::Vector3d::UnitY()) *
                      Eigen::AngleAxisd(-torso_gain_ * roll_, Eigen::Vector3d::UnitX());
    }
    // The pelvis goes where the model's CoM (at the last posture) lands on the plan's.
    const Eigen::Vector3d com_in_base = model_->center_of_mass(q_);
    const Eigen::Vector3d com(cx_[0], cy_[0], com_height_);
    base.translation() = com - base.linear() * com_in_base;
    solve_leg(left_chain_, left_sole_, base.inverse() * lf);
    solve_leg(right_chain_, right_sole_, base.inverse() * rf);
    Eigen::VectorXd q = q_;
    stabilise(q);
    compensate_hip_roll(q);
    if (time_ < ready_until_) {
      const double s = smooth(time_ / std::max(1e-9, ready_until_));
      q = q_start_ + s * (q - q_start_);
    }
    return model_->clamp(q);
  }

  void solve_leg(const std::vector<std::size_t>& chain, const std::string& sole,
                 const Eigen::Isometry3d& target) {
    constexpr double kLambda = 1e-3;
    for (int it = 0; it < 6; ++it) {
      const Eigen::Isometry3d have = model_->link_pose(q_, sole);
      Eigen::Matrix<double, 6, 1> e;
      e.head<3>() = target.translation() - have.translation();
      e.tail<3>() = rotation_error(target.linear(), have.linear());
      if (e.norm() < 1e-5) break;  // 10 µm and 10 µrad
      const sdk::Jacobian jf = model_->jacobian(q_, sole);
      Eigen::Matrix<double, 6, 6> j;
      for (int c = 0; c < 6; ++c)
        j.col(c) = jf.col(static_cast<Eigen::Index>(chain[static_cast<std::size_t>(c)]));
      const Eigen::Matrix<double, 6, 6> jjt =
          j * j.transpose() + kLambda * kLambda * Eigen::Matrix<double, 6, 6>::Identity();
      const Eigen::Matrix<double, 6, 1> dq = j.transpose() * jjt.ldlt().solve(e);
      for (int c = 0; c < 6; ++c) {
        auto k = static_cast<Eigen::Index>(chain[static_cast<std::size_t>(c)]);
        const auto& lim = model_->joint_limits()[chain[static_cast<std::size_t>(c)]];
        q_[k] = std::clamp(q_[k] + dq[c], lim.lower, lim.upper);
      }
    }
  }

  // The stance hip's roll servo gives under the body's weight and the pelvis droops to the
  // swing side, which then stubs its toe: the stance hip is asked for a little more.
  void compensate_hip_roll(Eigen::VectorXd& q) const {
    const auto k = current_step();
    if (!k || hip_roll_comp_ <= 0) return;
    const Step& s = steps_[*k];
    const double phi = (time_ - s.start - s.ds) / s.ss;
    if (phi <= 0 || phi >= 1) return;
    const double envelope = std::min({1.0, phi / 0.15, (1 - phi) / 0.15});
    const bool right_stance = s.side == Side::Left;
    const auto& chain = right_stance ? right_chain_ : left_chain_;
    // The servo gives in proportion to the load it carries: on the Moon a sixth of Earth's.
    const double comp = hip_roll_comp_ * gravity_ / 9.81;
    q[static_cast<Eigen::Index>(chain[1])] += (right_stance ? -1 : 1) * comp * envelope;
  }

  // IMU attitude and sole CoP feedback on the ankles of the feet on the ground.
  void stabilise(Eigen::VectorXd& q) const {
    if (!have_imu_) return;
    Eigen::Vector2d cop_error = Eigen::Vector2d::Zero();
    if (zmp_measured_) cop_error = *zmp_measured_ - zmp_ref(time_);
    const FootPose c = middle(left_, right_);
    // CoP error in the robot's frame: x forward, y left.
    const double ex = std::cos(c.theta) * cop_error.x() + std::sin(c.theta) * cop_error.y();
    const double ey = -std::sin(c.theta) * cop_error.x() + std::cos(c.theta) * cop_error.y();
    const double pitch =
        attitude_gain_ * (pitch_ + attitude_damping_ * pitch_rate_) - cop_gain_ * ex;
    const double roll = attitude_gain_ * (roll_ + attitude_damping_ * roll_rate_) + cop_gain_ * ey;
    const GaitPhase p = phase();
    // Toes down (ankle pitch +) moves the CoP forward; the right edge down (ankle roll +)
    // moves it right: both push the body back up against a forward or rightward tilt.
    const auto apply = [&](const std::vector<std::size_t>& chain) {
      q[static_cast<Eigen::Index>(chain[4])] += pitch;
      q[static_cast<Eigen::Index>(chain[5])] += roll;
    };
    if (p != GaitPhase::RightSupport) apply(left_chain_);
    if (p != GaitPhase::LeftSupport) apply(right_chain_);
  }

  void sense(const sdk::SensorReadings& sensors, double dt) {
    if (sensors.imu) {
      const Eigen::Vector3d& a = sensors.imu->linear_acceleration;
      const Eigen::Vector3d& w = sensors.imu->angular_velocity;
      const double roll_acc = std::atan2(a.y(), a.z());
      const double pitch_acc = std::atan2(-a.x(), a.z());
      if (!have_imu_) {
        roll_ = roll_acc;
        pitch_ = pitch_acc;
        have_imu_ = true;
      }
      // Walking accelerates the pelvis sideways by a good fraction of g (most of it on the
      // Moon), so the accelerometer only corrects the gyro's integral slowly.
      const double alpha = 5.0 / (5.0 + dt);
      roll_rate_ = w.x();
      pitch_rate_ = w.y();
      roll_ = alpha * (roll_ + w.x() * dt) + (1 - alpha) * roll_acc;
      pitch_ = alpha * (pitch_ + w.y() * dt) + (1 - alpha) * pitch_acc;
      if ((std::abs(roll_) > kFallTiltRad || std::abs(pitch_) > kFallTiltRad) &&
          failure_.reason != LocomotionFailure::Fell) {
        failure_ = {LocomotionFailure::Fell, "torso tilted by roll " +
                                                 std::to_string(roll_ * 180 / kPi) + "°, pitch " +
                                                 std::to_string(pitch_ * 180 / kPi) + "°"};
        status_ = MotionStatus::Failed;
        log().error("fell: {}", failure_.detail);
      }
    }
    // The measured ZMP: the sole switches' forces at their places on the planned feet.
    double force = 0;
    Eigen::Vector2d moment = Eigen::Vector2d::Zero();
    for (const auto& c : sensors.contacts) {
      auto it = corners_.find(c.name);
      if (it == corners_.end() || !c.in_contact || !(c.normal_force_n > 0)) continue;
      const FootPose& f = it->second.side == Side::Left ? left_ : right_;
      const FootPose p = offset(f, it->second.at.x(), it->second.at.y());
      moment += c.normal_force_n * Eigen::Vector2d(p.x, p.y);
      force += c.normal_force_n;
    }
    zmp_measured_.reset();
    if (force > 1e-6) zmp_measured_ = moment / force;
  }

  JointCommand hold(const std::vector<std::string>& names) { return command_for(q_, names); }

  JointCommand command_for(const Eigen::VectorXd& q, const std::vector<std::string>&) const {
    JointCommand cmd;
    for (std::size_t j : legs_) {
      const double v = q[static_cast<Eigen::Index>(j)];
      if (std::isfinite(v)) cmd.add(*plant_index_[j], JointMode::Position, v);
    }
    return cmd;
  }

  struct Corner {
    Side side;
    Eigen::Vector2d at;  // in the sole frame
  };

  // Parameters.
  std::string model_param_, left_sole_, right_sole_;
  double gravity_param_ = 0, com_height_ = 0.28;
  StepLimits limits_;
  double zmp_inward_ = 0.005, hip_roll_comp_ = 0.015;
  double single_ = 0.7, double_ = 0.1, start_ = 0.8, settle_ = 0.6, ready_ = 1.0;
  double lift_share_ = 0;
  double swing_height_ = 0.04, preview_s_ = 1.6, preview_period_ = 0.01;
  double torso_gain_ = 0.3;
  double attitude_gain_ = 0.0, attitude_damping_ = 0.05, cop_gain_ = 0;
  double drift_per_m_ = 0.05, drift_per_rad_ = 0.02;
  double clearance_ = 0.15, mass_error_ = 0;
  double swing_mass_ = 0.75, swing_mass_height_ = 0.08;
  KeepOutMap map_;

  // The model.
  std::optional<sdk::RobotModel> model_;
  std::vector<std::size_t> left_chain_, right_chain_, legs_;
  std::map<std::string, Corner> corners_;
  std::vector<std::string> plant_names_;
  std::vector<std::optional<std::size_t>> plant_index_;

  // The walk.
  MotionStatus status_ = MotionStatus::Idle;
  LocomotionFailure failure_;
  bool started_ = false, planned_ = true, stopping_ = false;
  std::vector<Placement> pending_;
  double ss_now_ = 0.7, ds_now_ = 0.1;
  double time_ = 0, ready_until_ = 0, gravity_ = 9.81;
  std::vector<Step> steps_;
  std::size_t landed_ = 0;
  Eigen::Vector2d final_zmp_from_ = Eigen::Vector2d::Zero(), final_zmp_ = Eigen::Vector2d::Zero();
  double final_start_ = 0, end_ = 0;
  FootPose left_, right_;
  double walked_ = 0, turned_ = 0;
  std::optional<PreviewControl> preview_;
  std::vector<double> future_, future_y_;
  double total_mass_ = 1;
  Eigen::Vector3d sx_ = Eigen::Vector3d::Zero(), sy_ = Eigen::Vector3d::Zero();  // at sample_time_
  Eigen::Vector3d cx_ = Eigen::Vector3d::Zero(), cy_ = Eigen::Vector3d::Zero();  // at time_
  double ux_ = 0, uy_ = 0, sample_time_ = 0;
  Eigen::VectorXd q_, q_start_;

  // What the robot senses.
  bool have_imu_ = false;
  double roll_ = 0, pitch_ = 0, roll_rate_ = 0, pitch_rate_ = 0;
  std::optional<Eigen::Vector2d> zmp_measured_;
};

}  // namespace rhr::lipm

RHR_REGISTER_COMPONENT(rhr::lipm::LipmWalk, lipm_walk, "1.0.0")
