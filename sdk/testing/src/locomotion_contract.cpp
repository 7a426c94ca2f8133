// The locomotion contract (locomotion.hpp): requests run from Running to Completed, Stop
// pre-empts them, malformed requests are refused, and only the controlled joints are
// ever commanded.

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
    return detail::drive(*subject_, *plant_, kMaxUpdates);
  }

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
  for (int i = 0; i < 50; ++i) plant_->apply(loco.update(plant_->state(), plant_->names()), 0.01);
  EXPECT_EQ(loco.status(), MotionStatus::Idle);
  EXPECT_EQ(loco.controlled_joints(), joints) << "controlled joints changed";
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
  for (int i = 0; i < 20; ++i) plant_->apply(loco.update(plant_->state(), plant_->names()), 0.01);
  ASSERT_EQ(loco.status(), MotionStatus::Running) << "1000 steps take longer than 0.2 s";
  LocomotionRequest stop;
  stop.type = LocomotionRequest::Stop;
  loco.request(stop);
  EXPECT_EQ(detail::drive(loco, *plant_, kMaxUpdates), MotionStatus::Stopped);
  for (int i = 0; i < 100; ++i) plant_->apply(loco.update(plant_->state(), plant_->names()), 0.01);
  EXPECT_EQ(loco.status(), MotionStatus::Stopped) << "a stopped request stays stopped";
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
  // A refused request leaves the component able to take a good one.
  EXPECT_EQ(run(walk(1)), MotionStatus::Completed);
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(LocomotionContract);
INSTANTIATE_TEST_SUITE_P(Contract, LocomotionContract,
                         ::testing::ValuesIn(subjects(sdk::Kind::Locomotion)),
                         detail::subject_test_name);

}  // namespace rhr::testing
