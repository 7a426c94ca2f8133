// Kinaesthetic teaching end to end (seed chapter 4): the HOAP-3's right arm goes passive on
// the simbody plant, a teacher's hand guides it along a reaching path by external forces,
// the joints are recorded at 1 kHz, turned into hand positions in the target's frame, and
// the seds_gmm learner makes a certified, stable model that reaches the target from every
// demonstration's start. Both plugins are loaded from the build's plugin directory.
#include <gtest/gtest.h>

#include <cmath>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/task_space.hpp"

namespace {

using rhr::sdk::JointCommand;
using rhr::sdk::JointMode;

rhr::core::PluginLoader make_loader() {
  rhr::core::SearchPath path;
  path.add(RHR_PLUGIN_DIR, "test");
  return rhr::core::PluginLoader(rhr::core::PluginCatalog::discover(path));
}

// One demonstration: the teacher pulls the passive hand from where it hangs, through a
// via point, to `goal` (world), along a minimum-jerk path, and the joints are recorded.
rhr::sdk::JointTrajectory demonstrate(rhr::core::PluginLoader& loader, int id,
                                      const Eigen::Vector3d& goal, const Eigen::Vector3d& via,
                                      Eigen::Isometry3d& base_out) {
  auto handle = loader.create("simbody", rhr::sdk::Kind::Plant);
  auto* plant = handle.as<rhr::sdk::Plant>();
  rhr::sdk::ComponentContext ctx;
  ctx.role = "teacher";
  ctx.name = "local_robot";
  ctx.base_dir = RHR_SOURCE_DIR "/models";
  rhr::sdk::Params params;
  params.apply_defaults(handle.info().parameters);
  plant->configure(ctx, params);
  for (int i = 0; i < 200; ++i) plant->step(1e-3);  // settle on the soles

  JointCommand passive;
  for (const char* j :
       {"r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow", "r_wrist"}) {
    passive.add(plant->joint_index(j), JointMode::Passive, 0);
  }
  plant->command(passive);
  const Eigen::Vector3d start = plant->ground_truth_link_pose("r_hand_tip").translation();
  base_out = plant->ground_truth().base;

  rhr::sdk::JointRecorder recorder(id);
  const double duration = 1.6;
  const int steps = static_cast<int>(duration / 1e-3);
  const double arm_weight = 0.45 * 9.81;  // the teacher also carries the arm
  for (int i = 0; i <= steps + 300; ++i) {
    const double s = std::min(1.0, i * 1e-3 / duration);
    const double m = s * s * s * (10 - 15 * s + 6 * s * s);  // minimum jerk
    // A quadratic Bezier through the via point: start -> via -> goal.
    const Eigen::Vector3d target = (1 - m) * (1 - m) * start + 2 * m * (1 - m) * via + m * m * goal;
    const auto hand = plant->ground_truth_link_pose("r_hand_tip");
    rhr::sdk::ExternalWrench guide;
    guide.link = "r_hand_tip";
    guide.wrench.force = 300 * (target - hand.translation()) + Eigen::Vector3d(0, 0, arm_weight);
    plant->apply_wrench(guide);
    plant->step(1e-3);
    recorder.sample(*plant);
  }
  return recorder.trajectory();
}

TEST(KinaestheticTeaching, GuidedPassiveArmGivesACertifiedSkillThatReachesTheTarget) {
  auto loader = make_loader();
  const Eigen::Vector3d goal_world(0.10, -0.12, 0.28);
  std::vector<rhr::sdk::JointTrajectory> demos;
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  const std::vector<Eigen::Vector3d> vias{
      {0.06, -0.19, 0.26}, {0.05, -0.16, 0.25}, {0.08, -0.18, 0.30}};
  for (int d = 0; d < 3; ++d) demos.push_back(demonstrate(loader, d, goal_world, vias[d], base));

  // The recording reaches where the teacher led the hand.
  auto plant_handle = loader.create("simbody", rhr::sdk::Kind::Plant);
  const auto urdf = [&] {
    auto* p = plant_handle.as<rhr::sdk::Plant>();
    rhr::sdk::ComponentContext ctx;
    ctx.base_dir = RHR_SOURCE_DIR "/models";
    rhr::sdk::Params params;
    params.apply_defaults(plant_handle.info().parameters);
    p->configure(ctx, params);
    return p->robot_description();
  }();
  const auto model = rhr::sdk::RobotModel::from_urdf_string(urdf);
  for (const auto& d : demos) {
    ASSERT_GT(d.time_s.size(), 1500) << "recorded at 1 kHz";
    const Eigen::VectorXd q_end = d.q.col(d.q.cols() - 1);
    const Eigen::Vector3d reached = base * model.link_pose(q_end, "r_hand_tip").translation();
    EXPECT_LT((reached - goal_world).norm(), 0.015)
        << "demo " << d.id << " ended at " << reached.transpose();
  }

  // Hand positions in the target's frame (the target in the base frame).
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() = base.inverse() * goal_world;
  auto set = rhr::sdk::to_task_space(model, "r_hand_tip", demos, target,
                                     rhr::sdk::TaskSpaceParts::Position,
                                     rhr::sdk::OrientationCoordinates::AxisAngle);
  ASSERT_EQ(set.demos.size(), 3u);

  auto learner_handle = loader.create("seds_gmm", rhr::sdk::Kind::Learner);
  auto* learner = learner_handle.as<rhr::sdk::Learner>();
  rhr::sdk::ComponentContext ctx;
  rhr::sdk::Params params;
  params.set("k", std::int64_t{3});
  params.apply_defaults(learner_handle.info().parameters);
  learner->configure(ctx, params);
  const auto skill = learner->learn(set, {});
  ASSERT_FALSE(skill.stability_margins.empty());
  for (const double e : skill.stability_margins) EXPECT_LT(e, 0) << "not certified stable";

  ASSERT_EQ(skill.target.size(), 3);
  EXPECT_LT(skill.target.norm(), 0.015) << "the attractor is where the teacher led the hand";
  const auto policy = learner->policy(skill);
  for (const auto& d : set.demos) {
    Eigen::VectorXd x = d.position.col(0);
    const double size = x.norm();
    for (int i = 0; i < 20000 && (x - skill.target).norm() > 1e-4 * size; ++i) {
      x += 1e-3 * policy->velocity(x);
    }
    EXPECT_LT((x - skill.target).norm(), 1e-3 * size)
        << "the reproduction from demo " << d.id << "'s start does not reach the target";
  }
}

}  // namespace
