// The plant contract (plant.hpp): joints, limits, time, command checking and the
// optional capabilities, each refused cleanly when absent.

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>

#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/plant.hpp"
#include "suite_support.hpp"

namespace rhr::testing {
namespace {

using sdk::JointCommand;
using sdk::JointLimits;
using sdk::JointMode;
using sdk::Plant;

constexpr double kDt = 1e-3;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

class PlantContract : public detail::ContractTest<Plant> {};

bool has(const Plant& plant, std::uint32_t capability) {
  return (plant.capabilities() & capability) != 0;
}

bool finite_range(const JointLimits& l) { return std::isfinite(l.lower) && std::isfinite(l.upper); }

// Steps the plant for `seconds` in kDt steps.
void run(Plant& plant, double seconds) {
  const long n = std::lround(seconds / kDt);
  for (long i = 0; i < n; ++i) plant.step(kDt);
}

// How far a test may move a joint: a fraction of its range, at most `cap`.
double room(const JointLimits& l, double cap) {
  return finite_range(l) ? std::min(cap, 0.4 * (l.upper - l.lower)) : cap;
}

// A target `offset` away from `current`, inside the limits, on whichever side has room.
double interior_target(const JointLimits& l, double current, double offset) {
  if (!finite_range(l)) return current + offset;
  const double margin = 0.05 * (l.upper - l.lower);
  if (current + offset <= l.upper - margin) return current + offset;
  if (current - offset >= l.lower + margin) return current - offset;
  return 0.5 * (l.lower + l.upper);
}

// The joint with the widest range (continuous joints first): the easiest one to move.
std::size_t roomiest_joint(const std::vector<JointLimits>& limits) {
  std::size_t best = 0;
  double best_range = -1;
  for (std::size_t i = 0; i < limits.size(); ++i) {
    const double r = finite_range(limits[i]) ? limits[i].upper - limits[i].lower : kInf;
    if (r > best_range) {
      best = i;
      best_range = r;
    }
  }
  return best;
}

// Time a joint needs to travel `distance` at its velocity limit, with slack.
double travel_time(const JointLimits& l, double distance) {
  return std::abs(distance) / std::max(l.velocity, 1e-6) * 1.5 + 0.5;
}

// Commands every joint to hold where it is (clamped into its limits) and lets it settle.
Eigen::VectorXd hold(Plant& plant, double settle_s = 0.3) {
  const auto limits = plant.joint_limits();
  Eigen::VectorXd q = plant.joint_state().position;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const auto& l = limits[static_cast<std::size_t>(i)];
    q[i] = std::clamp(q[i], l.lower, l.upper);
  }
  plant.command(JointCommand::positions(q));
  run(plant, settle_s);
  return plant.joint_state().position;
}

double position_of(const Plant& plant, std::size_t joint) {
  return plant.joint_state().position[static_cast<Eigen::Index>(joint)];
}

// Sends `command` (whose first entry, when `valid_first`, asks `mover` to go to `target`
// and whose later entries are bad), expects exception E, then checks that the valid entry
// was not applied either: `mover` must not head for `target`.
template <class E>
void expect_rejected_whole(Plant& plant, const JointCommand& command, std::size_t mover,
                           double before, double target, const char* what) {
  const double t0 = plant.time_s();
  EXPECT_THROW(plant.command(command), E) << what;
  EXPECT_EQ(plant.time_s(), t0) << what << ": command() must not advance time";
  const JointLimits l = plant.joint_limits()[mover];
  run(plant, std::clamp(travel_time(l, target - before), 0.3, 5.0));
  const double moved = std::abs(position_of(plant, mover) - before);
  EXPECT_LT(moved, 0.25 * std::abs(target - before))
      << what << ": joint " << mover << " moved from " << before << " towards " << target
      << " although the command was refused";
}

// ---------------------------------------------------------------------------------------

TEST_P(PlantContract, JointNamesAreUniqueNonEmptyAndStable) {
  Plant& plant = *subject_;
  const std::vector<std::string> names = plant.joint_names();
  ASSERT_FALSE(names.empty()) << "a plant has at least one joint";
  std::set<std::string> seen;
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_FALSE(names[i].empty()) << "joint " << i << " has an empty name";
    EXPECT_TRUE(seen.insert(names[i]).second) << "joint name '" << names[i] << "' repeats";
    EXPECT_EQ(plant.joint_index(names[i]), i);
  }
  EXPECT_THROW(plant.joint_index("no_such_joint"), std::out_of_range);

  hold(plant);
  plant.step(0.01);
  EXPECT_EQ(plant.joint_names(), names) << "joint names changed after commanding and stepping";
  EXPECT_EQ(plant.joint_state().position.size(), static_cast<Eigen::Index>(names.size()));
}

TEST_P(PlantContract, JointLimitsAreConsistent) {
  Plant& plant = *subject_;
  const auto limits = plant.joint_limits();
  ASSERT_EQ(limits.size(), plant.joint_names().size());
  for (std::size_t i = 0; i < limits.size(); ++i) {
    const auto& l = limits[i];
    const std::string& name = plant.joint_names()[i];
    EXPECT_FALSE(std::isnan(l.lower) || std::isnan(l.upper)) << name;
    EXPECT_LE(l.lower, l.upper) << name;
    EXPECT_GT(l.velocity, 0) << name;
    EXPECT_GT(l.effort, 0) << name;
    EXPECT_TRUE(std::isfinite(l.velocity) && std::isfinite(l.effort)) << name;
  }
}

TEST_P(PlantContract, JointStateIsAlignedWithJointNames) {
  Plant& plant = *subject_;
  const auto n = static_cast<Eigen::Index>(plant.joint_names().size());
  const auto state = plant.joint_state();
  EXPECT_EQ(state.position.size(), n);
  EXPECT_EQ(state.velocity.size(), n);
  EXPECT_EQ(state.effort.size(), n);
  EXPECT_EQ(state.time_s, plant.time_s());
  EXPECT_TRUE(state.position.allFinite());
  EXPECT_TRUE(state.velocity.allFinite());
}

TEST_P(PlantContract, StepAdvancesTimeByExactlyDt) {
  Plant& plant = *subject_;
  const double t0 = plant.time_s();
  EXPECT_TRUE(std::isfinite(t0));
  plant.step(kDt);
  EXPECT_NEAR(plant.time_s(), t0 + kDt, 1e-12);
  plant.step(0.004);
  EXPECT_NEAR(plant.time_s(), t0 + kDt + 0.004, 1e-12);
  const double t1 = plant.time_s();
  plant.step(0.0);
  EXPECT_NEAR(plant.time_s(), t1, 1e-15) << "step(0) is a valid, empty step";
  for (int i = 0; i < 1000; ++i) plant.step(kDt);
  EXPECT_NEAR(plant.time_s(), t1 + 1.0, 1e-9);
  EXPECT_NEAR(plant.joint_state().time_s, plant.time_s(), 1e-12);
  EXPECT_NEAR(plant.sensors().time_s, plant.time_s(), 1e-12);
}

TEST_P(PlantContract, StepRejectsNegativeOrNonFiniteDt) {
  Plant& plant = *subject_;
  hold(plant, 0.05);
  const double t0 = plant.time_s();
  const Eigen::VectorXd q0 = plant.joint_state().position;
  for (double dt : {-1.0, -1e-9, kNaN, kInf, -kInf}) {
    EXPECT_THROW(plant.step(dt), std::invalid_argument) << "step(" << dt << ")";
    EXPECT_EQ(plant.time_s(), t0) << "step(" << dt << ") changed the time";
    EXPECT_TRUE(plant.joint_state().position == q0) << "step(" << dt << ") moved joints";
  }
}

TEST_P(PlantContract, TickStepsByTheTicksDt) {
  Plant& plant = *subject_;
  const double t0 = plant.time_s();
  sdk::TickContext tick;
  tick.time_s = t0;
  tick.dt_s = 0.002;
  plant.tick(tick);
  EXPECT_NEAR(plant.time_s(), t0 + 0.002, 1e-12);
  tick.time_s += tick.dt_s;
  tick.count = 1;
  plant.tick(tick);
  EXPECT_NEAR(plant.time_s(), t0 + 0.004, 1e-12);
}

TEST_P(PlantContract, CommandWithinLimitsIsNotClamped) {
  Plant& plant = *subject_;
  EXPECT_TRUE(plant.command(JointCommand{}).clamped.empty()) << "an empty command is valid";
  const auto limits = plant.joint_limits();
  Eigen::VectorXd q = hold(plant, 0.05);
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const auto& l = limits[static_cast<std::size_t>(i)];
    q[i] = interior_target(l, std::clamp(q[i], l.lower, l.upper), room(l, 0.1));
  }
  EXPECT_TRUE(plant.command(JointCommand::positions(q)).clamped.empty());
  Eigen::VectorXd qd(q.size());
  for (Eigen::Index i = 0; i < qd.size(); ++i) {
    qd[i] = 0.5 * limits[static_cast<std::size_t>(i)].velocity;
  }
  EXPECT_TRUE(plant.command(JointCommand::velocities(qd)).clamped.empty());
}

TEST_P(PlantContract, PositionBeyondLimitsIsClampedAndNeverExceeded) {
  Plant& plant = *subject_;
  const auto limits = plant.joint_limits();
  std::size_t j = limits.size();
  for (std::size_t i = 0; i < limits.size(); ++i) {
    if (finite_range(limits[i]) && (j == limits.size() || limits[i].upper - limits[i].lower >
                                                              limits[j].upper - limits[j].lower)) {
      j = i;
    }
  }
  if (j == limits.size()) GTEST_SKIP() << "no joint has finite limits";
  const JointLimits l = limits[j];
  const bool dynamic = has(plant, Plant::kDynamics);
  // A simulated controller may overshoot a little; a kinematic plant may not at all.
  const double tol = dynamic ? 0.02 + 0.05 * (l.upper - l.lower) : 1e-6;
  hold(plant, 0.05);

  for (const double sign : {1.0, -1.0}) {
    const double limit = sign > 0 ? l.upper : l.lower;
    JointCommand c;
    c.add(j, JointMode::Position, limit + sign * 1.0);
    const auto report = plant.command(c);
    EXPECT_EQ(std::count(report.clamped.begin(), report.clamped.end(), j), 1)
        << "position " << limit + sign * 1.0 << " beyond limit " << limit
        << " not reported as clamped";
    const double duration = std::min(travel_time(l, l.upper - l.lower), 20.0);
    const long steps = std::lround(duration / kDt);
    for (long s = 0; s < steps; ++s) {
      plant.step(kDt);
      if (s % 10 != 0 && s != steps - 1) continue;
      const double q = position_of(plant, j);
      ASSERT_LE(q, l.upper + tol) << "joint " << j
                                  << " beyond its upper limit at t=" << plant.time_s();
      ASSERT_GE(q, l.lower - tol) << "joint " << j
                                  << " beyond its lower limit at t=" << plant.time_s();
    }
    if (!dynamic) {
      EXPECT_NEAR(position_of(plant, j), limit, 1e-3)
          << "the clamped target (the limit) was not reached";
    }
  }
}

TEST_P(PlantContract, VelocityAndTorqueBeyondLimitsAreClamped) {
  Plant& plant = *subject_;
  const auto limits = plant.joint_limits();
  const std::size_t j = roomiest_joint(limits);
  JointCommand fast;
  fast.add(j, JointMode::Velocity, 2 * limits[j].velocity + 1);
  auto report = plant.command(fast);
  EXPECT_EQ(std::count(report.clamped.begin(), report.clamped.end(), j), 1)
      << "velocity beyond the limit not reported as clamped";
  if (has(plant, Plant::kTorqueMode)) {
    JointCommand strong;
    strong.add(j, JointMode::Torque, -(2 * limits[j].effort + 1));
    report = plant.command(strong);
    EXPECT_EQ(std::count(report.clamped.begin(), report.clamped.end(), j), 1)
        << "torque beyond the effort limit not reported as clamped";
  }
  hold(plant, 0.01);
}

TEST_P(PlantContract, JointIndexOutOfRangeRejectsTheWholeCommand) {
  Plant& plant = *subject_;
  const auto limits = plant.joint_limits();
  const std::size_t n = limits.size();
  const std::size_t mover = roomiest_joint(limits);
  const Eigen::VectorXd q0 = hold(plant);
  const double before = q0[static_cast<Eigen::Index>(mover)];
  const double target = interior_target(limits[mover], before, room(limits[mover], 0.5));
  JointCommand c;
  c.add(mover, JointMode::Position, target).add(n, JointMode::Position, 0.0);
  expect_rejected_whole<std::out_of_range>(plant, c, mover, before, target, "joint index n");
  JointCommand far;
  far.add(mover, JointMode::Position, target).add(n + 1000, JointMode::Velocity, 0.0);
  expect_rejected_whole<std::out_of_range>(plant, far, mover, before, target, "joint index n+1000");
}

TEST_P(PlantContract, NonFiniteValueRejectsTheWholeCommand) {
  Plant& plant = *subject_;
  const auto limits = plant.joint_limits();
  const std::size_t n = limits.size();
  const std::size_t mover = roomiest_joint(limits);
  const std::size_t other = n > 1 ? (mover + 1) % n : mover;
  const Eigen::VectorXd q0 = hold(plant);
  const double before = q0[static_cast<Eigen::Index>(mover)];
  const double target = interior_target(limits[mover], before, room(limits[mover], 0.5));
  struct Case {
    JointMode mode;
    double value;
    const char* what;
  };
  for (const Case& k : {Case{JointMode::Position, kNaN, "position NaN"},
                        Case{JointMode::Position, kInf, "position +inf"},
                        Case{JointMode::Velocity, kNaN, "velocity NaN"},
                        Case{JointMode::Velocity, -kInf, "velocity -inf"}}) {
    JointCommand c;
    if (other != mover) c.add(mover, JointMode::Position, target);
    c.add(other, k.mode, k.value);
    expect_rejected_whole<std::invalid_argument>(plant, c, mover, before, target, k.what);
  }
}

TEST_P(PlantContract, ModesBeyondCapabilitiesAreUnsupported) {
  Plant& plant = *subject_;
  const auto limits = plant.joint_limits();
  const std::size_t n = limits.size();
  const std::size_t mover = roomiest_joint(limits);
  const std::size_t other = n > 1 ? (mover + 1) % n : mover;
  const Eigen::VectorXd q0 = hold(plant);
  const double before = q0[static_cast<Eigen::Index>(mover)];
  const double target = interior_target(limits[mover], before, room(limits[mover], 0.5));
  bool checked = false;
  if (!has(plant, Plant::kTorqueMode)) {
    JointCommand c;
    if (other != mover) c.add(mover, JointMode::Position, target);
    c.add(other, JointMode::Torque, 0.0);
    expect_rejected_whole<sdk::Unsupported>(plant, c, mover, before, target,
                                            "torque without kTorqueMode");
    checked = true;
  }
  if (!has(plant, Plant::kPassiveMode)) {
    JointCommand c;
    if (other != mover) c.add(mover, JointMode::Position, target);
    c.add(other, JointMode::Passive, 0.0);
    expect_rejected_whole<sdk::Unsupported>(plant, c, mover, before, target,
                                            "passive without kPassiveMode");
    checked = true;
  }
  if (has(plant, Plant::kPassiveMode)) {
    JointCommand c;
    c.add(other, JointMode::Passive, 0.0);
    EXPECT_NO_THROW(plant.command(c)) << "the plant declares kPassiveMode";
    checked = true;
  }
  if (!checked) GTEST_SKIP() << "the plant has every optional joint mode";
}

TEST_P(PlantContract, SensorsMatchTheJoints) {
  Plant& plant = *subject_;
  plant.step(kDt);
  const auto readings = plant.sensors();
  EXPECT_EQ(readings.encoders.size(), static_cast<Eigen::Index>(plant.joint_names().size()));
  EXPECT_TRUE(readings.encoders.allFinite());
  EXPECT_NEAR(readings.time_s, plant.time_s(), 1e-12);
  if (has(plant, Plant::kImu)) {
    ASSERT_TRUE(readings.imu.has_value()) << "the plant declares kImu";
    EXPECT_TRUE(readings.imu->angular_velocity.allFinite());
    EXPECT_TRUE(readings.imu->linear_acceleration.allFinite());
  }
  for (const auto& c : readings.contacts) {
    EXPECT_FALSE(c.name.empty()) << "a contact sensor has no name";
    EXPECT_TRUE(std::isfinite(c.normal_force_n)) << c.name;
  }
  for (const auto& g : readings.grips) {
    EXPECT_FALSE(g.name.empty()) << "a grip sensor has no name";
    EXPECT_TRUE(std::isfinite(g.force_n)) << g.name;
  }
}

TEST_P(PlantContract, CamerasRenderTheirDeclaredImages) {
  Plant& plant = *subject_;
  EXPECT_THROW(plant.render("no_such_camera"), std::out_of_range);
  const auto cameras = plant.cameras();
  if (!has(plant, Plant::kCameras)) {
    EXPECT_TRUE(cameras.empty()) << "cameras listed without kCameras";
    return;
  }
  std::set<std::string> names;
  for (const auto& cam : cameras) {
    EXPECT_FALSE(cam.name.empty());
    EXPECT_TRUE(names.insert(cam.name).second) << "camera name '" << cam.name << "' repeats";
    EXPECT_GT(cam.width, 0) << cam.name;
    EXPECT_GT(cam.height, 0) << cam.name;
    EXPECT_GT(cam.fx, 0) << cam.name;
    EXPECT_GT(cam.fy, 0) << cam.name;
    const cv::Mat image = plant.render(cam.name);
    EXPECT_EQ(image.type(), CV_8UC3) << cam.name << ": images are CV_8UC3 BGR";
    EXPECT_EQ(image.cols, cam.width) << cam.name;
    EXPECT_EQ(image.rows, cam.height) << cam.name;
  }
}

TEST_P(PlantContract, ExternalWrenchNeedsTheCapability) {
  Plant& plant = *subject_;
  if (has(plant, Plant::kExternalWrench)) GTEST_SKIP() << "the plant applies wrenches";
  sdk::ExternalWrench w;
  w.link = "no_such_link";
  w.wrench.force = Eigen::Vector3d(1, 0, 0);
  EXPECT_THROW(plant.apply_wrench(w), sdk::Unsupported);
  try {
    const auto model = sdk::RobotModel::from_urdf_string(plant.robot_description());
    w.link = model.root_link();
    EXPECT_THROW(plant.apply_wrench(w), sdk::Unsupported);
  } catch (const sdk::KinematicsError&) {
    // The description test reports an unusable description.
  }
}

TEST_P(PlantContract, GroundTruthKnowsTheRobotsLinksOnly) {
  Plant& plant = *subject_;
  plant.step(kDt);
  EXPECT_THROW(plant.ground_truth_link_pose("no_such_link"), std::out_of_range);
  const auto truth = plant.ground_truth();
  EXPECT_NEAR(truth.time_s, plant.time_s(), 1e-12);
  EXPECT_TRUE(truth.base.matrix().allFinite());
  for (const auto& [id, pose] : truth.objects) {
    EXPECT_FALSE(id.empty()) << "a scene object has no id";
    EXPECT_TRUE(pose.matrix().allFinite()) << id;
  }
  std::optional<sdk::RobotModel> model;
  try {
    model = sdk::RobotModel::from_urdf_string(plant.robot_description());
  } catch (const sdk::KinematicsError&) {
    return;  // reported by RobotDescriptionDescribesTheJoints
  }
  for (const std::string& link : model->link_names()) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    ASSERT_NO_THROW(pose = plant.ground_truth_link_pose(link)) << "link '" << link << "'";
    EXPECT_TRUE(pose.matrix().allFinite()) << link;
    const Eigen::Matrix3d r = pose.linear();
    EXPECT_TRUE((r * r.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-6))
        << "link '" << link << "' has a non-rigid pose";
  }
}

TEST_P(PlantContract, RobotDescriptionDescribesTheJoints) {
  Plant& plant = *subject_;
  const std::string urdf = plant.robot_description();
  ASSERT_FALSE(urdf.empty());
  EXPECT_NE(urdf.find("<robot"), std::string::npos) << "the description is URDF XML";
  std::optional<sdk::RobotModel> model;
  ASSERT_NO_THROW(model = sdk::RobotModel::from_urdf_string(urdf, "robot_description()"))
      << "peers cannot build kinematics from the description";
  for (const std::string& name : plant.joint_names()) {
    EXPECT_TRUE(model->joint_index(name).has_value())
        << "joint '" << name << "' is not a movable joint of the description";
  }
}

TEST_P(PlantContract, KinematicPositionTargetsAreReached) {
  Plant& plant = *subject_;
  if (has(plant, Plant::kDynamics)) GTEST_SKIP() << "exact tracking is checked without dynamics";
  const auto limits = plant.joint_limits();
  const Eigen::VectorXd q0 = hold(plant, 0.05);
  Eigen::VectorXd target = q0;
  double duration = 2.0;
  for (Eigen::Index i = 0; i < q0.size(); ++i) {
    const auto& l = limits[static_cast<std::size_t>(i)];
    target[i] = interior_target(l, std::clamp(q0[i], l.lower, l.upper), room(l, 0.3));
    duration = std::max(duration, travel_time(l, target[i] - q0[i]));
  }
  EXPECT_TRUE(plant.command(JointCommand::positions(target)).clamped.empty());
  run(plant, std::min(duration, 30.0));
  const Eigen::VectorXd q = plant.joint_state().position;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    EXPECT_NEAR(q[i], target[i], 1e-3)
        << "joint '" << plant.joint_names()[static_cast<std::size_t>(i)]
        << "' did not reach its target";
  }
}

TEST_P(PlantContract, UnnamedJointsKeepTheirCommand) {
  Plant& plant = *subject_;
  if (has(plant, Plant::kDynamics)) GTEST_SKIP() << "exact tracking is checked without dynamics";
  const auto limits = plant.joint_limits();
  if (limits.size() < 2) GTEST_SKIP() << "needs two joints";
  const std::size_t a = roomiest_joint(limits);
  const std::size_t b = (a + 1) % limits.size();
  const Eigen::VectorXd q0 = hold(plant, 0.05);
  const auto ia = static_cast<Eigen::Index>(a);
  const auto ib = static_cast<Eigen::Index>(b);
  const double ta = interior_target(limits[a], q0[ia], room(limits[a], 0.3));
  const double tb = interior_target(limits[b], q0[ib], room(limits[b], 0.3));
  JointCommand first;
  first.add(a, JointMode::Position, ta);
  plant.command(first);
  run(plant, 0.01);
  JointCommand second;
  second.add(b, JointMode::Position, tb);
  plant.command(second);
  run(plant, std::min(30.0, std::max({2.0, travel_time(limits[a], ta - q0[ia]),
                                      travel_time(limits[b], tb - q0[ib])})));
  EXPECT_NEAR(position_of(plant, a), ta, 1e-3) << "joint " << a << " lost its command";
  EXPECT_NEAR(position_of(plant, b), tb, 1e-3);
}

TEST_P(PlantContract, KinematicVelocityCommandsMoveAtThatVelocity) {
  Plant& plant = *subject_;
  if (has(plant, Plant::kDynamics)) GTEST_SKIP() << "exact tracking is checked without dynamics";
  const auto limits = plant.joint_limits();
  const std::size_t j = roomiest_joint(limits);
  const JointLimits l = limits[j];
  const auto ij = static_cast<Eigen::Index>(j);
  // Start from the middle of the range so the motion has room both ways.
  Eigen::VectorXd q = hold(plant, 0.05);
  if (finite_range(l)) {
    q[ij] = 0.5 * (l.lower + l.upper);
    plant.command(JointCommand::positions(q));
    run(plant, std::min(30.0, travel_time(l, l.upper - l.lower)));
  }
  const double duration = 0.5;
  const double v = std::min(0.5 * l.velocity, room(l, 1.0) / duration);
  const double start = position_of(plant, j);
  JointCommand c;
  c.add(j, JointMode::Velocity, v);
  EXPECT_TRUE(plant.command(c).clamped.empty());
  run(plant, duration);
  const double moved = position_of(plant, j) - start;
  EXPECT_NEAR(moved, v * duration, 0.2 * v * duration + 1e-3)
      << "velocity " << v << " for " << duration << " s";
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(PlantContract);
INSTANTIATE_TEST_SUITE_P(Contract, PlantContract, ::testing::ValuesIn(subjects(sdk::Kind::Plant)),
                         detail::subject_test_name);

}  // namespace rhr::testing
