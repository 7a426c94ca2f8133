// What makes the plant fast must not change what it computes: the mass matrix by composite
// bodies against Simbody's calcM, the broad phase that skips whole bodies against a test of
// every pair, and a resting plant against one integrated step by step.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "rhr/sdk/kinematics.hpp"
#include "sim_fixture.hpp"
#include "stepping.hpp"

namespace {

using rhr::plugins::simbody::load_scene;
using rhr::plugins::simbody::World;
using rhr::plugins::simbody::WorldOptions;
using rhr::sdk::JointCommand;
using rhr_sim_test::hoap3_options;
using rhr_sim_test::hoap3_urdf;
using rhr_sim_test::standing;

World moon_world(WorldOptions options) {
  const auto urdf = hoap3_urdf();
  return World(urdf, "hoap3.urdf", load_scene(RHR_TEST_MODELS_DIR "/scenes/moon.yaml"), options,
               standing(rhr::sdk::RobotModel::from_urdf_string(urdf).joint_names()));
}

TEST(SimbodySpeed, TheMassMatrixByCompositeBodiesEqualsSimbodysCalcM) {
  World w = moon_world(hoap3_options());
  const rhr_sim_test::SteppingInPlace march(w.joint_names(), w.joint_state().position);
  double worst = 0;
  for (int i = 0; i < 3000; ++i) {
    w.command(JointCommand::positions(march.targets(i * 1e-3)));
    w.step(1e-3);
    if (i % 250 == 0) worst = std::max(worst, w.mass_matrix_deviation());
  }
  EXPECT_LT(worst, 1e-13) << "relative to calcM's largest entry";
  EXPECT_GT(worst, 0.0) << "the check compared nothing";
}

// The robot marching in place on the Moon, feet lifting and landing: the bodies skipped as
// clear of everything are skipped exactly when none of their points touches anything.
TEST(SimbodySpeed, SkippingClearBodiesFindsTheSameContactsBitForBit) {
  const auto trajectory = [](bool exhaustive) {
    auto options = hoap3_options();
    options.exhaustive_contacts = exhaustive;
    options.rest_speed = 0;
    World w = moon_world(options);
    const rhr_sim_test::SteppingInPlace march(w.joint_names(), w.joint_state().position);
    std::vector<double> out;
    for (int i = 0; i < 2500; ++i) {
      w.command(JointCommand::positions(march.targets(i * 1e-3)));
      w.step(1e-3);
      if (i % 50 != 49) continue;
      const auto q = w.joint_state().position;
      out.insert(out.end(), q.data(), q.data() + q.size());
      const Eigen::Isometry3d base = w.ground_truth().base;
      out.insert(out.end(), base.translation().data(), base.translation().data() + 3);
      for (const auto& [id, x] : w.ground_truth().objects) {
        out.insert(out.end(), x.translation().data(), x.translation().data() + 3);
      }
      for (const auto& c : w.sensors().contacts) out.push_back(c.normal_force_n);
    }
    return out;
  };
  const auto every_pair = trajectory(true);
  const auto broad = trajectory(false);
  ASSERT_EQ(every_pair.size(), broad.size());
  for (std::size_t i = 0; i < broad.size(); ++i) ASSERT_EQ(every_pair[i], broad[i]) << i;
}

struct Snapshot {
  Eigen::VectorXd q;
  Eigen::Isometry3d base;
  std::vector<Eigen::Vector3d> objects;
  std::vector<double> forces;
  Eigen::Vector3d accelerometer;
};

Snapshot snapshot(const World& w) {
  Snapshot s;
  s.q = w.joint_state().position;
  s.base = w.ground_truth().base;
  for (const auto& [id, x] : w.ground_truth().objects) s.objects.push_back(x.translation());
  const auto sensors = w.sensors();
  for (const auto& c : sensors.contacts) s.forces.push_back(c.normal_force_n);
  s.accelerometer = sensors.imu->linear_acceleration;
  return s;
}

// The robot lowers its arms, settles, and stands for a minute with the same command: the
// resting plant ends where the integrated one does, within 0.1 mm, 0.1 mrad and 1 % of
// each sole's force.
TEST(SimbodySpeed, ARestingPlantEndsWhereTheIntegratedOneDoes) {
  const auto run = [](bool rest, long* rested) {
    auto options = hoap3_options();
    if (!rest) options.rest_speed = 0;
    World w = moon_world(options);
    JointCommand arms;
    for (const char* j : {"r_shoulder_roll", "l_shoulder_roll"}) {
      const auto& names = w.joint_names();
      const auto k =
          static_cast<std::size_t>(std::find(names.begin(), names.end(), j) - names.begin());
      arms.add(k, rhr::sdk::JointMode::Position, j[0] == 'r' ? -0.2 : 0.2);
    }
    for (int i = 0; i < 60000; ++i) {
      w.command(arms);  // the same command every step, as a controller sends it
      w.step(1e-3);
    }
    *rested = w.rest_steps();
    return snapshot(w);
  };
  long rested = 0, never = 0;
  const Snapshot integrated = run(false, &never);
  const Snapshot resting = run(true, &rested);
  std::printf("rested %ld of 60000 steps; joints %.2e rad, base %.2e m apart\n", rested,
              (resting.q - integrated.q).cwiseAbs().maxCoeff(),
              (resting.base.translation() - integrated.base.translation()).norm());
  EXPECT_EQ(never, 0);
  EXPECT_GT(rested, 50000) << "the plant should rest for most of the minute";
  EXPECT_LT((resting.q - integrated.q).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT((resting.base.translation() - integrated.base.translation()).norm(), 1e-4);
  EXPECT_LT(Eigen::AngleAxisd(resting.base.linear().transpose() * integrated.base.linear()).angle(),
            1e-4);
  ASSERT_EQ(resting.objects.size(), integrated.objects.size());
  for (std::size_t o = 0; o < resting.objects.size(); ++o) {
    EXPECT_LT((resting.objects[o] - integrated.objects[o]).norm(), 1e-4) << "object " << o;
  }
  ASSERT_EQ(resting.forces.size(), integrated.forces.size());
  for (std::size_t c = 0; c < resting.forces.size(); ++c) {
    EXPECT_NEAR(resting.forces[c], integrated.forces[c], 0.01 * integrated.forces[c] + 1e-3)
        << "sole switch " << c;
  }
  EXPECT_LT((resting.accelerometer - integrated.accelerometer).norm(), 1e-3);
}

// A resting plant wakes for a new target and for a push, and moves as one that never rested.
TEST(SimbodySpeed, ARestingPlantWakesForACommandAndForAWrench) {
  World w = moon_world(hoap3_options());
  for (int i = 0; i < 3000; ++i) w.step(1e-3);
  ASSERT_TRUE(w.resting()) << "standing still for 3 s, the plant should rest";
  const auto names = w.joint_names();
  const auto k = static_cast<std::size_t>(
      std::find(names.begin(), names.end(), "r_shoulder_pitch") - names.begin());
  const double before = w.joint_state().position[static_cast<Eigen::Index>(k)];
  JointCommand raise;
  raise.add(k, rhr::sdk::JointMode::Position, before + 0.3);
  w.command(raise);
  w.step(1e-3);
  EXPECT_FALSE(w.resting());
  for (int i = 0; i < 500; ++i) w.step(1e-3);
  EXPECT_NEAR(w.joint_state().position[static_cast<Eigen::Index>(k)], before + 0.3, 0.01);
  for (int i = 0; i < 3000; ++i) w.step(1e-3);
  ASSERT_TRUE(w.resting());
  const Eigen::Vector3d at = w.ground_truth().base.translation();
  rhr::sdk::ExternalWrench push;
  push.link = "base_link";
  push.wrench.force = Eigen::Vector3d(0, 3, 0);
  push.duration_s = 0.1;
  w.apply_wrench(push);
  w.step(1e-3);
  EXPECT_FALSE(w.resting());
  for (int i = 0; i < 100; ++i) w.step(1e-3);
  EXPECT_GT((w.ground_truth().base.translation() - at).norm(), 1e-5) << "the push moved nothing";
}

}  // namespace
