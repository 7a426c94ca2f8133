// The demonstrator contract (demonstrator.hpp): at least one demonstration, indices
// outside [0, count) refused, every demonstration over within its duration, and each one
// a demonstration at all: its guidance moves the compliant hand.

#include <algorithm>
#include <climits>
#include <cmath>
#include <stdexcept>

#include "rhr/sdk/demonstrator.hpp"
#include "suite_support.hpp"

namespace rhr::testing {
namespace {

using sdk::Demonstrator;
using sdk::Guidance;

constexpr double kDt = 0.01;
// How far the hand gives way to the teacher's force: a compliant, passive arm.
constexpr double kCompliance = 0.02;  // m / (N·s)

class DemonstratorContract : public detail::ContractTest<Demonstrator> {};

sdk::JointState arm_state(double t) {
  sdk::JointState s;
  s.time_s = t;
  s.position = Eigen::VectorXd::Zero(7);
  s.velocity = Eigen::VectorXd::Zero(7);
  s.effort = Eigen::VectorXd::Zero(7);
  return s;
}

// Runs demonstration `index` against a compliant hand; returns the time guide() first
// said finished, or a negative value when it never did within duration_s(). `moved`, when
// given, is set to how far the hand ended from where it started.
double run_demonstration(Demonstrator& demonstrator, int index, double* moved = nullptr) {
  const double duration = demonstrator.duration_s();
  if (!std::isfinite(duration) || duration <= 0) return -1;
  demonstrator.begin(index, arm_state(0));
  const Eigen::Vector3d start(0.3, -0.2, 0.3);
  Eigen::Vector3d hand = start;
  // Simulating more than an hour would only say what a declared duration says already.
  const double horizon = std::min(duration, 3600.0);
  for (long i = 0;; ++i) {
    const double t = std::min(static_cast<double>(i) * kDt, horizon);
    const Guidance g = demonstrator.guide(t, arm_state(t), hand);
    Eigen::Vector3d force = Eigen::Vector3d::Zero();
    for (const auto& w : g.wrenches) {
      EXPECT_FALSE(w.link.empty()) << "a wrench names no link";
      EXPECT_TRUE(w.wrench.force.allFinite() && w.wrench.torque.allFinite() && w.point.allFinite())
          << "non-finite wrench on '" << w.link << "' at t=" << t;
      EXPECT_TRUE(std::isfinite(w.duration_s) && w.duration_s >= 0) << w.link;
      if (w.wrench.force.allFinite()) force += w.wrench.force;
    }
    if (g.finished || t >= horizon) {
      if (moved) *moved = (hand - start).norm();
      return g.finished ? t : -1;
    }
    hand += kCompliance * force * kDt;
  }
}

TEST_P(DemonstratorContract, HasDemonstrationsOfBoundedLength) {
  EXPECT_GT(subject_->demonstration_count(), 0);
  const double d = subject_->duration_s();
  EXPECT_TRUE(std::isfinite(d)) << "duration_s() bounds each demonstration";
  EXPECT_GT(d, 0);
}

TEST_P(DemonstratorContract, IndicesOutsideTheCountAreRefused) {
  Demonstrator& demonstrator = *subject_;
  const int count = demonstrator.demonstration_count();
  for (int index : {-1, count, count + 5, INT_MIN}) {
    EXPECT_THROW(demonstrator.begin(index, arm_state(0)), std::out_of_range)
        << "begin(" << index << ")";
  }
  EXPECT_NO_THROW(demonstrator.begin(count - 1, arm_state(0)));
}

TEST_P(DemonstratorContract, EveryDemonstrationFinishesWithinItsDuration) {
  Demonstrator& demonstrator = *subject_;
  const int count = std::min(demonstrator.demonstration_count(), 20);
  ASSERT_GT(count, 0);
  for (int i = 0; i < count; ++i) {
    const double finished_at = run_demonstration(demonstrator, i);
    EXPECT_GE(finished_at, 0) << "demonstration " << i << " not finished after "
                              << demonstrator.duration_s() << " s";
  }
  // begin() starts over: the first demonstration runs again in full.
  EXPECT_GE(run_demonstration(demonstrator, 0), 0) << "demonstration 0, run again";
}

// A demonstrator that never pushes teaches nothing: the hand, giving way to its wrenches,
// ends each demonstration at least 1 cm from where it began.
TEST_P(DemonstratorContract, EveryDemonstrationMovesTheHand) {
  Demonstrator& demonstrator = *subject_;
  const int count = std::min(demonstrator.demonstration_count(), 20);
  ASSERT_GT(count, 0);
  for (int i = 0; i < count; ++i) {
    double moved = 0;
    run_demonstration(demonstrator, i, &moved);
    EXPECT_GE(moved, 0.01) << "demonstration " << i << " moved the compliant hand " << moved
                           << " m (" << kCompliance << " m per N s): its guidance pushes too "
                           << "little, or not at all";
  }
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(DemonstratorContract);
INSTANTIATE_TEST_SUITE_P(Contract, DemonstratorContract,
                         ::testing::ValuesIn(subjects(sdk::Kind::Demonstrator)),
                         detail::subject_test_name);

}  // namespace rhr::testing
