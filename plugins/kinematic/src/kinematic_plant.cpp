// A plant without dynamics: joints follow their commands at up to their velocity limits
// and never leave their position limits. Fast and exact, for tests that need no physics.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/paths.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/plugin.hpp"

#include <spdlog/spdlog.h>

namespace rhr::plugins {

class KinematicPlant : public sdk::Plant {
 public:
  static std::vector<sdk::ParamSpec> parameters() {
    return {
        sdk::ParamSpec::text("model", "hoap3/hoap3.urdf")
            .describe("URDF file: absolute, relative to the graph, or in the model path"),
        sdk::ParamSpec::vector("initial", {})
            .describe("initial joint angles in joint order (rad); empty: zero, clamped into "
                      "the limits"),
        sdk::ParamSpec::real("speed_scale", 1.0)
            .range(1e-3, 10)
            .describe("fraction of each joint's velocity limit used to reach position targets"),
    };
  }

  /// What configure() refuses: the model file (found, a regular file, a URDF whose joints
  /// all have velocity and effort limits) and an `initial` of the wrong length.
  static void validate(const sdk::Params& params, sdk::ValidationContext& v) {
    std::filesystem::path path;
    std::string description;
    sdk::RobotModel model;
    try {
      model = load_model(params, v.component, path, description);
    } catch (const std::exception& e) {
      v.error("model", e.what());
      return;
    }
    const std::string problem = initial_problem(params, model.dof());
    if (!problem.empty()) v.error("initial", problem);
  }

  void configure(const sdk::ComponentContext& ctx, const sdk::Params& params) override {
    Plant::configure(ctx, params);
    std::filesystem::path path;
    model_ = load_model(params, ctx, path, description_);
    const std::size_t n = model_.dof();
    if (const std::string problem = initial_problem(params, n); !problem.empty()) {
      throw std::invalid_argument(problem);
    }
    const auto& initial = params.get_vector("initial");
    q_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
    if (!initial.empty()) {
      q_ = Eigen::Map<const Eigen::VectorXd>(initial.data(), static_cast<Eigen::Index>(n));
    }
    q_ = model_.clamp(q_);
    qd_ = Eigen::VectorXd::Zero(q_.size());
    target_ = q_;
    mode_.assign(n, sdk::JointMode::Position);
    speed_scale_ = params.get_double("speed_scale");
    time_ = 0;
    log().info("{} joints from {}", n, path.string());
  }

  std::uint32_t capabilities() const override { return 0; }

  static constexpr std::uintmax_t kMaxModelBytes = 16u << 20;

  // The model the parameters name, with its path and text.
  static sdk::RobotModel load_model(const sdk::Params& params, const sdk::ComponentContext& ctx,
                                    std::filesystem::path& path, std::string& description) {
    path = sdk::find_data_file(params.get_string("model"), ctx);
    try {
      description = sdk::read_data_file(path, kMaxModelBytes);
    } catch (const sdk::DataFileError& e) {
      throw std::invalid_argument(std::string(e.what()) + " (the robot model)");
    }
    auto model = sdk::RobotModel::from_urdf_string(description, path.string());
    for (const auto& lim : model.joint_limits()) {
      if (!(lim.velocity > 0) || !(lim.effort > 0)) {
        throw std::invalid_argument(path.string() +
                                    ": every joint needs positive velocity and effort limits");
      }
    }
    return model;
  }

  static std::string initial_problem(const sdk::Params& params, std::size_t dof) {
    const auto& initial = params.get_vector("initial");
    if (initial.empty() || initial.size() == dof) return {};
    return "'initial' has " + std::to_string(initial.size()) + " angles; the model has " +
           std::to_string(dof) + " joints";
  }
  std::string robot_description() const override { return description_; }
  const std::vector<std::string>& joint_names() const override { return model_.joint_names(); }
  std::vector<sdk::JointLimits> joint_limits() const override { return model_.joint_limits(); }

  sdk::JointState joint_state() const override {
    sdk::JointState s;
    s.time_s = time_;
    s.position = q_;
    s.velocity = qd_;
    s.effort = Eigen::VectorXd::Zero(q_.size());
    return s;
  }

  sdk::CommandReport command(const sdk::JointCommand& cmd) override {
    if (cmd.modes.size() != cmd.joints.size() ||
        static_cast<std::size_t>(cmd.values.size()) != cmd.joints.size()) {
      throw std::invalid_argument("joint command has mismatched lengths");
    }
    const auto& limits = model_.joint_limits();
    // Check everything before applying anything.
    for (std::size_t k = 0; k < cmd.joints.size(); ++k) {
      if (cmd.joints[k] >= model_.dof()) {
        throw std::out_of_range("joint index " + std::to_string(cmd.joints[k]) +
                                " is out of range (" + std::to_string(model_.dof()) + " joints)");
      }
      if (cmd.modes[k] == sdk::JointMode::Torque || cmd.modes[k] == sdk::JointMode::Passive) {
        throw sdk::Unsupported(std::string("the kinematic plant has no ") +
                               sdk::to_string(cmd.modes[k]) + " mode (joint '" +
                               model_.joint_names()[cmd.joints[k]] + "')");
      }
      if (!std::isfinite(cmd.values[static_cast<Eigen::Index>(k)])) {
        throw std::invalid_argument("joint '" + model_.joint_names()[cmd.joints[k]] +
                                    "': command value is not finite");
      }
    }
    sdk::CommandReport report;
    for (std::size_t k = 0; k < cmd.joints.size(); ++k) {
      const std::size_t j = cmd.joints[k];
      const auto i = static_cast<Eigen::Index>(j);
      double v = cmd.values[static_cast<Eigen::Index>(k)];
      double clamped = v;
      if (cmd.modes[k] == sdk::JointMode::Position) {
        clamped = std::clamp(v, limits[j].lower, limits[j].upper);
        target_[i] = clamped;
      } else {
        clamped = std::clamp(v, -limits[j].velocity, limits[j].velocity);
        qd_[i] = clamped;
      }
      mode_[j] = cmd.modes[k];
      if (clamped != v) report.clamped.push_back(j);
    }
    return report;
  }

  void step(double dt) override {
    if (!std::isfinite(dt) || dt < 0) {
      throw std::invalid_argument("step: dt must be finite and >= 0, got " + std::to_string(dt));
    }
    const auto& limits = model_.joint_limits();
    for (std::size_t j = 0; j < model_.dof(); ++j) {
      const auto i = static_cast<Eigen::Index>(j);
      if (mode_[j] == sdk::JointMode::Position) {
        const double max_step = limits[j].velocity * speed_scale_ * dt;
        const double delta = std::clamp(target_[i] - q_[i], -max_step, max_step);
        q_[i] += delta;
        qd_[i] = dt > 0 ? delta / dt : 0;
      } else {
        const double next = std::clamp(q_[i] + qd_[i] * dt, limits[j].lower, limits[j].upper);
        if (next == limits[j].lower || next == limits[j].upper) qd_[i] = 0;
        q_[i] = next;
      }
    }
    time_ += dt;
  }

  double time_s() const override { return time_; }

  sdk::SensorReadings sensors() const override {
    sdk::SensorReadings r;
    r.time_s = time_;
    r.encoders = q_;
    return r;
  }

  sdk::GroundTruth ground_truth() const override {
    sdk::GroundTruth g;
    g.time_s = time_;
    return g;
  }

  Eigen::Isometry3d ground_truth_link_pose(const std::string& link) const override {
    return model_.link_pose(q_, link);
  }

 private:
  sdk::RobotModel model_ = sdk::RobotModel::from_urdf_string(
      "<robot name='none'><link name='base'/></robot>", "empty model");
  std::string description_;
  Eigen::VectorXd q_, qd_, target_;
  std::vector<sdk::JointMode> mode_;
  double speed_scale_ = 1;
  double time_ = 0;
};

}  // namespace rhr::plugins

RHR_REGISTER_COMPONENT(rhr::plugins::KinematicPlant, kinematic, RHR_PLUGIN_VERSION)
