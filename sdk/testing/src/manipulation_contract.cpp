// The manipulation contract (manipulation.hpp, interface 2.0): requests run to an end,
// Stop pre-empts them, malformed requests are refused, failures say why, the queries
// answer for both arms, and only the controlled joints are commanded, with finite values.
// The suite cannot know what a robot reaches, so Reach and Reproduce may end Failed; the
// stand-in plant has no grip sensor, so a Grasp may end Failed as a missed grasp.

#include <cmath>
#include <limits>
#include <memory>
#include <set>
#include <stdexcept>

#include "motion_support.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "suite_support.hpp"

namespace rhr::testing {
namespace {

using sdk::Manipulation;
using sdk::ManipulationFailure;
using sdk::ManipulationRequest;
using sdk::MotionStatus;

constexpr int kMaxUpdates = 100000;  // 1000 s at 100 Hz
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ẋ = -k x, or a rotation about z that never settles; of `dimension` entries.
class TestPolicy : public sdk::Policy {
 public:
  explicit TestPolicy(bool converging, std::size_t dimension = 3)
      : converging_(converging), dimension_(dimension) {}
  std::size_t dimension() const override { return dimension_; }
  Eigen::VectorXd velocity(const Eigen::VectorXd& x) const override {
    if (x.size() != static_cast<Eigen::Index>(dimension_)) {
      throw std::invalid_argument("TestPolicy: state of the wrong size");
    }
    if (converging_ || dimension_ != 3) return -1.5 * x;
    return Eigen::Vector3d(-x[1], x[0], 0.0) + Eigen::Vector3d(0.05, 0.0, 0.0);
  }

 private:
  bool converging_;
  std::size_t dimension_;
};

class ManipulationContract : public detail::ContractTest<Manipulation> {
 protected:
  void SetUp() override {
    ContractTest::SetUp();
    if (HasFatalFailure()) return;
    const auto joints = subject_->controlled_joints();
    ASSERT_FALSE(joints.empty()) << "a manipulation component commands some joints";
    plant_ = std::make_unique<detail::EchoPlant>(joints);
  }

  MotionStatus run(const ManipulationRequest& request) {
    subject_->request(request);
    const MotionStatus first = subject_->status();
    EXPECT_TRUE(first == MotionStatus::Running || first == MotionStatus::Failed)
        << "right after the request: " << sdk::to_string(first);
    const MotionStatus last = detail::drive(*subject_, *plant_, kMaxUpdates);
    expect_failure_matches(last);
    return last;
  }

  void expect_failure_matches(MotionStatus s) {
    const ManipulationFailure f = subject_->failure();
    if (s == MotionStatus::Failed) {
      EXPECT_NE(f.reason, ManipulationFailure::None) << "a failed request says why";
    } else {
      EXPECT_EQ(f.reason, ManipulationFailure::None)
          << "failure() while " << sdk::to_string(s) << ": " << f.detail;
    }
  }

  void updates(int n) {
    for (int i = 0; i < n; ++i) {
      plant_->apply(subject_->update(plant_->state(), plant_->sensors(), 0.01, plant_->names()),
                    0.01);
    }
  }

  std::unique_ptr<detail::EchoPlant> plant_;
};

ManipulationRequest request(ManipulationRequest::Type type, const std::string& arm = "right") {
  ManipulationRequest r;
  r.type = type;
  r.arm = arm;
  if (type == ManipulationRequest::Grasp) {
    r.object = "contract_object";
    r.frame = "contract_object";
    r.frame_pose.translation() = Eigen::Vector3d(0.15, arm == "left" ? 0.1 : -0.1, 0.0);
    r.position_only = true;
  }
  return r;
}

// A target in front of the arm's side of the body, within most arms' reach.
ManipulationRequest reach(const std::string& arm = "right") {
  ManipulationRequest r = request(ManipulationRequest::Reach, arm);
  r.target.translation() = Eigen::Vector3d(0.3, arm == "left" ? 0.15 : -0.15, 0.2);
  r.position_only = true;
  return r;
}

ManipulationRequest reproduce(bool converging, const std::string& arm = "right") {
  ManipulationRequest r = request(ManipulationRequest::Reproduce, arm);
  r.frame = "contract_target";
  r.frame_pose.translation() = Eigen::Vector3d(0.3, arm == "left" ? 0.15 : -0.15, 0.2);
  r.policy = std::make_shared<TestPolicy>(converging);
  return r;
}

bool ended(MotionStatus s) { return s == MotionStatus::Completed || s == MotionStatus::Failed; }

TEST_P(ManipulationContract, StartsIdleAndStaysIdleWithoutRequests) {
  Manipulation& arm = *subject_;
  const auto joints = arm.controlled_joints();
  EXPECT_EQ(std::set<std::string>(joints.begin(), joints.end()).size(), joints.size())
      << "controlled joints repeat";
  for (const auto& j : joints) EXPECT_FALSE(j.empty());
  EXPECT_EQ(arm.status(), MotionStatus::Idle);
  updates(50);
  EXPECT_EQ(arm.status(), MotionStatus::Idle);
  EXPECT_EQ(arm.failure().reason, ManipulationFailure::None);
  EXPECT_EQ(arm.controlled_joints(), joints) << "controlled joints changed";
}

TEST_P(ManipulationContract, QueriesAnswerForBothArms) {
  Manipulation& arm = *subject_;
  updates(1);
  for (const std::string side : {"right", "left"}) {
    SCOPED_TRACE(side + " arm");
    const Eigen::Isometry3d hand = arm.hand_pose(side);
    EXPECT_TRUE(hand.matrix().allFinite());
    EXPECT_FALSE(arm.holding(side)) << "holds something before any grasp";
    // Where the hand is, it reaches.
    const sdk::Reachability here = arm.reachable(side, hand, false);
    EXPECT_TRUE(here.reachable) << "its own hand pose is out of reach";
    EXPECT_LT(here.position_error_m, 0.01);
    // Far away it does not, and it says how close it gets.
    Eigen::Isometry3d far = hand;
    far.translation() += Eigen::Vector3d(100, 0, 0);
    const sdk::Reachability there = arm.reachable(side, far, true);
    EXPECT_FALSE(there.reachable) << "reaches 100 m away";
    EXPECT_GT(there.position_error_m, 50);
    EXPECT_TRUE(there.closest.matrix().allFinite());
  }
  EXPECT_THROW(arm.hand_pose("middle"), std::invalid_argument);
  EXPECT_THROW(arm.holding(""), std::invalid_argument);
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = kNaN;
  EXPECT_THROW(arm.reachable("right", bad, true), std::invalid_argument) << "NaN pose";
}

TEST_P(ManipulationContract, GraspAndReleaseEndAndSayWhy) {
  for (const std::string side : {"right", "left"}) {
    SCOPED_TRACE(side + " arm");
    const MotionStatus grasp = run(request(ManipulationRequest::Grasp, side));
    EXPECT_TRUE(ended(grasp)) << "grasp ended " << sdk::to_string(grasp);
    if (grasp == MotionStatus::Failed) {
      const auto reason = subject_->failure().reason;
      EXPECT_TRUE(reason == ManipulationFailure::GraspMissed ||
                  reason == ManipulationFailure::Unreachable)
          << sdk::to_string(reason);
    }
    if (subject_->holding(side)) {
      EXPECT_EQ(run(request(ManipulationRequest::Release, side)), MotionStatus::Completed);
      EXPECT_FALSE(subject_->holding(side));
    } else {
      EXPECT_THROW(subject_->request(request(ManipulationRequest::Release, side)),
                   std::invalid_argument)
          << "Release with nothing held";
    }
  }
}

TEST_P(ManipulationContract, ReachRunsToAnEnd) {
  for (const std::string side : {"right", "left"}) {
    SCOPED_TRACE(side + " arm");
    const MotionStatus s = run(reach(side));
    EXPECT_TRUE(ended(s)) << "reach ended " << sdk::to_string(s);
  }
  // A target far out of reach fails as unreachable.
  ManipulationRequest far = reach();
  far.target.translation() = Eigen::Vector3d(50, 0, 0);
  EXPECT_EQ(run(far), MotionStatus::Failed);
  EXPECT_EQ(subject_->failure().reason, ManipulationFailure::Unreachable)
      << subject_->failure().detail;
}

TEST_P(ManipulationContract, ReproduceRunsToAnEnd) {
  const MotionStatus s = run(reproduce(true));
  EXPECT_TRUE(ended(s)) << "reproducing a converging policy ended " << sdk::to_string(s);
}

TEST_P(ManipulationContract, StopPreemptsARequest) {
  Manipulation& arm = *subject_;
  // Whichever of these is still running after a few updates gets stopped.
  const ManipulationRequest candidates[] = {reproduce(false), reach(),
                                            request(ManipulationRequest::Grasp)};
  for (const auto& r : candidates) {
    arm.request(r);
    updates(3);
    if (arm.status() != MotionStatus::Running) continue;
    arm.request(ManipulationRequest::stop());
    EXPECT_EQ(detail::drive(arm, *plant_, kMaxUpdates), MotionStatus::Stopped);
    // Stopped means held: the joints stay where they are.
    const Eigen::VectorXd before = plant_->state().position;
    updates(50);
    EXPECT_LT((plant_->state().position - before).norm(), 1e-3) << "the arm moved after Stop";
    EXPECT_EQ(arm.status(), MotionStatus::Stopped) << "a stopped request stays stopped";
    EXPECT_EQ(arm.failure().reason, ManipulationFailure::None);
    return;
  }
  GTEST_SKIP() << "every request ended within 3 updates; nothing to pre-empt";
}

TEST_P(ManipulationContract, MalformedRequestsAreRefused) {
  Manipulation& arm = *subject_;
  ManipulationRequest no_policy = request(ManipulationRequest::Reproduce);
  EXPECT_THROW(arm.request(no_policy), std::invalid_argument) << "Reproduce without a policy";
  ManipulationRequest wrong = reproduce(true);
  wrong.policy = std::make_shared<TestPolicy>(true, 5);
  EXPECT_THROW(arm.request(wrong), std::invalid_argument) << "a 5-D policy";
  EXPECT_THROW(arm.request(reach("middle")), std::invalid_argument) << "unknown arm";
  EXPECT_THROW(arm.request(request(ManipulationRequest::Grasp, "")), std::invalid_argument)
      << "empty arm name";
  ManipulationRequest no_object = request(ManipulationRequest::Grasp);
  no_object.object.clear();
  EXPECT_THROW(arm.request(no_object), std::invalid_argument) << "Grasp of no object";
  ManipulationRequest nan_target = reach();
  nan_target.target.translation().x() = kNaN;
  EXPECT_THROW(arm.request(nan_target), std::invalid_argument) << "non-finite target";
  ManipulationRequest nan_frame = reach();
  nan_frame.frame_pose.linear()(0, 0) = kNaN;
  EXPECT_THROW(arm.request(nan_frame), std::invalid_argument) << "non-finite frame pose";
  ManipulationRequest zero_tolerance = reach();
  zero_tolerance.tolerance_m = 0;
  EXPECT_THROW(arm.request(zero_tolerance), std::invalid_argument) << "zero tolerance";
  ManipulationRequest no_time = reach();
  no_time.duration_s = -1;
  EXPECT_THROW(arm.request(no_time), std::invalid_argument) << "negative duration";
  ManipulationRequest no_speed = reproduce(true);
  no_speed.speed_scale = 0;
  EXPECT_THROW(arm.request(no_speed), std::invalid_argument) << "zero speed scale";
  EXPECT_EQ(arm.status(), MotionStatus::Idle) << "refused requests changed the status";
  EXPECT_THROW(arm.update(plant_->state(), plant_->sensors(), kNaN, plant_->names()),
               std::invalid_argument)
      << "update with dt NaN";
  EXPECT_THROW(arm.update(plant_->state(), plant_->sensors(), -0.01, plant_->names()),
               std::invalid_argument)
      << "update with a negative dt";
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().z() = kNaN;
  EXPECT_THROW(arm.update_frame("contract_target", bad), std::invalid_argument)
      << "a non-finite frame pose";
  // A refused request leaves the component able to take a good one.
  EXPECT_TRUE(ended(run(reach())));
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(ManipulationContract);
INSTANTIATE_TEST_SUITE_P(Contract, ManipulationContract,
                         ::testing::ValuesIn(subjects(sdk::Kind::Manipulation)),
                         detail::subject_test_name);

}  // namespace rhr::testing
