// dls_arm on the real simbody plant, both loaded through the runtime's loader: the plant
// steps at 1 kHz and the arm is updated at 1 kHz, as the robot host does; ground truth
// judges where the hand went and what it holds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/types.hpp"

namespace {

using rhr::sdk::kPi;
using rhr::sdk::ManipulationFailure;
using rhr::sdk::ManipulationRequest;
using rhr::sdk::MotionStatus;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

rhr::core::PluginLoader& loader() {
  static rhr::core::PluginLoader l = [] {
    rhr::core::SearchPath path;
    path.add(RHR_PLUGIN_DIR, "test");
    return rhr::core::PluginLoader(rhr::core::PluginCatalog::discover(path));
  }();
  return l;
}

// The robot standing in a scene, its arms driven by dls_arm (and its legs, optionally, by
// lipm_walk standing still).
class Rig {
 public:
  explicit Rig(const std::string& scene = "", bool walker = false)
      : plant_handle_(loader().create("simbody", rhr::sdk::Kind::Plant)),
        arm_handle_(loader().create("dls_arm", rhr::sdk::Kind::Manipulation)) {
    plant_ = plant_handle_.as<rhr::sdk::Plant>();
    arm_ = arm_handle_.as<rhr::sdk::Manipulation>();
    rhr::sdk::ComponentContext pc;
    pc.role = "robot";
    pc.name = "plant";
    pc.base_dir = RHR_SOURCE_DIR "/models";
    rhr::sdk::Params pp;
    pp.apply_defaults(plant_handle_.info().parameters);
    if (!scene.empty()) pp.set("scene", std::string(RHR_SOURCE_DIR "/models/scenes/") + scene);
    plant_->configure(pc, pp);
    rhr::sdk::ComponentContext ac = pc;
    ac.name = "manipulation";
    ac.find_peer = [this](const std::string& n) -> rhr::sdk::Component* {
      return n == "plant" ? plant_ : nullptr;
    };
    rhr::sdk::Params ap;
    ap.apply_defaults(arm_handle_.info().parameters);
    arm_->configure(ac, ap);
    if (walker) {
      walker_handle_.emplace(loader().create("lipm_walk", rhr::sdk::Kind::Locomotion));
      walker_ = walker_handle_->as<rhr::sdk::Locomotion>();
      rhr::sdk::Params wp;
      wp.apply_defaults(walker_handle_->info().parameters);
      ac.name = "locomotion";
      walker_->configure(ac, wp);
    }
    for (int i = 0; i < 300; ++i) tick();  // settle on the soles
    standing_height_ = plant_->ground_truth().base.translation().z();
  }

  // One millisecond: the arm's (and walker's) command, then the plant's step.
  void tick() {
    const auto state = plant_->joint_state();
    const auto sensors = plant_->sensors();
    if (walker_) plant_->command(walker_->update(state, sensors, 1e-3, plant_->joint_names()));
    const auto cmd = arm_->update(state, sensors, 1e-3, plant_->joint_names());
    EXPECT_TRUE(cmd.values.allFinite()) << "a non-finite joint command";
    plant_->command(cmd);
    plant_->step(1e-3);
    worst_tilt_ = std::max(worst_tilt_, tilt());
    lowest_ = std::min(lowest_, plant_->ground_truth().base.translation().z());
  }

  MotionStatus run(const ManipulationRequest& r, double max_s = 20) {
    arm_->request(r);
    for (int i = 0; i < static_cast<int>(max_s / 1e-3) && arm_->status() == MotionStatus::Running;
         ++i) {
      tick();
    }
    return arm_->status();
  }

  // The base's tilt from upright, rad.
  double tilt() const {
    const Eigen::Vector3d up = plant_->ground_truth().base.linear().col(2);
    return std::acos(std::clamp(up.z(), -1.0, 1.0));
  }
  // A world point in the base frame (ground truth).
  Eigen::Vector3d in_base(const Eigen::Vector3d& world) const {
    return plant_->ground_truth().base.inverse() * world;
  }
  Eigen::Vector3d hand_world(const std::string& arm = "right") const {
    return plant_->ground_truth_link_pose(arm == "right" ? "r_hand_tip" : "l_hand_tip")
        .translation();
  }
  Eigen::Vector3d object_world(const std::string& id) const {
    return plant_->ground_truth().objects.at(id).translation();
  }

  rhr::sdk::Plant& plant() { return *plant_; }
  rhr::sdk::Manipulation& arm() { return *arm_; }
  double standing_height() const { return standing_height_; }
  double worst_tilt() const { return worst_tilt_; }
  double lowest() const { return lowest_; }

 private:
  rhr::core::ComponentHandle plant_handle_, arm_handle_;
  std::optional<rhr::core::ComponentHandle> walker_handle_;
  rhr::sdk::Plant* plant_ = nullptr;
  rhr::sdk::Manipulation* arm_ = nullptr;
  rhr::sdk::Locomotion* walker_ = nullptr;
  double standing_height_ = 0;
  double worst_tilt_ = 0;
  double lowest_ = 1e9;
};

ManipulationRequest reach(const Eigen::Vector3d& p, const std::string& arm = "right") {
  ManipulationRequest r;
  r.type = ManipulationRequest::Reach;
  r.arm = arm;
  r.target.translation() = p;
  r.position_only = true;
  return r;
}

// A policy of the hand's state in its frame: ẋ = -k (x - a), or NaN for the bad-input test.
class LinearPolicy : public rhr::sdk::Policy {
 public:
  LinearPolicy(Eigen::VectorXd attractor, double k) : a_(std::move(attractor)), k_(k) {}
  std::size_t dimension() const override { return static_cast<std::size_t>(a_.size()); }
  Eigen::VectorXd velocity(const Eigen::VectorXd& x) const override {
    if (x.size() != a_.size()) throw std::invalid_argument("LinearPolicy: wrong state size");
    return -k_ * (x - a_);
  }

 private:
  Eigen::VectorXd a_;
  double k_;
};

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

// A hand pose the right arm reaches: the tip's pose for these joint angles (model order).
Eigen::Isometry3d pose_of(const rhr::sdk::Plant& plant, std::map<std::string, double> joints) {
  const auto model = rhr::sdk::RobotModel::from_urdf_string(plant.robot_description());
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.dof()));
  for (const auto& [name, v] : joints) q[static_cast<Eigen::Index>(*model.joint_index(name))] = v;
  return model.link_pose(q, "r_hand_tip");
}

const std::map<std::string, double> kBentRight{
    {"r_shoulder_pitch", 0.9}, {"r_shoulder_yaw", 0.3}, {"r_elbow", -0.8}, {"r_wrist", 0.4}};

TEST(DlsArm, ReachesInFrontWithEachArmWithinTolerance) {
  Rig rig;
  for (const std::string side : {"right", "left"}) {
    SCOPED_TRACE(side);
    const Eigen::Vector3d p(0.12, side == "right" ? -0.11 : 0.11, 0.0);
    ASSERT_EQ(rig.run(reach(p, side)), MotionStatus::Completed) << rig.arm().failure().detail;
    EXPECT_LT((rig.in_base(rig.hand_world(side)) - p).norm(), 0.007)
        << "ground truth hand at " << rig.in_base(rig.hand_world(side)).transpose();
    EXPECT_LT((rig.arm().hand_pose(side).translation() - p).norm(), 0.0051)
        << "within the request's tolerance by the encoders";
  }
  // A whole pose, orientation too (unit-quaternion error).
  ManipulationRequest r;
  r.type = ManipulationRequest::Reach;
  r.target = pose_of(rig.plant(), kBentRight);
  r.duration_s = 1.0;
  ASSERT_EQ(rig.run(r), MotionStatus::Completed) << rig.arm().failure().detail;
  const Eigen::Isometry3d hand = rig.arm().hand_pose("right");
  EXPECT_LT((hand.translation() - r.target.translation()).norm(), 0.0051);
  EXPECT_LT(angle_between(hand.linear(), r.target.linear()), 0.05);
  const Eigen::Isometry3d truth =
      rig.plant().ground_truth().base.inverse() * rig.plant().ground_truth_link_pose("r_hand_tip");
  EXPECT_LT(angle_between(truth.linear(), r.target.linear()), 0.06);
}

TEST(DlsArm, ReachingAtFullExtensionDoesNotTipTheRobotOver) {
  // Both arms stretched forward at shoulder height, the legs kept by lipm_walk standing.
  Rig rig("", true);
  for (const std::string side : {"right", "left"}) {
    SCOPED_TRACE(side);
    Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
    far.translation() = Eigen::Vector3d(0.6, side == "right" ? -0.111 : 0.111, 0.125);
    const auto closest = rig.arm().reachable(side, far, true);
    EXPECT_FALSE(closest.reachable);
    EXPECT_GT(closest.closest.translation().x(), 0.15) << "the stretched arm reaches forward";
    ManipulationRequest r = reach(closest.closest.translation(), side);
    r.tolerance_m = 0.01;
    ASSERT_EQ(rig.run(r), MotionStatus::Completed) << rig.arm().failure().detail;
  }
  for (int i = 0; i < 1000; ++i) rig.tick();  // held out for a second
  EXPECT_LT(rig.worst_tilt(), 3 * kPi / 180)
      << "the base tilted by " << rig.worst_tilt() * 180 / kPi;
  EXPECT_GT(rig.lowest(), 0.95 * rig.standing_height());
  EXPECT_GT(rig.in_base(rig.hand_world("right")).x(), 0.15);
}

ManipulationRequest grasp(const Rig& rig, const std::string& object, const Eigen::Vector3d& at) {
  ManipulationRequest r;
  r.type = ManipulationRequest::Grasp;
  r.object = object;
  r.frame = object;
  r.frame_pose = Eigen::Isometry3d::Identity();
  r.frame_pose.translation() = at;
  // Just above the object's top (the cup's, 3.75 cm above its centre), the hand's
  // orientation free: a five-joint arm cannot point its hand down at the table.
  r.target.translation() = Eigen::Vector3d(0, 0, 0.0375 + 0.008);
  r.position_only = true;
  (void)rig;
  return r;
}

TEST(DlsArm, GraspsTheCupLiftsItAndReleasesIt) {
  Rig rig("arm_table.yaml");
  const Eigen::Vector3d cup0 = rig.object_world("cup");
  ASSERT_EQ(rig.run(grasp(rig, "cup", rig.in_base(cup0))), MotionStatus::Completed)
      << rig.arm().failure().detail;
  EXPECT_TRUE(rig.arm().holding("right"));
  const Eigen::Vector3d lifted = rig.object_world("cup");
  EXPECT_GT(lifted.z() - cup0.z(), 0.03) << "the cup was lifted " << lifted.z() - cup0.z();
  bool sensed = false;
  for (const auto& g : rig.plant().sensors().grips)
    sensed |= g.name == "r_grip_sensor" && g.holding;
  EXPECT_TRUE(sensed);

  ManipulationRequest release;
  release.type = ManipulationRequest::Release;
  ASSERT_EQ(rig.run(release), MotionStatus::Completed) << rig.arm().failure().detail;
  EXPECT_FALSE(rig.arm().holding("right"));
  for (int i = 0; i < 500; ++i) rig.tick();
  EXPECT_LT(rig.object_world("cup").z(), cup0.z() + 0.01) << "the released cup fell back";
}

TEST(DlsArm, AGraspThatClosesOnNothingFailsAsMissed) {
  Rig rig("arm_table.yaml");
  // Where a cup would stand, nothing does.
  const Eigen::Vector3d empty = rig.in_base(Eigen::Vector3d(0.10, -0.20, 0.3375));
  EXPECT_EQ(rig.run(grasp(rig, "cup", empty)), MotionStatus::Failed);
  EXPECT_EQ(rig.arm().failure().reason, ManipulationFailure::GraspMissed);
  EXPECT_NE(rig.arm().failure().detail.find("r_grip_sensor"), std::string::npos)
      << rig.arm().failure().detail;
  EXPECT_FALSE(rig.arm().holding("right"));
}

ManipulationRequest reproduce(const Eigen::Isometry3d& frame,
                              std::shared_ptr<const rhr::sdk::Policy> policy,
                              const Eigen::VectorXd& attractor) {
  ManipulationRequest r;
  r.type = ManipulationRequest::Reproduce;
  r.frame = "target";
  r.frame_pose = frame;
  r.policy = std::move(policy);
  r.attractor = attractor;
  r.tolerance_m = 0.004;
  r.tolerance_rad = 0.05;
  r.timeout_s = 10;
  return r;
}

TEST(DlsArm, ReproductionFollowsATargetThatMovesDuringTheMotion) {
  Rig rig;
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
  frame.translation() = Eigen::Vector3d(0.12, -0.11, 0.0);
  rig.arm().request(reproduce(frame, std::make_shared<LinearPolicy>(Eigen::Vector3d::Zero(), 3.0),
                              Eigen::Vector3d::Zero()));
  for (int i = 0; i < 300; ++i) rig.tick();
  ASSERT_EQ(rig.arm().status(), MotionStatus::Running);
  // The target is moved: its frame is given again, and the hand goes there instead.
  frame.translation() = Eigen::Vector3d(0.10, -0.14, 0.04);
  rig.arm().update_frame("target", frame);
  rig.arm().update_frame("elsewhere", Eigen::Isometry3d::Identity());  // not this request's
  for (int i = 0; i < 10000 && rig.arm().status() == MotionStatus::Running; ++i) rig.tick();
  ASSERT_EQ(rig.arm().status(), MotionStatus::Completed) << rig.arm().failure().detail;
  EXPECT_LT((rig.in_base(rig.hand_world()) - frame.translation()).norm(), 0.008)
      << "ground truth hand at " << rig.in_base(rig.hand_world()).transpose();
}

TEST(DlsArm, ReproducesCoupledAndDecoupledPosePolicies) {
  for (const bool decoupled : {false, true}) {
    SCOPED_TRACE(decoupled ? "decoupled" : "coupled");
    Rig rig;
    // The attractor is a pose the arm reaches; the policy's frame is that pose, so the state
    // ends at position 0 and the identity orientation (axis z, angle 0).
    const Eigen::Isometry3d frame = pose_of(rig.plant(), kBentRight);
    Eigen::VectorXd a(7);
    a << 0, 0, 0, 0, 0, 1, 0;
    ManipulationRequest r;
    if (decoupled) {
      r = reproduce(frame, std::make_shared<LinearPolicy>(a.head<3>(), 2.0), a);
      r.orientation_policy = std::make_shared<LinearPolicy>(a.tail<4>(), 2.0);
    } else {
      r = reproduce(frame, std::make_shared<LinearPolicy>(a, 2.0), a);
    }
    // Five joints cannot follow every 6-D velocity: the least-squares compromise comes to
    // rest a few millimetres and degrees from a pose attractor (README).
    r.tolerance_m = 0.008;
    r.tolerance_rad = 0.07;
    const MotionStatus end = rig.run(r, 10);
    const Eigen::Isometry3d hand = rig.arm().hand_pose("right");
    ASSERT_EQ(end, MotionStatus::Completed)
        << rig.arm().failure().detail << " at " << (hand.translation() - frame.translation()).norm()
        << " m, " << angle_between(hand.linear(), frame.linear()) << " rad";
    EXPECT_LT((hand.translation() - frame.translation()).norm(), 0.0081);
    EXPECT_LT(angle_between(hand.linear(), frame.linear()), 0.071);
  }
}

// §6: bad input gets a clear error or a failure with its reason; nothing non-finite ever
// reaches the plant (Rig::tick checks every command).
TEST(DlsArmBadInput, AnUnreachableTargetFailsAtOnceWithTheReason) {
  Rig rig;
  rig.arm().request(reach(Eigen::Vector3d(0.6, -0.1, 0.1)));
  EXPECT_EQ(rig.arm().status(), MotionStatus::Failed);
  EXPECT_EQ(rig.arm().failure().reason, ManipulationFailure::Unreachable);
  EXPECT_NE(rig.arm().failure().detail.find("out of the right arm's reach"), std::string::npos)
      << rig.arm().failure().detail;
}

TEST(DlsArmBadInput, ATargetInsideTheBodyIsUnreachable) {
  Rig rig;
  rig.arm().request(reach(Eigen::Vector3d(-0.03, -0.05, 0.05)));
  EXPECT_EQ(rig.arm().status(), MotionStatus::Failed);
  EXPECT_EQ(rig.arm().failure().reason, ManipulationFailure::Unreachable);
  EXPECT_NE(rig.arm().failure().detail.find("inside the robot's body"), std::string::npos)
      << rig.arm().failure().detail;
}

TEST(DlsArmBadInput, MalformedRequestsAreRefusedAndChangeNothing) {
  Rig rig;
  ManipulationRequest wrong =
      reproduce(Eigen::Isometry3d::Identity(),
                std::make_shared<LinearPolicy>(Eigen::VectorXd::Zero(5), 1), Eigen::VectorXd());
  EXPECT_THROW(rig.arm().request(wrong), std::invalid_argument) << "a 5-D policy";
  wrong.policy = std::make_shared<LinearPolicy>(Eigen::Vector3d::Zero(), 1);
  wrong.orientation_policy = std::make_shared<LinearPolicy>(Eigen::Vector3d::Zero(), 1);
  EXPECT_THROW(rig.arm().request(wrong), std::invalid_argument)
      << "a 3-D orientation policy in axis-angle coordinates";
  ManipulationRequest nan = reach(Eigen::Vector3d(0.12, -0.11, kNaN));
  try {
    rig.arm().request(nan);
    ADD_FAILURE() << "a NaN target was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
  }
  ManipulationRequest nan_frame = reach(Eigen::Vector3d(0.12, -0.11, 0.0));
  nan_frame.frame = "cup";
  nan_frame.frame_pose.translation().y() = kNaN;
  EXPECT_THROW(rig.arm().request(nan_frame), std::invalid_argument);
  ManipulationRequest release;
  release.type = ManipulationRequest::Release;
  try {
    rig.arm().request(release);
    ADD_FAILURE() << "a release with nothing held was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nothing held"), std::string::npos) << e.what();
  }
  ManipulationRequest no_object = grasp(rig, "", Eigen::Vector3d(0.12, -0.1, 0));
  EXPECT_THROW(rig.arm().request(no_object), std::invalid_argument) << "a grasp of no object";
  EXPECT_EQ(rig.arm().status(), MotionStatus::Idle);
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = kNaN;
  EXPECT_THROW(rig.arm().update_frame("target", bad), std::invalid_argument);
  for (int i = 0; i < 100; ++i) rig.tick();
}

// A policy that breaks down mid-motion: the arm fails with the reason and holds; the plant
// is never given a non-finite value.
class BrokenPolicy : public rhr::sdk::Policy {
 public:
  std::size_t dimension() const override { return 3; }
  Eigen::VectorXd velocity(const Eigen::VectorXd& x) const override {
    if (++calls_ > 200) return Eigen::Vector3d::Constant(kNaN);
    return -2.0 * x;
  }

 private:
  mutable int calls_ = 0;
};

TEST(DlsArmBadInput, APolicyGivingNaNFailsAndTheArmHolds) {
  Rig rig;
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
  frame.translation() = Eigen::Vector3d(0.12, -0.11, 0.0);
  EXPECT_EQ(rig.run(reproduce(frame, std::make_shared<BrokenPolicy>(), Eigen::Vector3d::Zero()), 5),
            MotionStatus::Failed);
  EXPECT_EQ(rig.arm().failure().reason, ManipulationFailure::Fault);
  const Eigen::Vector3d at = rig.hand_world();
  for (int i = 0; i < 300; ++i) rig.tick();
  EXPECT_LT((rig.hand_world() - at).norm(), 0.01) << "the arm did not hold after the failure";
}

TEST(DlsArmBadInput, StopHoldsTheArmWithinOneTick) {
  Rig rig;
  rig.arm().request(reach(Eigen::Vector3d(0.12, -0.11, 0.0)));
  for (int i = 0; i < 400; ++i) rig.tick();
  ASSERT_EQ(rig.arm().status(), MotionStatus::Running);
  rig.arm().request(ManipulationRequest::stop());
  EXPECT_EQ(rig.arm().status(), MotionStatus::Stopped);
  // The very next command holds every arm joint where the encoders say it is.
  const auto state = rig.plant().joint_state();
  const auto cmd = rig.arm().update(state, rig.plant().sensors(), 1e-3, rig.plant().joint_names());
  ASSERT_GT(cmd.size(), 0u);
  for (std::size_t k = 0; k < cmd.size(); ++k) {
    EXPECT_NEAR(cmd.values[static_cast<Eigen::Index>(k)],
                state.position[static_cast<Eigen::Index>(cmd.joints[k])], 1e-12)
        << rig.plant().joint_names()[cmd.joints[k]];
  }
  rig.plant().command(cmd);
  rig.plant().step(1e-3);
  const Eigen::Vector3d at = rig.hand_world();
  for (int i = 0; i < 300; ++i) rig.tick();
  EXPECT_LT((rig.hand_world() - at).norm(), 0.015) << "the hand kept going after STOP";
  EXPECT_EQ(rig.arm().status(), MotionStatus::Stopped);
}

}  // namespace
