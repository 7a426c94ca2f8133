// A single pendulum as an rhr plant: one joint "swing" under gravity, driven by a PD
// position servo, a velocity servo, a torque, or nothing at all (passive).
#include <algorithm>
#include <cmath>

#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/plugin.hpp"

class PendulumPlant : public rhr::sdk::Plant {
 public:
  static std::vector<rhr::sdk::ParamSpec> parameters() {
    using rhr::sdk::ParamSpec;
    return {
        ParamSpec::real("length", 0.3).range(0.01, 10).in("m").describe("pivot to bob"),
        ParamSpec::real("mass", 0.5).range(0.001, 100).in("kg").describe("bob mass"),
        ParamSpec::real("gravity", 9.81).range(0, 100).in("m/s^2").describe("gravity"),
        ParamSpec::real("damping", 0.01).range(0, 10).in("N m s").describe("joint friction"),
    };
  }

  void configure(const rhr::sdk::ComponentContext& ctx, const rhr::sdk::Params& p) override {
    Plant::configure(ctx, p);
    length_ = p.get_double("length");
    mass_ = p.get_double("mass");
    gravity_ = p.get_double("gravity");
    damping_ = p.get_double("damping");
    limits_ = {-1.5, 1.5, 8.0, 2.0 * mass_ * gravity_ * length_};
  }

  std::uint32_t capabilities() const override { return kDynamics | kTorqueMode | kPassiveMode; }
  std::string robot_description() const override {
    return "<robot name='pendulum'><link name='pivot'/><link name='bob'/>"
           "<joint name='swing' type='revolute'><parent link='pivot'/><child link='bob'/>"
           "<axis xyz='0 1 0'/><limit lower='-1.5' upper='1.5' velocity='8' effort='10'/>"
           "</joint></robot>";
  }
  const std::vector<std::string>& joint_names() const override { return names_; }
  std::vector<rhr::sdk::JointLimits> joint_limits() const override { return {limits_}; }

  rhr::sdk::JointState joint_state() const override {
    rhr::sdk::JointState s;
    s.time_s = time_;
    s.position = Eigen::VectorXd::Constant(1, q_);
    s.velocity = Eigen::VectorXd::Constant(1, qd_);
    s.effort = Eigen::VectorXd::Constant(1, tau_);
    return s;
  }

  rhr::sdk::CommandReport command(const rhr::sdk::JointCommand& c) override {
    for (std::size_t k = 0; k < c.size(); ++k) {  // validate all before applying any
      if (c.joints[k] != 0) throw std::out_of_range("the pendulum has one joint (index 0)");
      if (!std::isfinite(c.values[static_cast<Eigen::Index>(k)])) {
        throw std::invalid_argument("command value is not finite");
      }
    }
    rhr::sdk::CommandReport report;
    for (std::size_t k = 0; k < c.size(); ++k) {
      const double v = c.values[static_cast<Eigen::Index>(k)];
      double bounded = v;
      switch (c.modes[k]) {
        case rhr::sdk::JointMode::Position:
          bounded = std::clamp(v, limits_.lower, limits_.upper);
          break;
        case rhr::sdk::JointMode::Velocity:
          bounded = std::clamp(v, -limits_.velocity, limits_.velocity);
          break;
        case rhr::sdk::JointMode::Torque:
          bounded = std::clamp(v, -limits_.effort, limits_.effort);
          break;
        case rhr::sdk::JointMode::Passive:
          break;
      }
      mode_ = c.modes[k];
      target_ = bounded;
      if (bounded != v) report.clamped.push_back(0);
    }
    return report;
  }

  void step(double dt) override {
    if (!std::isfinite(dt) || dt < 0) throw std::invalid_argument("dt must be finite and >= 0");
    const double inertia = mass_ * length_ * length_;
    // Sub-steps of at most 1 ms keep the explicit servo stable.
    const int n = std::max(1, static_cast<int>(std::ceil(dt / 1e-3)));
    const double h = dt / n;
    for (int i = 0; i < n; ++i) {
      double tau = 0;
      if (mode_ == rhr::sdk::JointMode::Position) {
        tau = 40 * inertia * 100 * (target_ - q_) - 2 * std::sqrt(40 * 100) * inertia * qd_ +
              mass_ * gravity_ * length_ * std::sin(q_);
      } else if (mode_ == rhr::sdk::JointMode::Velocity) {
        tau = 50 * inertia * (target_ - qd_) + mass_ * gravity_ * length_ * std::sin(q_);
      } else if (mode_ == rhr::sdk::JointMode::Torque) {
        tau = target_;
      }
      tau_ = std::clamp(tau, -limits_.effort, limits_.effort);
      const double qdd =
          (tau_ - mass_ * gravity_ * length_ * std::sin(q_) - damping_ * qd_) / inertia;
      qd_ += qdd * h;
      q_ += qd_ * h;
      if (q_ < limits_.lower || q_ > limits_.upper) {  // a hard stop at each limit
        q_ = std::clamp(q_, limits_.lower, limits_.upper);
        qd_ = 0;
      }
    }
    time_ += dt;
  }

  double time_s() const override { return time_; }

  rhr::sdk::SensorReadings sensors() const override {
    rhr::sdk::SensorReadings r;
    r.time_s = time_;
    r.encoders = Eigen::VectorXd::Constant(1, q_);
    return r;
  }

  rhr::sdk::GroundTruth ground_truth() const override {
    rhr::sdk::GroundTruth g;
    g.time_s = time_;
    return g;
  }

  Eigen::Isometry3d ground_truth_link_pose(const std::string& link) const override {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    if (link == "pivot") return pose;
    if (link != "bob") throw std::out_of_range("the pendulum has no link '" + link + "'");
    pose.rotate(Eigen::AngleAxisd(q_, Eigen::Vector3d::UnitY()));
    pose.translate(Eigen::Vector3d(0, 0, -length_));
    return pose;
  }

 private:
  std::vector<std::string> names_ = {"swing"};
  rhr::sdk::JointLimits limits_;
  rhr::sdk::JointMode mode_ = rhr::sdk::JointMode::Position;
  double length_ = 0.3, mass_ = 0.5, gravity_ = 9.81, damping_ = 0.01;
  double q_ = 0, qd_ = 0, tau_ = 0, target_ = 0, time_ = 0;
};

RHR_REGISTER_COMPONENT(PendulumPlant, pendulum, RHR_PLUGIN_VERSION)
