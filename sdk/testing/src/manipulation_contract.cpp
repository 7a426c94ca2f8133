// The manipulation contract (manipulation.hpp): requests run to an end, Stop pre-empts
// them, malformed requests are refused, and only the controlled joints are commanded.
// The suite cannot know what a robot reaches, so Reach and Reproduce may end Failed;
// Grasp and Release must complete.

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
using sdk::ManipulationRequest;
using sdk::MotionStatus;

constexpr int kMaxUpdates = 100000;  // 1000 s at 100 Hz

// ẋ = -k x, or a rotation about z that never settles.
class TestPolicy : public sdk::Policy {
 public:
  explicit TestPolicy(bool converging) : converging_(converging) {}
  std::size_t dimension() const override { return 3; }
  Eigen::VectorXd velocity(const Eigen::VectorXd& x) const override {
    if (x.size() != 3) throw std::invalid_argument("TestPolicy: state must have 3 entries");
    if (converging_) return -1.5 * x;
    return Eigen::Vector3d(-x[1], x[0], 0.0) + Eigen::Vector3d(0.05, 0.0, 0.0);
  }

 private:
  bool converging_;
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
    return detail::drive(*subject_, *plant_, kMaxUpdates);
  }

  void updates(int n) {
    for (int i = 0; i < n; ++i) {
      plant_->apply(subject_->update(plant_->state(), plant_->names()), 0.01);
    }
  }

  std::unique_ptr<detail::EchoPlant> plant_;
};

ManipulationRequest request(ManipulationRequest::Type type, const std::string& arm = "right") {
  ManipulationRequest r;
  r.type = type;
  r.arm = arm;
  return r;
}

// A target in front of the arm's side of the body, within most arms' reach.
ManipulationRequest reach(const std::string& arm = "right") {
  ManipulationRequest r = request(ManipulationRequest::Reach, arm);
  r.target.translation() = Eigen::Vector3d(0.3, arm == "left" ? 0.15 : -0.15, 0.2);
  return r;
}

ManipulationRequest reproduce(bool converging, const std::string& arm = "right") {
  ManipulationRequest r = request(ManipulationRequest::Reproduce, arm);
  r.target.translation() = Eigen::Vector3d(0.3, arm == "left" ? 0.15 : -0.15, 0.2);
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
  EXPECT_EQ(arm.controlled_joints(), joints) << "controlled joints changed";
}

TEST_P(ManipulationContract, GraspAndReleaseComplete) {
  for (const std::string side : {"right", "left"}) {
    SCOPED_TRACE(side + " arm");
    EXPECT_EQ(run(request(ManipulationRequest::Grasp, side)), MotionStatus::Completed);
    EXPECT_EQ(run(request(ManipulationRequest::Release, side)), MotionStatus::Completed);
  }
}

TEST_P(ManipulationContract, ReachRunsToAnEnd) {
  for (const std::string side : {"right", "left"}) {
    SCOPED_TRACE(side + " arm");
    const MotionStatus s = run(reach(side));
    EXPECT_TRUE(ended(s)) << "reach ended " << sdk::to_string(s);
  }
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
    arm.request(request(ManipulationRequest::Stop));
    EXPECT_EQ(detail::drive(arm, *plant_, kMaxUpdates), MotionStatus::Stopped);
    updates(50);
    EXPECT_EQ(arm.status(), MotionStatus::Stopped) << "a stopped request stays stopped";
    return;
  }
  GTEST_SKIP() << "every request ended within 3 updates; nothing to pre-empt";
}

TEST_P(ManipulationContract, MalformedRequestsAreRefused) {
  Manipulation& arm = *subject_;
  ManipulationRequest no_policy = request(ManipulationRequest::Reproduce);
  EXPECT_THROW(arm.request(no_policy), std::invalid_argument) << "Reproduce without a policy";
  EXPECT_THROW(arm.request(reach("middle")), std::invalid_argument) << "unknown arm";
  EXPECT_THROW(arm.request(request(ManipulationRequest::Grasp, "")), std::invalid_argument)
      << "empty arm name";
  ManipulationRequest nan_target = reach();
  nan_target.target.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(arm.request(nan_target), std::invalid_argument) << "non-finite target";
  // A refused request leaves the component able to take a good one.
  EXPECT_EQ(run(request(ManipulationRequest::Grasp)), MotionStatus::Completed);
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(ManipulationContract);
INSTANTIATE_TEST_SUITE_P(Contract, ManipulationContract,
                         ::testing::ValuesIn(subjects(sdk::Kind::Manipulation)),
                         detail::subject_test_name);

}  // namespace rhr::testing
