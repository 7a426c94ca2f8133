// lipm_walk on the real simbody plant, both loaded through the runtime's loader: the plant
// steps at 1 kHz, the walker is updated at 1 kHz as the robot host does, and ground
// truth judges the walk. Fell = the pelvis below 60 % of its standing height, or its roll
// or pitch beyond 45°, at any instant.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <tuple>

#include "keepout_map.hpp"
#include "walk_harness.hpp"

namespace {

using namespace walk_harness;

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
  // The right sole's centre is at y = -0.044; the ZMP sits zmp_inward_m (5 mm) inside it.
  EXPECT_NEAR(s.zmp_planned.y(), -0.039, 0.004) << "planned ZMP on the right sole";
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

// The support polygon margin the tests ask of the measured ZMP: the sole switches' centre
// of pressure stays this far inside the hull of the soles that carry weight (the soles are
// 0.108 × 0.073 m), so no foot rocks onto an edge.
constexpr double kZmpMarginM = 0.005;

TEST_P(OnEarthAndMoon, WalksTwentyStepsForwardWithTheZmpInsideTheSupportPolygon) {
  Walk w(GetParam());
  w.track_zmp_ = true;
  EXPECT_EQ(w.run(walk(20)), MotionStatus::Completed) << w.walker().failure().detail;
  const Eigen::Vector3d m = w.moved();
  EXPECT_FALSE(w.fell()) << summary(w);
  EXPECT_LT(w.max_tilt_deg(), 5) << summary(w);
  EXPECT_NEAR(m.x(), 1.0, 0.1) << summary(w);
  EXPECT_NEAR(m.y(), 0, 0.05) << summary(w);
  EXPECT_NEAR(m.z(), 0, 5 * kPi / 180) << summary(w);
  EXPECT_GT(w.min_zmp_margin_m(), kZmpMarginM) << summary(w);
  const auto odo = w.walker().odometry();
  EXPECT_NEAR(odo.x, 1.0, 1e-6) << "twenty steps of 5 cm";
  std::printf("%s: 20 steps: %s\n", GetParam().c_str(), summary(w).c_str());
}

// The fastest gait of the benchmark (tests/bench/walk_bench.cpp): 10 cm steps in 0.8 s
// (0.125 m/s planned), on Earth and on the Moon.
TEST_P(OnEarthAndMoon, WalksTwentyStepsAtTheFastestGait) {
  Walk w(GetParam());
  w.track_zmp_ = true;
  EXPECT_EQ(w.run(walk(20, 0.1)), MotionStatus::Completed) << w.walker().failure().detail;
  EXPECT_FALSE(w.fell()) << summary(w);
  EXPECT_LT(w.max_tilt_deg(), 5) << summary(w);
  EXPECT_NEAR(w.moved().x(), 2.0, 0.1) << summary(w);
  EXPECT_NEAR(w.moved().y(), 0, 0.05) << summary(w);
  EXPECT_GT(w.min_zmp_margin_m(), kZmpMarginM) << summary(w);
  std::printf("%s: 20 steps of 10 cm: %s\n", GetParam().c_str(), summary(w).c_str());
}

TEST_P(OnEarthAndMoon, WalksTenStepsBackward) {
  Walk w(GetParam());
  w.track_zmp_ = true;
  EXPECT_EQ(w.run(walk(-10)), MotionStatus::Completed) << w.walker().failure().detail;
  EXPECT_FALSE(w.fell()) << summary(w);
  EXPECT_LT(w.max_tilt_deg(), 5) << summary(w);
  EXPECT_NEAR(w.moved().x(), -0.5, 0.08) << summary(w);
  EXPECT_NEAR(w.moved().y(), 0, 0.05) << summary(w);
  EXPECT_GT(w.min_zmp_margin_m(), kZmpMarginM) << summary(w);
  std::printf("%s: 10 steps back: %s\n", GetParam().c_str(), summary(w).c_str());
}

class Turns : public ::testing::TestWithParam<std::tuple<std::string, double>> {};

TEST_P(Turns, InPlace) {
  const auto& [scene, deg] = GetParam();
  Walk w(scene);
  w.track_zmp_ = true;
  EXPECT_EQ(w.run(turn(deg)), MotionStatus::Completed) << w.walker().failure().detail;
  const Eigen::Vector3d m = w.moved();
  EXPECT_FALSE(w.fell()) << summary(w);
  EXPECT_LT(w.max_tilt_deg(), 5) << summary(w);
  EXPECT_NEAR(std::remainder(m.z() * 180 / kPi - deg, 360), 0, 5) << summary(w);
  EXPECT_LT(std::hypot(m.x(), m.y()), 0.05) << summary(w);
  EXPECT_GT(w.min_zmp_margin_m(), kZmpMarginM) << summary(w);
  std::printf("%s: turn %.0f: %s\n", scene.c_str(), deg, summary(w).c_str());
}

INSTANTIATE_TEST_SUITE_P(OnEarthAndMoon, Turns,
                         ::testing::Combine(::testing::Values("lab.yaml", "moon.yaml"),
                                            ::testing::Values(90.0, -90.0, 180.0)),
                         [](const ::testing::TestParamInfo<std::tuple<std::string, double>>& p) {
                           const double deg = std::get<1>(p.param);
                           return std::string(std::get<0>(p.param) == "lab.yaml" ? "Earth"
                                                                                 : "Moon") +
                                  (deg < 0 ? "Right" : "Left") +
                                  std::to_string(static_cast<int>(std::abs(deg)));
                         });

TEST_P(OnEarthAndMoon, GoesToAPointAndTurnsToTheAskedHeading) {
  Walk w(GetParam());
  w.track_zmp_ = true;
  EXPECT_EQ(w.run(go_to(0.4, 0.2, 0)), MotionStatus::Completed) << w.walker().failure().detail;
  EXPECT_FALSE(w.fell()) << summary(w);
  const auto odo = w.walker().odometry();
  EXPECT_NEAR(odo.x, 0.4, 1e-6);
  EXPECT_NEAR(odo.y, 0.2, 1e-6);
  // Ground truth within the 5 cm and 5°.
  const Eigen::Vector3d m = w.moved();
  EXPECT_LT(std::hypot(m.x() - 0.4, m.y() - 0.2), 0.05) << summary(w);
  EXPECT_NEAR(m.z() * 180 / kPi, 0, 5) << summary(w);
  EXPECT_GT(w.min_zmp_margin_m(), kZmpMarginM) << summary(w);
  EXPECT_LT(odo.confidence, 1.0) << "confidence falls with the distance walked";
  std::printf("%s: go to (0.4, 0.2, 0°): %s\n", GetParam().c_str(), summary(w).c_str());
}

TEST_P(OnEarthAndMoon, StopsMidWalkWithBothFeetDown) {
  Walk w(GetParam());
  w.track_zmp_ = true;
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
  EXPECT_GT(w.min_zmp_margin_m(), kZmpMarginM) << summary(w);
  std::printf("%s: stop after 4 s: %s\n", GetParam().c_str(), summary(w).c_str());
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

// A plant whose joints are not the model's legs: a clear error naming the missing joint, and
// no command (the command server answers 551 with it).
TEST(BadInput, APlantWithoutTheModelsLegsIsRefusedNamingTheJoint) {
  Walk w("lab.yaml");
  w.walker().request(walk(2));
  std::vector<std::string> names = w.plant().joint_names();
  const auto knee = std::find(names.begin(), names.end(), "l_knee");
  ASSERT_NE(knee, names.end());
  *knee = "l_knee_renamed";
  try {
    w.walker().update(w.plant().joint_state(), w.plant().sensors(), 1e-3, names);
    ADD_FAILURE() << "a plant without l_knee is refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'l_knee'"), std::string::npos) << e.what();
  }
  rhr::sdk::JointState short_state = w.plant().joint_state();
  short_state.position.conservativeResize(3);
  EXPECT_THROW(w.walker().update(short_state, w.plant().sensors(), 1e-3, w.plant().joint_names()),
               std::invalid_argument);
  EXPECT_THROW(w.walker().update(w.plant().joint_state(), w.plant().sensors(), std::nan(""),
                                 w.plant().joint_names()),
               std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(Scenes, OnEarthAndMoon, ::testing::Values("lab.yaml", "moon.yaml"),
                         [](const ::testing::TestParamInfo<std::string>& p) {
                           return p.param == "lab.yaml" ? "Earth" : "Moon";
                         });

// The controller's model is not the plant: its trunk 10 % heavier and its legs 10 % lighter,
// or the other way round; the walk goes on.
class WithModelError : public ::testing::TestWithParam<std::tuple<std::string, double>> {};

TEST_P(WithModelError, WalksTenStepsWithoutFalling) {
  const auto& [scene, error] = GetParam();
  Walk w(scene, {{"model_mass_error", error}});
  w.track_zmp_ = true;
  EXPECT_EQ(w.run(walk(10)), MotionStatus::Completed) << w.walker().failure().detail;
  EXPECT_FALSE(w.fell()) << summary(w);
  EXPECT_LT(w.max_tilt_deg(), 5) << summary(w);
  EXPECT_NEAR(w.moved().x(), 0.5, 0.05) << summary(w);
  std::printf("%s, model masses %+.0f %%: %s\n", scene.c_str(), error * 100, summary(w).c_str());
}

INSTANTIATE_TEST_SUITE_P(OnEarthAndMoon, WithModelError,
                         ::testing::Combine(::testing::Values("lab.yaml", "moon.yaml"),
                                            ::testing::Values(0.1, -0.1)),
                         [](const ::testing::TestParamInfo<std::tuple<std::string, double>>& p) {
                           return std::string(std::get<0>(p.param) == "lab.yaml" ? "Earth"
                                                                                 : "Moon") +
                                  (std::get<1>(p.param) > 0 ? "TrunkHeavier" : "TrunkLighter");
                         });

// A push on the torso for 0.1 s in mid single support, sideways towards the swing foot or
// forward; the impulses are below the largest survived (README, Pushes).
struct Push {
  const char* scene;
  Eigen::Vector3d force;  // N, for 0.1 s
  const char* name;
};

class WhenPushed : public ::testing::TestWithParam<Push> {};

TEST_P(WhenPushed, KeepsWalking) {
  const Push& p = GetParam();
  Walk w(p.scene);
  w.walker().request(walk(8));
  // The third swing (0.3 s into it): ready 1 s, start 0.8 s, then steps of 0.8 s.
  w.push(p.force, 0.1, 1.0 + 0.8 + 2 * 0.8 + 0.1 + 0.3);
  EXPECT_EQ(w.drive(30, [&] { return w.walker().status() != MotionStatus::Running; }),
            MotionStatus::Completed)
      << w.walker().failure().detail;
  EXPECT_FALSE(w.fell()) << summary(w);
  std::printf("%s pushed %s (%.2f N·s): %s\n", p.scene, p.name, p.force.norm() * 0.1,
              summary(w).c_str());
}

INSTANTIATE_TEST_SUITE_P(OnEarthAndMoon, WhenPushed,
                         // About three quarters of the largest impulses survived (Earth 3.75
                         // and 3.1 N·s, Moon 1.3 and 1.5 N·s sideways and forward; README).
                         ::testing::Values(Push{"lab.yaml", {0, 28, 0}, "EarthSideways"},
                                           Push{"lab.yaml", {23, 0, 0}, "EarthForward"},
                                           Push{"moon.yaml", {0, 10, 0}, "MoonSideways"},
                                           Push{"moon.yaml", {12, 0, 0}, "MoonForward"}),
                         [](const ::testing::TestParamInfo<Push>& p) {
                           return std::string(p.param.name);
                         });

// Go-to in the Moon's corridor with the keep-out map of its craters: five trips, each from a
// start near a crater (the scene's robot moved there) to a target around it, the map put into
// that start's odometry frame. Each ends within 5 cm and 5° of its target in ground truth.
struct Trip {
  double start_x, start_y;   // in the scene
  double x, y, heading_deg;  // the target, in the scene
  const char* name;
};

// moon-map.yaml moved into the odometry frame of a robot standing at (x, y) in the scene
// (the odometry starts at the middle of the feet, 0.021 m behind the robot's origin).
std::string map_for_start(double x, double y) {
  const rhr::lipm::KeepOutMap m =
      rhr::lipm::load_keepout_map(RHR_SOURCE_DIR "/models/scenes/moon-map.yaml");
  char name[96];
  std::snprintf(name, sizeof name, "moon-map-from-%.3f-%.3f.yaml", x, y);
  const auto file = scratch_dir() / name;
  std::ofstream out(file);
  out << "rhr_keepout_map: 1\nframe: odometry\ncircles:\n";
  for (const auto& c : m.circles) {
    out << "  - { name: " << c.name << ", at: [" << c.centre.x() - x << ", " << c.centre.y() - y
        << "], radius: " << c.radius << " }\n";
  }
  return file.string();
}

class InTheMoonCorridor : public ::testing::TestWithParam<Trip> {};

TEST_P(InTheMoonCorridor, GoesToATargetAroundTheCraters) {
  const Trip& t = GetParam();
  // 10 cm steps (the fastest gait on the Moon), so that each trip takes seconds.
  Walk w(scene_with_robot_at("moon.yaml", t.start_x, t.start_y), {{"step_length_m", 0.1}},
         {{"map", map_for_start(t.start_x, t.start_y)}});
  // The target in the odometry frame: the scene's, less the start of the feet's middle.
  const double ox = t.start_x - 0.021, oy = t.start_y;
  EXPECT_EQ(w.run(go_to(t.x - ox, t.y - oy, t.heading_deg), 200), MotionStatus::Completed)
      << w.walker().failure().detail;
  EXPECT_FALSE(w.fell()) << summary(w);
  const Eigen::Vector3d at = w.feet_middle();
  EXPECT_LT(std::hypot(at.x() - t.x, at.y() - t.y), 0.05)
      << "ground truth (" << at.x() << ", " << at.y() << "), " << summary(w);
  EXPECT_NEAR(std::remainder(at.z() * 180 / kPi - t.heading_deg, 360), 0, 5) << summary(w);
  std::printf("moon corridor %s: ended at (%.3f, %.3f, %.1f°) for (%.3f, %.3f, %.0f°): %s\n",
              t.name, at.x(), at.y(), at.z() * 180 / kPi, t.x, t.y, t.heading_deg,
              summary(w).c_str());
}

INSTANTIATE_TEST_SUITE_P(
    Moon, InTheMoonCorridor,
    ::testing::Values(Trip{2.4, 0.0, 3.9, 0.35, 0, "BehindTheFirstCrater"},
                      Trip{4.6, 0.2, 6.4, -0.3, 0, "BehindTheSecondCrater"},
                      Trip{7.2, 0.0, 8.9, 0.5, 0, "BehindTheThirdCrater"},
                      Trip{4.6, 0.2, 5.6, 0.35, 90, "NorthOfTheSecondCrater"},
                      Trip{7.2, 0.0, 8.1, -0.35, -90, "SouthOfTheThirdCrater"}),
    [](const ::testing::TestParamInfo<Trip>& p) { return std::string(p.param.name); });

// A target inside a keep-out area, or one no way reaches, fails with that reason, and the
// robot does not move.
TEST(KeepOutAreas, ATargetInACraterOrWalledInFailsWithTheReason) {
  Walk w("moon.yaml", {}, {{"map", RHR_SOURCE_DIR "/models/scenes/moon-map.yaml"}});
  w.walker().request(go_to(3.25, 0.4, std::nullopt));
  EXPECT_EQ(w.walker().status(), MotionStatus::Failed);
  EXPECT_EQ(w.walker().failure().reason, rhr::sdk::LocomotionFailure::Unreachable);
  EXPECT_NE(w.walker().failure().detail.find("first crater"), std::string::npos)
      << w.walker().failure().detail;
  w.drive(0.5, [] { return false; });
  EXPECT_LT(w.moved().head<2>().norm(), 0.005) << "nothing moved";

  const auto file = scratch_dir() / "walled-in.yaml";
  {
    std::ofstream out(file);
    out << "rhr_keepout_map: 1\ncircles:\n";
    for (int k = 0; k < 10; ++k) {
      const double a = 2 * kPi * k / 10;
      out << "  - { at: [" << 2 + 0.8 * std::cos(a) << ", " << 0.8 * std::sin(a)
          << "], radius: 0.2 }\n";
    }
  }
  Walk v("lab.yaml", {}, {{"map", file.string()}});
  v.walker().request(go_to(2.0, 0.0, std::nullopt));
  EXPECT_EQ(v.walker().status(), MotionStatus::Failed);
  EXPECT_EQ(v.walker().failure().reason, rhr::sdk::LocomotionFailure::Blocked);
  // A target it can reach still walks afterwards.
  EXPECT_EQ(v.run(walk(2)), MotionStatus::Completed) << v.walker().failure().detail;
}

TEST(KeepOutAreas, ABadMapFileIsAClearConfigurationError) {
  const auto bad = scratch_dir() / "negative.yaml";
  std::ofstream(bad) << "rhr_keepout_map: 1\ncircles:\n  - { at: [1, 2], radius: -1 }\n";
  try {
    Walk w("moon.yaml", {}, {{"map", bad.string()}});
    ADD_FAILURE() << "a negative radius is refused";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("parameter 'map'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(bad.string() + ":3:27"), std::string::npos) << e.what();
  }
  try {
    Walk w("moon.yaml", {}, {{"map", "/nonexistent/moon-map.yaml"}});
    ADD_FAILURE() << "a missing map is refused";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/moon-map.yaml"), std::string::npos)
        << e.what();
  }
}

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
  if (const char* list = std::getenv("LIPM_PARAMS")) {  // "name=value,name=value"
    std::stringstream in(list);
    std::string item;
    while (std::getline(in, item, ',')) {
      const auto eq = item.find('=');
      if (eq != std::string::npos) params[item.substr(0, eq)] = std::atof(item.c_str() + eq + 1);
    }
  }
  std::map<std::string, std::string> texts;
  if (const char* m = std::getenv("LIPM_MAP")) texts["map"] = m;
  std::string scene = env;
  if (const char* at = std::getenv("LIPM_AT")) {  // "x,y": the robot moved there in the scene
    scene = scene_with_robot_at(env, std::atof(at), std::atof(std::strchr(at, ',') + 1));
  }
  Walk w(scene, params, texts);
  w.track_zmp_ = true;
  LocomotionRequest r = walk(std::getenv("LIPM_STEPS") ? std::atoi(std::getenv("LIPM_STEPS")) : 10);
  if (const char* g = std::getenv("LIPM_LEN")) r.step_length_m = std::atof(g);
  if (const char* g = std::getenv("LIPM_GOTO")) {  // "x,y,heading_deg" in the odometry frame
    double x = 0, y = 0, h = 0;
    std::sscanf(g, "%lf,%lf,%lf", &x, &y, &h);
    r = go_to(x, y, h);
  }
  if (!std::getenv("LIPM_STAND")) w.walker().request(r);
  if (const char* f = std::getenv("LIPM_PUSH")) {  // "fx,fy": N for 0.1 s, as WhenPushed does
    double fx = 0, fy = 0;
    std::sscanf(f, "%lf,%lf", &fx, &fy);
    w.push({fx, fy, 0}, 0.1, 1.0 + 0.8 + 2 * 0.8 + 0.1 + 0.3);
  }
  double next = 0;
  double t = 0;
  w.drive(std::getenv("LIPM_MAX") ? std::atof(std::getenv("LIPM_MAX")) : 20, [&] {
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
      const Eigen::Isometry3d lst = w.plant().ground_truth_link_pose("l_sole"),
                              rst = w.plant().ground_truth_link_pose("r_sole");
      const Eigen::Vector3d ls = lst.translation(), rs = rst.translation();
      std::printf("   soles L (%.3f %.3f %.3f) R (%.3f %.3f %.3f)\n", ls.x(), ls.y(), ls.z(),
                  rs.x(), rs.y(), rs.z());
      std::printf("   forces L %.1f R %.1f margin %.1f mm\n", lf, rf, w.last_zmp_margin_m() * 1e3);
      for (const auto& c : w.plant().sensors().contacts)
        std::printf(" %s %.1f", c.name.c_str(), c.normal_force_n);
      std::printf("\n");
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
