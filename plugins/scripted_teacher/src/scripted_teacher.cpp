// scripted_teacher: the teacher's hand (issue 13 §3). It guides a robot's passive arm
// through N human-like demonstrations of a named task by an external force at the hand,
// the way tests/kinaesthetic does: the hand is pulled along a minimum-jerk path from where
// it hangs, through a via point, to the task's goal (both in the robot's base frame, which
// the teacher's plant keeps near the world's: the robot stands), with the arm's weight
// carried. Each demonstration varies the via point, the speed and the goal's approach,
// drawn from the graph's seed and the demonstration's index, so a run repeats exactly.
//
// Tasks: `reach-grasp-spoon` ends above the spoon's handle (a pre-grasp), coming in over
// it; `spoon-in-cup` comes over the cup's rim and descends into it.

#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "rhr/sdk/demonstrator.hpp"
#include "rhr/sdk/plugin.hpp"

namespace rhr::teacher {

using sdk::ParamSpec;

namespace {

double smooth(double s) {  // minimum jerk 0 → 1
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}

Eigen::Vector3d vec(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

}  // namespace

class ScriptedTeacher : public sdk::Demonstrator {
 public:
  static std::vector<ParamSpec> parameters() {
    return {
        ParamSpec::choice("task", {"reach-grasp-spoon", "spoon-in-cup"}, "reach-grasp-spoon")
            .describe("what the teacher demonstrates"),
        ParamSpec::integer("demonstrations", 5).range(1, 50).describe("how many"),
        ParamSpec::vector("goal_m", {0.13, -0.13, 0.05})
            .length(3)
            .in("m")
            .describe("where the hand ends, in the robot's base frame (above the spoon, in the "
                      "cup)"),
        ParamSpec::real("approach_m", 0.04)
            .range(0, 0.5)
            .in("m")
            .describe("the last part of the path comes down onto the goal from this high"),
        ParamSpec::real("duration_s", 1.6)
            .range(0.2, 60)
            .in("s")
            .describe("a demonstration's "
                      "mean length"),
        ParamSpec::real("speed_variation", 0.2)
            .range(0, 0.9)
            .describe("each demonstration's length varies by up to this share"),
        ParamSpec::real("path_variation_m", 0.02)
            .range(0, 0.2)
            .in("m")
            .describe("each via point varies by up to this much per axis"),
        ParamSpec::real("stiffness_n_m", 300)
            .range(1, 1e5)
            .in("N/m")
            .describe("how hard the teacher's hand pulls towards the path"),
        ParamSpec::real("arm_weight_n", 0.45 * 9.81)
            .range(0, 1000)
            .in("N")
            .describe("the arm's weight, which the teacher carries"),
        ParamSpec::text("link", "r_hand_tip").describe("the link the teacher holds"),
        ParamSpec::integer("seed", -1)
            .range(-1, 2147483647)
            .describe("variation seed; -1: the graph's seed"),
    };
  }

  void configure(const sdk::ComponentContext& context, const sdk::Params& params) override {
    Demonstrator::configure(context, params);
    task_ = params.get_string("task");
    count_ = static_cast<int>(params.get_int("demonstrations"));
    goal_ = vec(params.get_vector("goal_m"));
    approach_ = params.get_double("approach_m");
    duration_ = params.get_double("duration_s");
    speed_variation_ = params.get_double("speed_variation");
    path_variation_ = params.get_double("path_variation_m");
    stiffness_ = params.get_double("stiffness_n_m");
    arm_weight_ = params.get_double("arm_weight_n");
    link_ = params.get_string("link");
    if (!std::isfinite(goal_.squaredNorm())) throw std::invalid_argument("goal_m is not finite");
    const auto seed = params.get_int("seed");
    seed_ = seed < 0 ? context.seed : static_cast<std::uint64_t>(seed);
    log().info("{} demonstrations of {} to ({:.3f}, {:.3f}, {:.3f})", count_, task_, goal_.x(),
               goal_.y(), goal_.z());
  }

  int demonstration_count() const override { return count_; }
  // The longest demonstration: the slowest speed, then a moment to settle.
  double duration_s() const override { return duration_ * (1 + speed_variation_) + kSettleS; }

  void begin(int index, const sdk::JointState&) override {
    if (index < 0 || index >= count_) {
      throw std::out_of_range("scripted_teacher: demonstration " + std::to_string(index) + " of " +
                              std::to_string(count_));
    }
    std::mt19937_64 rng(seed_ * 1000003u + static_cast<std::uint64_t>(index) * 7919u + 17u);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    length_ = duration_ * (1 + speed_variation_ * unit(rng));
    via_offset_ = path_variation_ * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    started_ = false;
  }

  sdk::Guidance guide(double t, const sdk::JointState&, const Eigen::Vector3d& hand) override {
    if (!started_) {
      start_ = hand;
      started_ = true;
    }
    sdk::Guidance g;
    const Eigen::Vector3d target = path(t);
    sdk::ExternalWrench w;
    w.link = link_;
    w.wrench.force = stiffness_ * (target - hand) + Eigen::Vector3d(0, 0, arm_weight_);
    if (!w.wrench.force.allFinite()) w.wrench.force.setZero();  // a hand position of NaN
    g.wrenches.push_back(w);
    g.finished = t >= length_ + kSettleS;
    return g;
  }

 private:
  static constexpr double kSettleS = 0.3;

  // Where the teacher wants the hand at time t: start → via → above the goal → the goal.
  Eigen::Vector3d path(double t) const {
    const Eigen::Vector3d above = goal_ + Eigen::Vector3d(0, 0, approach_);
    // The via point: up and short of the goal, as a hand reaching over a table does (for
    // the cup, over its rim), varied per demonstration.
    Eigen::Vector3d via = 0.5 * (start_ + above);
    via.z() = std::max(via.z(), above.z()) + (task_ == "spoon-in-cup" ? 0.03 : 0.01);
    via += via_offset_;
    const double descend = approach_ > 0 ? 0.25 : 0.0;  // the share of time coming down
    const double s = std::clamp(t / length_, 0.0, 1.0);
    if (s < 1 - descend) {
      const double m = smooth(s / (1 - descend));
      return (1 - m) * (1 - m) * start_ + 2 * m * (1 - m) * via + m * m * above;
    }
    const double m = smooth((s - (1 - descend)) / descend);
    return above + m * (goal_ - above);
  }

  std::string task_ = "reach-grasp-spoon";
  int count_ = 5;
  Eigen::Vector3d goal_ = Eigen::Vector3d(0.13, -0.13, 0.05);
  double approach_ = 0.04, duration_ = 1.6, speed_variation_ = 0.2, path_variation_ = 0.02;
  double stiffness_ = 300, arm_weight_ = 4.4;
  std::string link_ = "r_hand_tip";
  std::uint64_t seed_ = 0;

  double length_ = 1.6;
  Eigen::Vector3d via_offset_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d start_ = Eigen::Vector3d::Zero();
  bool started_ = false;
};

}  // namespace rhr::teacher

RHR_REGISTER_COMPONENT(rhr::teacher::ScriptedTeacher, scripted_teacher, "1.0.0")
