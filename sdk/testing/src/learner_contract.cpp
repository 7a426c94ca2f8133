// The learner contract (learner.hpp): converging demonstrations give a model whose policy
// rests at the target and brings every start there; malformed sets and unknown methods
// are refused; progress is reported and can cancel the run.

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "rhr/sdk/learner.hpp"
#include "suite_support.hpp"

namespace rhr::testing {
namespace {

using sdk::DemonstrationSet;
using sdk::Learner;
using sdk::LearnProgress;
using sdk::SkillModel;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class LearnerContract : public detail::ContractTest<Learner> {};

// Three 2-D demonstrations of x(t) = x0 exp(-2t), 100 samples over 3 s, converging to
// the origin; velocities given unless `with_velocity` is false.
DemonstrationSet converging_demos(bool with_velocity = true) {
  DemonstrationSet set;
  set.state_names = {"x", "y"};
  set.frame = "contract_target";
  const std::vector<Eigen::Vector2d> starts = {{1.0, 0.5}, {-0.8, 1.2}, {0.3, -1.0}};
  for (std::size_t k = 0; k < starts.size(); ++k) {
    sdk::Demonstration d;
    d.id = static_cast<int>(k) + 1;
    d.time_s = Eigen::VectorXd::LinSpaced(100, 0.0, 3.0);
    d.position.resize(2, 100);
    for (Eigen::Index i = 0; i < 100; ++i) {
      d.position.col(i) = starts[k] * std::exp(-2.0 * d.time_s[i]);
    }
    if (with_velocity) d.velocity = -2.0 * d.position;
    set.demos.push_back(d);
  }
  return set;
}

double typical_speed(const DemonstrationSet& set) {
  double sum = 0;
  Eigen::Index n = 0;
  for (const auto& d : set.demos) {
    for (Eigen::Index i = 0; i < d.position.cols(); ++i) {
      sum += (-2.0 * d.position.col(i)).norm();
      ++n;
    }
  }
  return sum / static_cast<double>(n);
}

bool keep_going(const LearnProgress&) { return true; }

// Checks the model's documented shape: D names, K priors summing to 1, K means of 2D,
// K symmetric 2D x 2D covariances, margins empty or one per component.
void expect_well_formed(const SkillModel& model, const DemonstrationSet& set,
                        const std::vector<std::string>& methods) {
  const std::size_t d = set.state_names.size();
  EXPECT_EQ(model.dimension(), d);
  EXPECT_EQ(model.state_names, set.state_names);
  EXPECT_EQ(model.frame, set.frame) << "the model keeps the demonstrations' frame";
  EXPECT_NE(std::find(methods.begin(), methods.end(), model.method), methods.end())
      << "model method '" << model.method << "' is not one of methods()";
  ASSERT_EQ(model.target.size(), static_cast<Eigen::Index>(d));
  EXPECT_TRUE(model.target.allFinite());
  const std::size_t k = model.components();
  ASSERT_GE(k, 1u);
  EXPECT_TRUE((model.priors.array() >= 0).all()) << "priors are probabilities";
  EXPECT_NEAR(model.priors.sum(), 1.0, 1e-6);
  ASSERT_EQ(model.means.size(), k);
  ASSERT_EQ(model.covariances.size(), k);
  for (std::size_t c = 0; c < k; ++c) {
    EXPECT_EQ(model.means[c].size(), static_cast<Eigen::Index>(2 * d)) << "component " << c;
    EXPECT_TRUE(model.means[c].allFinite()) << "component " << c;
    const Eigen::MatrixXd& s = model.covariances[c];
    ASSERT_EQ(s.rows(), static_cast<Eigen::Index>(2 * d)) << "component " << c;
    ASSERT_EQ(s.cols(), static_cast<Eigen::Index>(2 * d)) << "component " << c;
    EXPECT_TRUE(s.allFinite()) << "component " << c;
    EXPECT_LE((s - s.transpose()).cwiseAbs().maxCoeff(), 1e-9 * (1 + s.cwiseAbs().maxCoeff()))
        << "covariance " << c << " is not symmetric";
  }
  EXPECT_TRUE(model.stability_margins.empty() || model.stability_margins.size() == k)
      << "one stability margin per component, or none";
  for (double m : model.stability_margins) EXPECT_FALSE(std::isnan(m));
}

TEST_P(LearnerContract, DeclaresItsMethods) {
  const auto methods = subject_->methods();
  ASSERT_FALSE(methods.empty());
  std::set<std::string> seen;
  for (const auto& m : methods) {
    EXPECT_FALSE(m.empty());
    EXPECT_TRUE(seen.insert(m).second) << "method '" << m << "' repeats";
  }
}

TEST_P(LearnerContract, LearnsAConvergingSkill) {
  Learner& learner = *subject_;
  const DemonstrationSet set = converging_demos();
  const SkillModel model = learner.learn(set, keep_going);
  ASSERT_NO_FATAL_FAILURE(expect_well_formed(model, set, learner.methods()));
  EXPECT_LT(model.target.norm(), 0.05) << "the demonstrations end at the origin";

  const auto policy = learner.policy(model);
  ASSERT_NE(policy, nullptr);
  ASSERT_EQ(policy->dimension(), 2u);
  const double speed = typical_speed(set);
  const Eigen::VectorXd at_target = policy->velocity(model.target);
  ASSERT_EQ(at_target.size(), 2);
  EXPECT_LT(at_target.norm(), 1e-2 * speed) << "the policy does not rest at its target";

  // Euler-integrate from each demonstration's start for 10 s.
  for (const auto& d : set.demos) {
    Eigen::VectorXd x = d.position.col(0);
    const double start_distance = (x - model.target).norm();
    for (int i = 0; i < 1000; ++i) {
      const Eigen::VectorXd v = policy->velocity(x);
      ASSERT_TRUE(v.allFinite()) << "demo " << d.id << ", step " << i;
      x += 0.01 * v;
    }
    EXPECT_LT((x - model.target).norm(), 0.05 * start_distance)
        << "from the start of demo " << d.id << " the policy ends at " << x.transpose();
  }
}

TEST_P(LearnerContract, EstimatesMissingVelocities) {
  Learner& learner = *subject_;
  const DemonstrationSet set = converging_demos(false);
  SkillModel model;
  ASSERT_NO_THROW(model = learner.learn(set, keep_going))
      << "velocities may be left empty for the learner to estimate";
  ASSERT_NO_FATAL_FAILURE(expect_well_formed(model, set, learner.methods()));
  const auto policy = learner.policy(model);
  ASSERT_NE(policy, nullptr);
  for (const auto& d : set.demos) {
    Eigen::VectorXd x = d.position.col(0);
    const double start_distance = (x - model.target).norm();
    for (int i = 0; i < 1000; ++i) x += 0.01 * policy->velocity(x);
    EXPECT_LT((x - model.target).norm(), 0.1 * start_distance) << "demo " << d.id;
  }
}

TEST_P(LearnerContract, PolicyRefusesStatesOfAnotherSize) {
  Learner& learner = *subject_;
  const auto policy = learner.policy(learner.learn(converging_demos(), keep_going));
  ASSERT_NE(policy, nullptr);
  EXPECT_THROW(policy->velocity(Eigen::VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_THROW(policy->velocity(Eigen::VectorXd::Zero(1)), std::invalid_argument);
  EXPECT_THROW(policy->velocity(Eigen::VectorXd()), std::invalid_argument);
}

TEST_P(LearnerContract, RefusesMalformedDemonstrations) {
  Learner& learner = *subject_;
  auto expect_refused = [&](const DemonstrationSet& set, const char* what) {
    EXPECT_THROW(learner.learn(set, keep_going), std::invalid_argument) << what;
  };
  DemonstrationSet empty = converging_demos();
  empty.demos.clear();
  expect_refused(empty, "no demonstrations");

  DemonstrationSet rows = converging_demos();
  rows.demos[1].position.conservativeResize(3, Eigen::NoChange);
  rows.demos[1].position.row(2).setZero();
  rows.demos[1].velocity.conservativeResize(3, Eigen::NoChange);
  rows.demos[1].velocity.row(2).setZero();
  expect_refused(rows, "a demonstration with 3 states where 2 are named");

  DemonstrationSet vel = converging_demos();
  vel.demos[0].velocity = Eigen::MatrixXd::Zero(2, 50);
  expect_refused(vel, "velocity with fewer samples than position");

  DemonstrationSet times = converging_demos();
  times.demos[2].time_s.conservativeResize(80);
  expect_refused(times, "time stamps and samples differ in number");

  DemonstrationSet nan = converging_demos();
  nan.demos[0].position(1, 40) = kNaN;
  expect_refused(nan, "NaN position");

  DemonstrationSet inf = converging_demos();
  inf.demos[2].velocity(0, 10) = std::numeric_limits<double>::infinity();
  expect_refused(inf, "infinite velocity");

  DemonstrationSet nan_time = converging_demos();
  nan_time.demos[1].time_s[5] = kNaN;
  expect_refused(nan_time, "NaN time stamp");
}

TEST_P(LearnerContract, PolicyOfAnUnknownMethodIsRefused) {
  Learner& learner = *subject_;
  SkillModel model = learner.learn(converging_demos(), keep_going);
  model.method = "no_such_method";
  EXPECT_THROW(learner.policy(model), std::invalid_argument);
}

TEST_P(LearnerContract, ReportsProgress) {
  Learner& learner = *subject_;
  std::vector<LearnProgress> reports;
  learner.learn(converging_demos(), [&](const LearnProgress& p) {
    reports.push_back(p);
    return true;
  });
  ASSERT_FALSE(reports.empty()) << "the progress callback was never called";
  for (const auto& p : reports) {
    EXPECT_GE(p.fraction, 0.0) << p.stage;
    EXPECT_LE(p.fraction, 1.0) << p.stage;
    EXPECT_FALSE(p.stage.empty());
    EXPECT_FALSE(std::isnan(p.objective)) << p.stage;
  }
}

TEST_P(LearnerContract, ProgressCallbackCanCancel) {
  Learner& learner = *subject_;
  const DemonstrationSet set = converging_demos();
  int calls = 0;
  LearnProgress first;
  bool threw = false;
  try {
    learner.learn(set, [&](const LearnProgress& p) {
      if (calls++ == 0) first = p;
      return false;
    });
  } catch (const std::runtime_error&) {
    threw = true;
  }
  ASSERT_GE(calls, 1) << "the progress callback was never called";
  // A run already complete at its first report has nothing left to cancel.
  if (first.fraction < 1.0) {
    EXPECT_TRUE(threw) << "cancelling at '" << first.stage << "' (" << first.fraction
                       << ") did not throw std::runtime_error";
    EXPECT_EQ(calls, 1) << "the run went on reporting after it was cancelled";
  }
  // A cancelled run leaves the learner usable.
  const SkillModel model = learner.learn(set, keep_going);
  EXPECT_EQ(model.dimension(), 2u);
}

TEST_P(LearnerContract, RunsRepeatExactly) {
  const DemonstrationSet set = converging_demos();
  const auto other = fresh();
  ASSERT_NE(other, nullptr);
  const auto p1 = subject_->policy(subject_->learn(set, keep_going));
  const auto p2 = other->policy(other->learn(set, keep_going));
  ASSERT_NE(p1, nullptr);
  ASSERT_NE(p2, nullptr);
  for (double x = -1.0; x <= 1.0; x += 0.5) {
    for (double y = -1.0; y <= 1.0; y += 0.5) {
      const Eigen::Vector2d s(x, y);
      const Eigen::VectorXd v1 = p1->velocity(s), v2 = p2->velocity(s);
      EXPECT_LE((v1 - v2).norm(), 1e-9 * (1 + v1.norm()))
          << "two instances with the same seed learned different policies at " << s.transpose();
    }
  }
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(LearnerContract);
INSTANTIATE_TEST_SUITE_P(Contract, LearnerContract,
                         ::testing::ValuesIn(subjects(sdk::Kind::Learner)),
                         detail::subject_test_name);

}  // namespace rhr::testing
