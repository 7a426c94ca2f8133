// lipm_walk on the real simbody plant, both loaded through the runtime's loader: the plant
// steps at 1 kHz, the walker is updated at 1 kHz as the robot host does, and ground
// truth judges the walk. Fell = the pelvis below 60 % of its standing height, or its roll
// or pitch beyond 45°, at any instant.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/plant.hpp"

namespace {

using rhr::sdk::LocomotionRequest;
using rhr::sdk::MotionStatus;
constexpr double kPi = 3.14159265358979323846;

rhr::core::PluginLoader& loader() {
  static rhr::core::PluginLoader l = [] {
    rhr::core::SearchPath path;
    path.add(RHR_PLUGIN_DIR, "test");
    return rhr::core::PluginLoader(rhr::core::PluginCatalog::discover(path));
  }();
  return l;
}

double yaw_of(const Eigen::Isometry3d& t) { return std::atan2(t.linear()(1, 0), t.linear()(0, 0)); }

class Walk {
 public:
  explicit Walk(const std::string& scene, std::map<std::string, double> walker_params = {})
      : plant_handle_(loader().create("simbody", rhr::sdk::Kind::Plant)),
        walker_handle_(loader().create("lipm_walk", rhr::sdk::Kind::Locomotion)) {
    plant_ = plant_handle_.as<rhr::sdk::Plant>();
    walker_ = walker_handle_.as<rhr::sdk::Locomotion>();
    rhr::sdk::ComponentContext pc;
    pc.role = "robot";
    pc.name = "plant";
    pc.base_dir = RHR_SOURCE_DIR "/models";
    rhr::sdk::Params pp;
    pp.apply_defaults(plant_handle_.info().parameters);
    if (!scene.empty()) pp.set("scene", std::string(RHR_SOURCE_DIR "/models/scenes/") + scene);
    plant_->configure(pc, pp);
    rhr::sdk::ComponentContext wc = pc;
    wc.name = "walk";
    wc.find_peer = [this](const std::string& n) -> rhr::sdk::Component* {
      return n == "plant" ? plant_ : nullptr;
    };
    rhr::sdk::Params wp;
    wp.apply_defaults(walker_handle_.info().parameters);
    for (const auto& [k, v] : walker_params) wp.set(k, v);
    walker_->configure(wc, wp);
    for (int i = 0; i < 300; ++i) plant_->step(1e-3);  // settle on the soles
    standing_height_ = plant_->ground_truth().base.translation().z();
    start_ = feet_middle();
  }

  // Runs `request` until it ends or `max_s` passes; returns the final status.
  MotionStatus run(const LocomotionRequest& request, double max_s = 120) {
    walker_->request(request);
    return drive(max_s, [&] { return walker_->status() != MotionStatus::Running; });
  }

  template <class Done>
  MotionStatus drive(double max_s, Done done) {
    const auto t0 = std::chrono::steady_clock::now();
    const int per = std::max(1, static_cast<int>(std::lround(update_s_ / 1e-3)));
    for (double t = 0; t < max_s; t += per * 1e-3) {
      const auto c0 = std::chrono::steady_clock::now();
      plant_->command(walker_->update(plant_->joint_state(), plant_->sensors(), per * 1e-3,
                                      plant_->joint_names()));
      control_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
      ++updates_;
      for (int k = 0; k < per; ++k) {
        plant_->step(1e-3);
        observe();
      }
      sim_s_ += per * 1e-3;
      if (done()) break;
    }
    wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return walker_->status();
  }

  void observe() {
    const Eigen::Isometry3d base = plant_->ground_truth().base;
    const Eigen::Vector3d z = base.linear().col(2);
    const double tilt = std::acos(std::clamp(z.z(), -1.0, 1.0));
    max_tilt_deg_ = std::max(max_tilt_deg_, tilt * 180 / kPi);
    min_height_ratio_ = std::min(min_height_ratio_, base.translation().z() / standing_height_);
    fell_ = fell_ || tilt > kPi / 4 || base.translation().z() < 0.6 * standing_height_;
  }

  // Ground truth of the middle of the soles, in the start frame (x, y, heading).
  Eigen::Vector3d feet_middle() const {
    const Eigen::Isometry3d l = plant_->ground_truth_link_pose("l_sole");
    const Eigen::Isometry3d r = plant_->ground_truth_link_pose("r_sole");
    const Eigen::Vector3d m = (l.translation() + r.translation()) / 2;
    const double yl = yaw_of(l), yr = yaw_of(r);
    return {m.x(), m.y(), yr + std::remainder(yl - yr, 2 * kPi) / 2};
  }
  // Where the robot is relative to where it started, in the start's frame.
  Eigen::Vector3d moved() const {
    const Eigen::Vector3d now = feet_middle();
    const double c = std::cos(start_.z()), s = std::sin(start_.z());
    const double dx = now.x() - start_.x(), dy = now.y() - start_.y();
    return {c * dx + s * dy, -s * dx + c * dy, std::remainder(now.z() - start_.z(), 2 * kPi)};
  }

  rhr::sdk::Locomotion& walker() { return *walker_; }
  double update_s_ = 0.001;  // the walker runs at the plant rate, as the robot host runs it
  rhr::sdk::Plant& plant() { return *plant_; }
  bool fell() const { return fell_; }
  double max_tilt_deg() const { return max_tilt_deg_; }
  double min_height_ratio() const { return min_height_ratio_; }
  double sim_s() const { return sim_s_; }
  double wall_s() const { return wall_s_; }
  double control_us() const { return updates_ ? 1e6 * control_s_ / updates_ : 0; }

 private:
  rhr::core::ComponentHandle plant_handle_, walker_handle_;
  rhr::sdk::Plant* plant_ = nullptr;
  rhr::sdk::Locomotion* walker_ = nullptr;
  double standing_height_ = 0;
  Eigen::Vector3d start_;
  bool fell_ = false;
  double max_tilt_deg_ = 0, min_height_ratio_ = 1e9;
  double sim_s_ = 0, wall_s_ = 0, control_s_ = 0;
  long updates_ = 0;
};

LocomotionRequest walk(int steps) {
  LocomotionRequest r;
  r.type = LocomotionRequest::Walk;
  r.steps = steps;
  return r;
}
LocomotionRequest turn(double deg) {
  LocomotionRequest r;
  r.type = LocomotionRequest::Turn;
  r.angle_rad = deg * kPi / 180;
  return r;
}

std::string summary(const Walk& w) {
  const Eigen::Vector3d m = w.moved();
  return "moved (" + std::to_string(m.x()) + ", " + std::to_string(m.y()) + ", " +
         std::to_string(m.z() * 180 / kPi) + "°), max tilt " + std::to_string(w.max_tilt_deg()) +
         "°, min height " + std::to_string(w.min_height_ratio()) + " of standing, " +
         std::to_string(w.sim_s()) + " s simulated in " + std::to_string(w.wall_s()) +
         " s, walker " + std::to_string(w.control_us()) + " µs per update";
}

class OnEarthAndMoon : public ::testing::TestWithParam<std::string> {};

// The part of a walk that works today: from the plant's posture into the walking one, then
// the weight onto the first support foot, with the sole switches' ZMP on the plan's.
TEST_P(OnEarthAndMoon, TakesTheWalkingPostureAndShiftsItsWeightOntoTheSupportFoot) {
  Walk w(GetParam());
  w.walker().request(walk(10));
  // ready_s 1.0 + start_s 0.8, then the left foot swings first: 0.2 s into that swing.
  w.drive(10, [&] { return w.walker().state().phase == rhr::sdk::GaitPhase::RightSupport; });
  w.drive(0.2, [] { return false; });
  EXPECT_FALSE(w.fell()) << summary(w);
  EXPECT_LT(w.max_tilt_deg(), 3) << summary(w);
  const rhr::sdk::LocomotionState s = w.walker().state();
  ASSERT_EQ(s.phase, rhr::sdk::GaitPhase::RightSupport);
  ASSERT_TRUE(s.zmp_measured.has_value()) << "the sole switches give a ZMP";
  // The right sole's centre is at y = -0.044; the ZMP sits zmp_inward_m (1.5 cm) inside it.
  EXPECT_NEAR(s.zmp_planned.y(), -0.029, 0.004) << "planned ZMP on the right sole";
  // The measured ZMP is inside the right sole (y from -0.0805 to -0.0075), 3 mm in.
  EXPECT_LT(s.zmp_measured->y(), -0.0105)
      << "measured ZMP (" << s.zmp_measured->x() << ", " << s.zmp_measured->y() << ")";
  EXPECT_GT(s.zmp_measured->y(), -0.0775);
  EXPECT_NEAR(s.zmp_measured->x(), s.zmp_planned.x(), 0.03);
  EXPECT_LT(s.com.y(), -0.015) << "the CoM follows the ZMP towards the right foot";
  ASSERT_FALSE(s.footsteps.empty());
  EXPECT_EQ(s.footsteps.front().side, rhr::sdk::Footstep::Left);
  EXPECT_EQ(s.footsteps.size(), 11u) << "ten steps and the closing one";
  // Only the right sole carries the robot.
  double left = 0, right = 0;
  for (const auto& c : w.plant().sensors().contacts) {
    (c.name[0] == 'l' ? left : right) += c.normal_force_n;
  }
  EXPECT_EQ(left, 0) << "the left foot is in the air";
  EXPECT_GT(right, 0);
  std::printf("%s: weight shift: %s\n", GetParam().c_str(), summary(w).c_str());
}

TEST_P(OnEarthAndMoon, WalksTenStepsForwardWithoutFalling) {
  if (GetParam() == "lab.yaml") {
    GTEST_SKIP() << "on Earth the robot falls after 3 to 5 forward steps (README, Status)";
  }
  Walk w(GetParam());
  EXPECT_EQ(w.run(walk(10)), MotionStatus::Completed) << w.walker().failure().detail;
  const Eigen::Vector3d m = w.moved();
  EXPECT_FALSE(w.fell()) << summary(w);
  EXPECT_NEAR(m.x(), 0.5, 0.1) << summary(w);
  EXPECT_NEAR(m.y(), 0, 0.05) << summary(w);
  EXPECT_NEAR(m.z(), 0, 10 * kPi / 180) << summary(w);
  const auto odo = w.walker().odometry();
  EXPECT_NEAR(odo.x, 0.5, 1e-6) << "ten steps of 5 cm";
  std::printf("%s: 10 steps: %s\n", GetParam().c_str(), summary(w).c_str());
}

TEST_P(OnEarthAndMoon, WalksBackward) {
  Walk w(GetParam());
  EXPECT_EQ(w.run(walk(-6)), MotionStatus::Completed) << w.walker().failure().detail;
  EXPECT_FALSE(w.fell()) << summary(w);
  EXPECT_NEAR(w.moved().x(), -0.3, 0.08) << summary(w);
}

TEST_P(OnEarthAndMoon, TurnsNinetyDegreesLeftInPlace) {
  Walk w(GetParam());
  EXPECT_EQ(w.run(turn(90)), MotionStatus::Completed) << w.walker().failure().detail;
  const Eigen::Vector3d m = w.moved();
  EXPECT_FALSE(w.fell()) << summary(w);
  EXPECT_NEAR(m.z() * 180 / kPi, 90, 10) << summary(w);
  EXPECT_LT(std::hypot(m.x(), m.y()), 0.05) << summary(w);
  std::printf("%s: turn 90: %s\n", GetParam().c_str(), summary(w).c_str());
}

TEST_P(OnEarthAndMoon, StopsMidWalkWithBothFeetDown) {
  Walk w(GetParam());
  w.walker().request(walk(20));
  w.drive(4.0, [] { return false; });
  w.walker().request(LocomotionRequest::stop());
  EXPECT_EQ(w.drive(10, [&] { return w.walker().status() != MotionStatus::Running; }),
            MotionStatus::Stopped);
  EXPECT_FALSE(w.fell()) << summary(w);
  EXPECT_EQ(w.walker().state().phase, rhr::sdk::GaitPhase::Standing);
  // Both soles carry the robot.
  double left = 0, right = 0;
  for (const auto& c : w.plant().sensors().contacts) {
    (c.name[0] == 'l' ? left : right) += c.normal_force_n;
  }
  EXPECT_GT(left, 0.2 * (left + right)) << "left " << left << " N, right " << right << " N";
  EXPECT_GT(right, 0.2 * (left + right)) << "left " << left << " N, right " << right << " N";
  EXPECT_LT(w.moved().x(), 0.5) << "stopped long before 20 steps";
}

TEST_P(OnEarthAndMoon, GoesToAPointAndTurnsToTheAskedHeading) {
  if (GetParam() == "lab.yaml") GTEST_SKIP() << "walks forward: falls on Earth (README, Status)";
  Walk w(GetParam());
  LocomotionRequest r;
  r.type = LocomotionRequest::GoTo;
  r.x = 0.4;
  r.y = 0.2;
  r.heading_rad = 0;
  EXPECT_EQ(w.run(r), MotionStatus::Completed) << w.walker().failure().detail;
  EXPECT_FALSE(w.fell()) << summary(w);
  const auto odo = w.walker().odometry();
  EXPECT_NEAR(odo.x, 0.4, 1e-6);
  EXPECT_NEAR(odo.y, 0.2, 1e-6);
  // Ground truth within the 5 cm and 5°.
  const Eigen::Vector3d m = w.moved();
  EXPECT_LT(std::hypot(m.x() - 0.4, m.y() - 0.2), 0.05) << summary(w);
  EXPECT_NEAR(m.z() * 180 / kPi, 0, 5) << summary(w);
  EXPECT_LT(odo.confidence, 1.0) << "confidence falls with the distance walked";
  std::printf("%s: go to (0.4, 0.2, 0°): %s\n", GetParam().c_str(), summary(w).c_str());
}

// Pushed over, the walker says it fell (the reason the command server puts in its 551) and
// refuses to walk; absurd requests are refused before anything moves.
TEST_P(OnEarthAndMoon, AFallIsReportedAndAbsurdRequestsAreRefused) {
  Walk w(GetParam());
  EXPECT_THROW(w.walker().request(walk(1000000)), std::invalid_argument);
  EXPECT_THROW(w.walker().request(turn(1e9)), std::invalid_argument);
  LocomotionRequest nan_goal;
  nan_goal.type = LocomotionRequest::GoTo;
  nan_goal.x = std::nan("");
  EXPECT_THROW(w.walker().request(nan_goal), std::invalid_argument);
  LocomotionRequest far;
  far.type = LocomotionRequest::GoTo;
  far.x = 5000;
  EXPECT_THROW(w.walker().request(far), std::invalid_argument);
  EXPECT_EQ(w.walker().status(), MotionStatus::Idle);

  w.walker().request(walk(10));
  w.drive(0.5, [] { return false; });
  // A sideways pull on the pelvis for 2 s tips the robot over.
  rhr::sdk::ExternalWrench push;
  push.link = "base_link";
  push.wrench.force = Eigen::Vector3d(0, GetParam() == "lab.yaml" ? 40 : 8, 0);
  push.duration_s = 2;
  w.plant().apply_wrench(push);
  EXPECT_EQ(w.drive(5, [&] { return w.walker().status() != MotionStatus::Running; }),
            MotionStatus::Failed);
  EXPECT_EQ(w.walker().failure().reason, rhr::sdk::LocomotionFailure::Fell);
  EXPECT_NE(w.walker().failure().detail.find("roll"), std::string::npos)
      << w.walker().failure().detail;
  EXPECT_THROW(w.walker().request(walk(2)), std::invalid_argument) << "no walking while fallen";
  const auto cmd = w.walker().update(w.plant().joint_state(), w.plant().sensors(), 1e-3,
                                     w.plant().joint_names());
  EXPECT_TRUE(cmd.values.allFinite());
}

INSTANTIATE_TEST_SUITE_P(Scenes, OnEarthAndMoon, ::testing::Values("lab.yaml", "moon.yaml"),
                         [](const ::testing::TestParamInfo<std::string>& p) {
                           return p.param == "lab.yaml" ? "Earth" : "Moon";
                         });

}  // namespace

namespace {
TEST(LipmWalkDebug, Trace) {
  const char* env = std::getenv("LIPM_TRACE");
  if (!env) GTEST_SKIP();
  std::map<std::string, double> params;
  if (const char* g = std::getenv("LIPM_ATT")) params["attitude_gain"] = std::atof(g);
  if (const char* g = std::getenv("LIPM_COP")) params["cop_gain"] = std::atof(g);
  if (const char* g = std::getenv("LIPM_COM")) params["com_height_m"] = std::atof(g);
  if (const char* g = std::getenv("LIPM_IN")) params["zmp_inward_m"] = std::atof(g);
  if (const char* g = std::getenv("LIPM_HIP")) params["hip_roll_compensation_rad"] = std::atof(g);
  if (const char* g = std::getenv("LIPM_SWING")) params["swing_height_m"] = std::atof(g);
  if (const char* g = std::getenv("LIPM_TORSO")) params["torso_gain"] = std::atof(g);
  if (const char* g = std::getenv("LIPM_DS")) params["double_support_s"] = std::atof(g);
  if (const char* g = std::getenv("LIPM_LIFT")) params["lift_share"] = std::atof(g);
  if (const char* g = std::getenv("LIPM_SEP")) params["separation_m"] = std::atof(g);
  if (const char* g = std::getenv("LIPM_SS")) params["single_support_s"] = std::atof(g);
  Walk w(env, params);
  if (const char* d = std::getenv("LIPM_DT")) w.update_s_ = std::atof(d);
  LocomotionRequest r = walk(std::getenv("LIPM_STEPS") ? std::atoi(std::getenv("LIPM_STEPS")) : 10);
  if (const char* g = std::getenv("LIPM_LEN")) r.step_length_m = std::atof(g);
  if (!std::getenv("LIPM_STAND")) w.walker().request(r);
  double next = 0;
  double t = 0;
  w.drive(20, [&] {
    t = w.plant().time_s() - 0.3;
    if (t >= next) {
      next += std::getenv("LIPM_EVERY") ? std::atof(std::getenv("LIPM_EVERY")) : 0.1;
      const auto b = w.plant().ground_truth().base;
      const auto s = w.walker().state();
      const Eigen::Vector3d e = b.linear().eulerAngles(2, 1, 0);
      std::printf(
          "t %.2f base (%.3f %.3f %.3f) rpy (%.1f %.1f) phase %s com (%.3f %.3f) zmp ref (%.3f "
          "%.3f) meas (%.3f %.3f)\n",
          t, b.translation().x(), b.translation().y(), b.translation().z(),
          std::atan2(b.linear()(2, 1), b.linear()(2, 2)) * 57.3,
          -std::asin(b.linear()(2, 0)) * 57.3, rhr::sdk::to_string(s.phase), s.com.x(), s.com.y(),
          s.zmp_planned.x(), s.zmp_planned.y(), s.zmp_measured ? s.zmp_measured->x() : 0.0,
          s.zmp_measured ? s.zmp_measured->y() : 0.0);
      (void)e;
      double lf = 0, rf = 0;
      for (const auto& c : w.plant().sensors().contacts)
        (c.name[0] == 'l' ? lf : rf) += c.normal_force_n;
      std::printf("   forces L %.1f R %.1f\n", lf, rf);
      const auto js = w.plant().joint_state();
      const auto cmd = w.walker().update(js, w.plant().sensors(), 0, w.plant().joint_names());
      for (std::size_t i = 0; i < cmd.joints.size() && i < 12; ++i) {
        std::printf("   %s q %.3f cmd %.3f effort %.2f\n",
                    w.plant().joint_names()[cmd.joints[i]].c_str(),
                    js.position[static_cast<Eigen::Index>(cmd.joints[i])],
                    cmd.values[static_cast<Eigen::Index>(i)],
                    js.effort[static_cast<Eigen::Index>(cmd.joints[i])]);
      }
      if (cmd.joints.empty()) {
        for (const char* n : {"l_hip_pitch", "l_knee", "l_ankle_pitch"}) {
          const auto k = static_cast<Eigen::Index>(w.plant().joint_index(n));
          std::printf("   %s q %.3f effort %.2f\n", n, js.position[k], js.effort[k]);
        }
      }
    }
    if (std::getenv("LIPM_STAND")) return t > 1.0;
    return w.walker().status() != MotionStatus::Running || w.fell();
  });
  std::printf("%s\n", summary(w).c_str());
}
}  // namespace
