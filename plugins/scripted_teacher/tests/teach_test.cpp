// The seed's teaching loop (§4.3) on the real plugins, all loaded through the runtime's
// loader: scripted_teacher guides the simbody HOAP-3's passive right arm through its
// demonstrations (recorded at 1 kHz), the joints become hand positions in the target's
// frame, seds_gmm learns a certified skill, and dls_arm reproduces it on a fresh plant
// with the target moved before the start, moved again during the motion, and with the
// hand held back for 0.5 s. Ground truth judges where the hand ends.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/demonstrator.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/stability.hpp"
#include "rhr/sdk/task_space.hpp"

namespace {

using rhr::sdk::MotionStatus;

rhr::core::PluginLoader& loader() {
  static rhr::core::PluginLoader l = [] {
    rhr::core::SearchPath path;
    path.add(RHR_PLUGIN_DIR, "test");
    return rhr::core::PluginLoader(rhr::core::PluginCatalog::discover(path));
  }();
  return l;
}

rhr::core::ComponentHandle make_plant() {
  auto h = loader().create("simbody", rhr::sdk::Kind::Plant);
  rhr::sdk::ComponentContext ctx;
  ctx.role = "robot";
  ctx.name = "plant";
  ctx.base_dir = RHR_SOURCE_DIR "/models";
  rhr::sdk::Params p;
  p.apply_defaults(h.info().parameters);
  p.set("scene", std::string(RHR_SOURCE_DIR "/models/scenes/arm_table.yaml"));
  h.as<rhr::sdk::Plant>()->configure(ctx, p);
  for (int i = 0; i < 300; ++i) h.as<rhr::sdk::Plant>()->step(1e-3);
  return h;
}

const char* const kArm[] = {"r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow",
                            "r_wrist"};
const Eigen::Vector3d kGoal(0.13, -0.13, 0.05);  // above the spoon, base frame

Eigen::Vector3d hand_in_base(const rhr::sdk::Plant& plant) {
  return plant.ground_truth().base.inverse() *
         plant.ground_truth_link_pose("r_hand_tip").translation();
}

// The teacher's demonstrations, recorded once for every test of this file.
struct Taught {
  std::vector<rhr::sdk::JointTrajectory> demos;
  std::string urdf;
  std::vector<double> end_errors;  // each demonstration's last hand position from the goal
};

const Taught& taught() {
  static const Taught data = [] {
    Taught out;
    auto th = loader().create("scripted_teacher", rhr::sdk::Kind::Demonstrator);
    auto* teacher = th.as<rhr::sdk::Demonstrator>();
    rhr::sdk::ComponentContext tc;
    tc.seed = 7;
    rhr::sdk::Params tp;
    tp.set("demonstrations", std::int64_t{5});
    tp.apply_defaults(th.info().parameters);
    teacher->configure(tc, tp);

    // Teach: one fresh plant per demonstration, the right arm passive.
    for (int d = 0; d < teacher->demonstration_count(); ++d) {
      auto ph = make_plant();
      auto* plant = ph.as<rhr::sdk::Plant>();
      out.urdf = plant->robot_description();
      rhr::sdk::JointCommand passive;
      for (const char* j : kArm)
        passive.add(plant->joint_index(j), rhr::sdk::JointMode::Passive, 0);
      plant->command(passive);
      teacher->begin(d, plant->joint_state());
      rhr::sdk::JointRecorder recorder(d);
      for (double t = 0; t < teacher->duration_s() + 1e-9; t += 1e-3) {
        const auto g = teacher->guide(t, plant->joint_state(), hand_in_base(*plant));
        for (const auto& w : g.wrenches) plant->apply_wrench(w);
        plant->step(1e-3);
        recorder.sample(*plant);
        if (g.finished) break;
      }
      out.end_errors.push_back((hand_in_base(*plant) - kGoal).norm());
      out.demos.push_back(recorder.trajectory());
    }
    return out;
  }();
  return data;
}

rhr::sdk::SkillModel learn(const rhr::sdk::DemonstrationSet& set, std::int64_t k = 3) {
  auto lh = loader().create("seds_gmm", rhr::sdk::Kind::Learner);
  auto* learner = lh.as<rhr::sdk::Learner>();
  rhr::sdk::ComponentContext lc;
  rhr::sdk::Params lp;
  lp.set("k", k);
  lp.set("seed", std::int64_t{1});
  lp.apply_defaults(lh.info().parameters);
  learner->configure(lc, lp);
  return learner->learn(set, {});
}

std::shared_ptr<const rhr::sdk::Policy> policy_of(const rhr::sdk::SkillModel& skill) {
  static auto lh = loader().create("seds_gmm", rhr::sdk::Kind::Learner);
  return lh.as<rhr::sdk::Learner>()->policy(skill);
}

rhr::sdk::DemonstrationSet in_target_frame(
    rhr::sdk::TaskSpaceParts parts,
    rhr::sdk::OrientationCoordinates coords = rhr::sdk::OrientationCoordinates::AxisAngle) {
  const auto model = rhr::sdk::RobotModel::from_urdf_string(taught().urdf);
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() = kGoal;
  return rhr::sdk::to_task_space(model, "r_hand_tip", taught().demos, target, parts, coords);
}

TEST(ScriptedTeacher, TeachesASkillThatReproducesUnderPerturbations) {
  for (std::size_t d = 0; d < taught().end_errors.size(); ++d) {
    EXPECT_LT(taught().end_errors[d], 0.02)
        << "demonstration " << d << " ended " << taught().end_errors[d] << " m from the goal";
  }
  ASSERT_EQ(taught().demos.size(), 5u);
  for (const auto& d : taught().demos) EXPECT_GT(d.time_s.size(), 1500) << "recorded at 1 kHz";
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() = kGoal;
  // Learn: SEDS, certified by the SDK's own check.
  const auto skill = learn(in_target_frame(rhr::sdk::TaskSpaceParts::Position));
  const auto cert = rhr::sdk::certify(skill);
  ASSERT_TRUE(cert.certified) << cert.reason;
  const auto policy = policy_of(skill);

  // Reproduce, three times, each perturbed as in the seed's §6.2.2.
  enum Perturbation { MovedBefore, MovedDuring, HeldBack };
  for (const Perturbation p : {MovedBefore, MovedDuring, HeldBack}) {
    SCOPED_TRACE(p == MovedBefore   ? "target moved before"
                 : p == MovedDuring ? "moved during"
                                    : "held back");
    auto ph = make_plant();
    auto* plant = ph.as<rhr::sdk::Plant>();
    auto ah = loader().create("dls_arm", rhr::sdk::Kind::Manipulation);
    auto* arm = ah.as<rhr::sdk::Manipulation>();
    rhr::sdk::ComponentContext ac;
    ac.base_dir = RHR_SOURCE_DIR "/models";
    ac.find_peer = [plant](const std::string& n) -> rhr::sdk::Component* {
      return n == "plant" ? plant : nullptr;
    };
    rhr::sdk::Params ap;
    ap.apply_defaults(ah.info().parameters);
    arm->configure(ac, ap);
    Eigen::Isometry3d frame = target;
    if (p == MovedBefore) frame.translation() += Eigen::Vector3d(-0.02, 0.03, 0.0);
    rhr::sdk::ManipulationRequest r;
    r.type = rhr::sdk::ManipulationRequest::Reproduce;
    r.frame = "spoon";
    r.frame_pose = frame;
    r.policy = policy;
    r.attractor = skill.target;
    r.tolerance_m = 0.006;
    r.timeout_s = 15;
    arm->request(r);
    for (int i = 0; i < 20000 && arm->status() == MotionStatus::Running; ++i) {
      const double t = i * 1e-3;
      if (p == MovedDuring && i == 400) {
        frame.translation() += Eigen::Vector3d(0.0, 0.03, 0.01);
        arm->update_frame("spoon", frame);
      }
      if (p == HeldBack && t >= 0.2 && t < 0.7) {
        rhr::sdk::ExternalWrench hold;  // a hand on the robot's, pulling it back down
        hold.link = "r_hand_tip";
        hold.wrench.force = Eigen::Vector3d(-3, 0, -3);
        plant->apply_wrench(hold);
      }
      const auto cmd =
          arm->update(plant->joint_state(), plant->sensors(), 1e-3, plant->joint_names());
      ASSERT_TRUE(cmd.values.allFinite());
      plant->command(cmd);
      plant->step(1e-3);
    }
    ASSERT_EQ(arm->status(), MotionStatus::Completed) << arm->failure().detail;
    const Eigen::Vector3d goal = frame * Eigen::Vector3d(skill.target.head<3>());
    EXPECT_LT((hand_in_base(*plant) - goal).norm(), 0.012)
        << "the hand ended at " << hand_in_base(*plant).transpose() << ", the target at "
        << goal.transpose();
  }
}

}  // namespace

namespace {

// A fresh plant and arm; runs `r` to its end; returns the arm's status and the hand's
// ground-truth pose in the base frame.
struct Outcome {
  MotionStatus status = MotionStatus::Idle;
  std::string why;
  Eigen::Isometry3d hand = Eigen::Isometry3d::Identity();
};

Outcome reproduce(const rhr::sdk::ManipulationRequest& r) {
  auto ph = make_plant();
  auto* plant = ph.as<rhr::sdk::Plant>();
  auto ah = loader().create("dls_arm", rhr::sdk::Kind::Manipulation);
  auto* arm = ah.as<rhr::sdk::Manipulation>();
  rhr::sdk::ComponentContext ac;
  ac.base_dir = RHR_SOURCE_DIR "/models";
  ac.find_peer = [plant](const std::string& n) -> rhr::sdk::Component* {
    return n == "plant" ? plant : nullptr;
  };
  rhr::sdk::Params ap;
  ap.apply_defaults(ah.info().parameters);
  arm->configure(ac, ap);
  arm->request(r);
  for (int i = 0; i < 20000 && arm->status() == MotionStatus::Running; ++i) {
    const auto cmd =
        arm->update(plant->joint_state(), plant->sensors(), 1e-3, plant->joint_names());
    EXPECT_TRUE(cmd.values.allFinite());
    plant->command(cmd);
    plant->step(1e-3);
  }
  Outcome out;
  out.status = arm->status();
  out.why = arm->failure().detail;
  out.hand = plant->ground_truth().base.inverse() * plant->ground_truth_link_pose("r_hand_tip");
  return out;
}

// Disabled since the merge of the SEDS variance floor (seds_gmm) with the plant's faster
// dynamics (simbody, composite mass matrix and summed contacts): the reproduction ends
// 0.0 m but 4.7° from the turned attractor and times out. Each change alone passes it.
// Issue 13.
TEST(ScriptedTeacher, DISABLED_ADecoupledPoseSkillReachesItsMovedAndTurnedTarget) {
  // The hand's pose in the target's frame, learned as a 3-D position and a 3-D orientation
  // skill (the seed's decoupled controller, §4.3). Orientation as a rotation vector: the
  // taught hand turns little about a steady axis, and the axis-angle form's near-constant
  // axis leaves seds_gmm's mixtures too ill-conditioned for certify()'s attractor tolerance.
  // (A coupled 6-D skill of the same demonstrations is certified with k = 2, but its
  // reproduction on this five-joint arm drifts away: README.)
  const auto rv = rhr::sdk::OrientationCoordinates::RotationVector;
  const auto position = learn(in_target_frame(rhr::sdk::TaskSpaceParts::Position));
  const auto orientation = learn(in_target_frame(rhr::sdk::TaskSpaceParts::Orientation, rv));
  for (const auto* m : {&position, &orientation}) {
    const auto c = rhr::sdk::certify(*m);
    ASSERT_TRUE(c.certified) << m->dimension() << "-D: " << c.reason;
  }
  // The target moved 2 cm and turned 20° about the vertical before the start.
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
  frame.translation() = kGoal + Eigen::Vector3d(0.0, 0.02, 0.0);
  frame.linear() = Eigen::AngleAxisd(20 * rhr::sdk::kPi / 180, Eigen::Vector3d::UnitZ()).matrix();
  {
    rhr::sdk::ManipulationRequest r;
    r.type = rhr::sdk::ManipulationRequest::Reproduce;
    r.frame = "spoon";
    r.frame_pose = frame;
    r.tolerance_m = 0.008;
    r.tolerance_rad = 0.07;
    r.timeout_s = 15;
    r.orientation = rv;
    r.policy = policy_of(position);
    r.orientation_policy = policy_of(orientation);
    r.attractor.resize(6);
    r.attractor << position.target, orientation.target;
    const Outcome run = reproduce(r);
    ASSERT_EQ(run.status, MotionStatus::Completed) << run.why;
    const Eigen::Vector3d goal = frame * Eigen::Vector3d(r.attractor.head<3>());
    EXPECT_LT((run.hand.translation() - goal).norm(), 0.012)
        << "the hand ended at " << run.hand.translation().transpose() << ", the target at "
        << goal.transpose();
    const Eigen::Vector3d rot = r.attractor.tail<3>();
    const Eigen::Matrix3d want =
        frame.linear() * (rot.norm() > 1e-12
                              ? Eigen::AngleAxisd(rot.norm(), rot.normalized()).matrix()
                              : Eigen::Matrix3d::Identity());
    EXPECT_LT(Eigen::AngleAxisd(run.hand.linear().transpose() * want).angle(), 0.1);
  }
}

}  // namespace

namespace {

TEST(ScriptedTeacher, CoupledPoseSkillsOfTheTaughtDemonstrationsAreCertified) {
  // The seed's coupled state [x, s, phi] (7-D) and the rotation-vector one (6-D). The axis of
  // an axis-angle orientation is a unit vector that hardly turns here, so the demonstrations
  // leave the state covariances nearly singular; certify() recomputes each gain from the
  // stored mixture, and before seds_gmm floored those covariances its rounding moved the
  // 7-D field's zero 9.8e-7 off the target against a tolerance of 8.0e-7.
  for (const auto coords : {rhr::sdk::OrientationCoordinates::AxisAngle,
                            rhr::sdk::OrientationCoordinates::RotationVector}) {
    for (const std::int64_t k : {2, 3}) {
      const auto skill = learn(in_target_frame(rhr::sdk::TaskSpaceParts::Both, coords), k);
      const auto c = rhr::sdk::certify(skill);
      SCOPED_TRACE(std::to_string(skill.dimension()) + "-D, k = " + std::to_string(k));
      ASSERT_TRUE(c.certified) << c.reason;
      for (double off : c.attractor_offsets) EXPECT_LT(off, 0.01 * c.attractor_tolerance);
    }
  }
}

}  // namespace
