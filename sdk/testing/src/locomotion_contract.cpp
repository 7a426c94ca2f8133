// The locomotion contract (locomotion.hpp, interface 2.0): requests run from Running to
// Completed, Stop pre-empts them and ends with both feet down, malformed requests are
// refused, only the controlled joints are ever commanded and never with a non-finite
// value, the walker reports its phase and footsteps, and failure() is empty unless a
// request failed.

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "motion_support.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/types.hpp"
#include "suite_support.hpp"

namespace rhr::testing {
namespace {

using sdk::Locomotion;
using sdk::LocomotionRequest;
using sdk::MotionStatus;

constexpr int kMaxUpdates = 100000;  // 1000 s at 100 Hz
using rhr::sdk::kPi;

class LocomotionContract : public detail::ContractTest<Locomotion> {
 protected:
  void SetUp() override {
    ContractTest::SetUp();
    if (HasFatalFailure()) return;
    const auto joints = subject_->controlled_joints();
    ASSERT_FALSE(joints.empty()) << "a locomotion component commands some joints";
    plant_ = std::make_unique<detail::EchoPlant>(joints);
  }

  // Sends `request`, checks it is Running, drives it and returns the final status.
  MotionStatus run(const LocomotionRequest& request) {
    subject_->request(request);
    EXPECT_EQ(subject_->status(), MotionStatus::Running) << "right after the request";
    const MotionStatus end = detail::drive(*subject_, *plant_, kMaxUpdates);
    if (end != MotionStatus::Failed) {
      EXPECT_EQ(subject_->failure().reason, sdk::LocomotionFailure::None)
          << "a request that did not fail has a failure: " << subject_->failure().detail;
    }
    return end;
  }

  // One update of `dt` against the plant.
  void step(double dt = 0.01) { plant_->apply(detail::next_command(*subject_, *plant_, dt), dt); }

  std::unique_ptr<detail::EchoPlant> plant_;
};

LocomotionRequest walk(int steps) {
  LocomotionRequest r;
  r.type = LocomotionRequest::Walk;
  r.steps = steps;
  return r;
}

LocomotionRequest turn(double angle) {
  LocomotionRequest r;
  r.type = LocomotionRequest::Turn;
  r.angle_rad = angle;
  return r;
}

LocomotionRequest go_to(double x, double y) {
  LocomotionRequest r;
  r.type = LocomotionRequest::GoTo;
  r.x = x;
  r.y = y;
  return r;
}

LocomotionRequest sidestep(int steps) {
  LocomotionRequest r;
  r.type = LocomotionRequest::Sidestep;
  r.steps = steps;
  return r;
}

bool feet_down(sdk::GaitPhase p) {
  return p == sdk::GaitPhase::Standing || p == sdk::GaitPhase::DoubleSupport;
}

double wrap(double angle) { return std::remainder(angle, 2 * kPi); }

void expect_sane(const sdk::Pose2D& p) {
  EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta))
      << "odometry (" << p.x << ", " << p.y << ", " << p.theta << ")";
  EXPECT_GE(p.confidence, 0.0);
  EXPECT_LE(p.confidence, 1.0);
}

TEST_P(LocomotionContract, StartsIdleAtTheOrigin) {
  Locomotion& loco = *subject_;
  const auto joints = loco.controlled_joints();
  EXPECT_EQ(std::set<std::string>(joints.begin(), joints.end()).size(), joints.size())
      << "controlled joints repeat";
  for (const auto& j : joints) EXPECT_FALSE(j.empty());
  EXPECT_EQ(loco.status(), MotionStatus::Idle);
  const auto start = loco.odometry();
  expect_sane(start);
  EXPECT_NEAR(start.x, 0, 1e-9) << "odometry counts from the start";
  EXPECT_NEAR(start.y, 0, 1e-9);
  EXPECT_NEAR(wrap(start.theta), 0, 1e-9);
  // Idle updates command only controlled joints and start nothing.
  for (int i = 0; i < 50; ++i) step();
  EXPECT_EQ(loco.status(), MotionStatus::Idle);
  EXPECT_EQ(loco.controlled_joints(), joints) << "controlled joints changed";
  EXPECT_TRUE(feet_down(loco.state().phase)) << sdk::to_string(loco.state().phase);
  EXPECT_EQ(loco.failure().reason, sdk::LocomotionFailure::None);
}

TEST_P(LocomotionContract, ReportsPhaseAndFootstepsWhileWalking) {
  Locomotion& loco = *subject_;
  loco.request(walk(4));
  bool planned = false, one_foot = false;
  for (int i = 0; i < kMaxUpdates && loco.status() == MotionStatus::Running; ++i) {
    step();
    const sdk::LocomotionState s = loco.state();
    planned = planned || !s.footsteps.empty();
    one_foot = one_foot || !feet_down(s.phase);
    for (const auto& f : s.footsteps) {
      ASSERT_TRUE(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.theta))
          << "footstep (" << f.x << ", " << f.y << ", " << f.theta << ")";
    }
    ASSERT_TRUE(s.com.allFinite() && s.zmp_planned.allFinite());
  }
  EXPECT_EQ(loco.status(), MotionStatus::Completed);
  EXPECT_TRUE(planned) << "walking four steps never reported a planned footstep";
  EXPECT_TRUE(one_foot) << "walking four steps never stood on one foot";
  EXPECT_TRUE(feet_down(loco.state().phase)) << "a completed walk ends with both feet down";
}

TEST_P(LocomotionContract, SidesteppingMovesSideways) {
  EXPECT_EQ(run(sidestep(2)), MotionStatus::Completed);
  const auto left = subject_->odometry();
  expect_sane(left);
  EXPECT_GT(left.y, 1e-3) << "positive sidesteps go to the left";
  EXPECT_EQ(run(sidestep(-2)), MotionStatus::Completed);
  EXPECT_LT(subject_->odometry().y, left.y) << "negative sidesteps go to the right";
}

TEST_P(LocomotionContract, GoToReachesTheAskedHeading) {
  LocomotionRequest r = go_to(0.3, -0.1);
  r.heading_rad = 1.0;
  EXPECT_EQ(run(r), MotionStatus::Completed);
  const auto p = subject_->odometry();
  expect_sane(p);
  EXPECT_LT(std::hypot(p.x - 0.3, p.y + 0.1), 0.15) << "(" << p.x << ", " << p.y << ")";
  EXPECT_NEAR(wrap(p.theta - 1.0), 0, 0.2) << "heading " << p.theta << ", asked 1.0";
}

TEST_P(LocomotionContract, AGivenGaitIsUsed) {
  // Twice the step length covers about twice the distance in the same number of steps.
  LocomotionRequest shortsteps = walk(4), longsteps = walk(4);
  shortsteps.step_length_m = 0.02;
  longsteps.step_length_m = 0.04;
  EXPECT_EQ(run(shortsteps), MotionStatus::Completed);
  const double a = subject_->odometry().x;
  EXPECT_EQ(run(longsteps), MotionStatus::Completed);
  const double b = subject_->odometry().x - a;
  EXPECT_GT(a, 0);
  EXPECT_GT(b, 1.4 * a) << "4 steps of 2 cm moved " << a << " m, 4 of 4 cm " << b << " m";
}

TEST_P(LocomotionContract, WalkingForwardCompletesAndMoves) {
  EXPECT_EQ(run(walk(4)), MotionStatus::Completed);
  const auto p = subject_->odometry();
  expect_sane(p);
  EXPECT_GT(std::hypot(p.x, p.y), 1e-3) << "four steps moved the odometry nowhere";
  EXPECT_GT(p.x, 0) << "forward is +x of the odometry frame at the start";
}

TEST_P(LocomotionContract, WalkingBackwardCompletes) {
  EXPECT_EQ(run(walk(-2)), MotionStatus::Completed);
  const auto p = subject_->odometry();
  expect_sane(p);
  EXPECT_LT(p.x, 0) << "backward steps move against the starting heading";
}

TEST_P(LocomotionContract, TurningCompletesInTheAskedDirection) {
  EXPECT_EQ(run(turn(0.5)), MotionStatus::Completed);
  const double left = wrap(subject_->odometry().theta);
  EXPECT_GT(left, 0) << "a positive angle turns counter-clockwise";
  EXPECT_EQ(run(turn(-0.5)), MotionStatus::Completed);
  EXPECT_LT(wrap(subject_->odometry().theta), left) << "a negative angle turns clockwise";
  expect_sane(subject_->odometry());
}

TEST_P(LocomotionContract, GoToCompletesAtTheTarget) {
  EXPECT_EQ(run(go_to(0.4, 0.2)), MotionStatus::Completed);
  const auto p = subject_->odometry();
  expect_sane(p);
  EXPECT_LT(std::hypot(p.x - 0.4, p.y - 0.2), 0.15)
      << "GoTo completed at (" << p.x << ", " << p.y << "), asked (0.4, 0.2)";
}

TEST_P(LocomotionContract, RequestsCanFollowOneAnother) {
  EXPECT_EQ(run(walk(2)), MotionStatus::Completed);
  EXPECT_EQ(run(turn(0.3)), MotionStatus::Completed);
  EXPECT_EQ(run(walk(1)), MotionStatus::Completed);
}

TEST_P(LocomotionContract, StopPreemptsARequest) {
  Locomotion& loco = *subject_;
  loco.request(walk(1000));
  // Stop when a foot is in the air, so that stopping has to finish the step.
  int i = 0;
  for (; i < 5000 && feet_down(loco.state().phase); ++i) step();
  for (int k = 0; k < 5; ++k) step();
  ASSERT_EQ(loco.status(), MotionStatus::Running) << "1000 steps take longer than that";
  LocomotionRequest stop;
  stop.type = LocomotionRequest::Stop;
  loco.request(stop);
  EXPECT_EQ(detail::drive(loco, *plant_, kMaxUpdates), MotionStatus::Stopped);
  EXPECT_TRUE(feet_down(loco.state().phase))
      << "a stop ends with both feet down, not " << sdk::to_string(loco.state().phase);
  for (int k = 0; k < 100; ++k) step();
  EXPECT_EQ(loco.status(), MotionStatus::Stopped) << "a stopped request stays stopped";
  EXPECT_TRUE(feet_down(loco.state().phase));
  expect_sane(loco.odometry());
}

TEST_P(LocomotionContract, MalformedRequestsAreRefused) {
  Locomotion& loco = *subject_;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(loco.request(walk(0)), std::invalid_argument) << "walk 0 steps";
  EXPECT_THROW(loco.request(turn(nan)), std::invalid_argument) << "turn NaN";
  EXPECT_THROW(loco.request(turn(inf)), std::invalid_argument) << "turn inf";
  EXPECT_THROW(loco.request(go_to(nan, 0)), std::invalid_argument) << "go to (NaN, 0)";
  EXPECT_THROW(loco.request(go_to(0, -inf)), std::invalid_argument) << "go to (0, -inf)";
  EXPECT_THROW(loco.request(sidestep(0)), std::invalid_argument) << "sidestep 0 steps";
  LocomotionRequest r = go_to(1, 1);
  r.heading_rad = nan;
  EXPECT_THROW(loco.request(r), std::invalid_argument) << "go to with a NaN heading";
  r = walk(2);
  r.step_length_m = -0.05;
  EXPECT_THROW(loco.request(r), std::invalid_argument) << "negative step length";
  r = walk(2);
  r.step_period_s = 0;
  EXPECT_THROW(loco.request(r), std::invalid_argument) << "zero step period";
  r.step_period_s = nan;
  EXPECT_THROW(loco.request(r), std::invalid_argument) << "NaN step period";
  EXPECT_EQ(loco.status(), MotionStatus::Idle) << "refused requests changed the status";
  EXPECT_THROW(loco.update(plant_->state(), plant_->sensors(), nan, plant_->names()),
               std::invalid_argument)
      << "update with dt NaN";
  EXPECT_THROW(loco.update(plant_->state(), plant_->sensors(), -0.01, plant_->names()),
               std::invalid_argument)
      << "update with a negative dt";
  // A refused request leaves the component able to take a good one.
  EXPECT_EQ(run(walk(1)), MotionStatus::Completed);
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(LocomotionContract);
INSTANTIATE_TEST_SUITE_P(Contract, LocomotionContract,
                         ::testing::ValuesIn(subjects(sdk::Kind::Locomotion)),
                         detail::subject_test_name);

}  // namespace rhr::testing
