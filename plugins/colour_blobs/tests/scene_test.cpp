// colour_blobs on frames the simbody plant renders of the shipped scenes: the seed's use
// (the antenna on its rock, seen from the Moon start pose, at the right distance), the
// Moon's floor and sky never taken for objects, positions that do not move when the head
// turns, and a robot whose right camera is mounted askew (rectified from its kinematics).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>

#include "rhr_test/temp_dir.hpp"
#include "scene_rig.hpp"

namespace {

using colour_blobs_test::kSource;
using colour_blobs_test::Rig;
using rhr::sdk::Detection;

const Detection* find(const std::vector<Detection>& ds, const std::string& id) {
  for (const auto& d : ds) {
    if (d.object_id == id) return &d;
  }
  return nullptr;
}

// Horizontal distance from the base origin to a world point, by ground truth.
double true_distance(const Rig& rig, const Eigen::Vector3d& world) {
  const Eigen::Vector3d b = rig.base().inverse() * world;
  return std::hypot(b.x(), b.y());
}

TEST(MoonScene, TheAntennaIsFoundFromTheStartPoseAtTheRightDistance) {
  Rig rig("models/scenes/moon.yaml");
  rig.settle();
  const auto frame = rig.capture();
  ASSERT_TRUE(frame.ground.known) << "standing on both soles: the ground is known";
  EXPECT_NEAR(frame.ground.up.z(), 1.0, 0.02);
  const auto found = rig.perception().detect(frame);
  const Detection* antenna = find(found, "antenna");
  ASSERT_NE(antenna, nullptr) << found.size() << " detection(s), none the antenna";
  EXPECT_EQ(antenna->colour, "blue");
  const auto* o = rig.find("antenna");
  const Eigen::Vector3d truth = rig.centre_world(*o);
  const double expected = true_distance(rig, truth);
  EXPECT_NEAR(antenna->distance_m, expected, 0.05 * expected)
      << "seen at " << antenna->distance_m << " m, is at " << expected << " m";
  const double error = (rig.world(*antenna) - truth).norm();
  EXPECT_LT(error, 0.02 + 0.03 * expected + 0.5 * o->size.norm());
  std::printf(
      "antenna from the Moon start pose: distance %.3f m seen, %.3f m true (%+.1f %%), "
      "3-D error %.1f mm, confidence %.2f\n",
      antenna->distance_m, expected, 100 * (antenna->distance_m / expected - 1), 1000 * error,
      antenna->confidence);
  // Ball and rod merged: the box spans the antenna's height, about 0.27 m at 1.6 m.
  const double height_px = antenna->box_left.height;
  const double expected_px = frame.left_info.fy * o->size.z() / expected;
  EXPECT_GT(height_px, 0.8 * expected_px) << "the white ball is part of the antenna's box";
  EXPECT_GT(antenna->confidence, 0.5);
  // Bearing: to the right of straight ahead (the antenna is at y = -0.25).
  const Eigen::Vector3d b = rig.base().inverse() * truth;
  EXPECT_NEAR(antenna->bearing_rad, std::atan2(b.y(), b.x()), 0.03);
  // Its covariance says how far it can be trusted: depth σ about a few cm at 1.6 m.
  const double sigma = std::sqrt(antenna->covariance.trace());
  EXPECT_GT(sigma, 0.002);
  EXPECT_LT(sigma, 0.15);
}

TEST(MoonScene, FloorAndSkyAreNeverObjects) {
  Rig rig("models/scenes/moon.yaml");
  // Looking left, away from every object, and down at the floor or up into the sky.
  for (double pan : {40.0, 60.0}) {
    for (double tilt : {-45.0, -20.0, 0.0, 15.0}) {
      rig.settle(pan, tilt);
      const auto found = rig.perception().detect(rig.capture());
      for (const auto& d : found) {
        ADD_FAILURE() << "pan " << pan << " tilt " << tilt << ": '" << d.object_id << "' ("
                      << d.colour << ") at " << rig.world(d).transpose();
      }
    }
  }
}

TEST(MoonScene, TurningTheHeadLeavesPositionsInTheBaseFrame) {
  Rig rig("models/scenes/moon.yaml");
  std::vector<Eigen::Vector3d> seen;
  for (double pan : {-20.0, -10.0, 0.0, 10.0}) {
    rig.settle(pan, -10);
    const auto frame = rig.capture();
    const auto* a = find(rig.perception().detect(frame), "antenna");
    ASSERT_NE(a, nullptr) << "pan " << pan;
    seen.push_back(a->position_base);
    // The left camera's pose follows the head.
    const double yaw =
        std::atan2(frame.left_in_base.linear()(1, 0), frame.left_in_base.linear()(0, 0));
    EXPECT_NEAR(yaw * 180 / rhr::sdk::kPi, pan, 1.0);
  }
  for (const auto& p : seen) EXPECT_LT((p - seen.front()).norm(), 0.06) << p.transpose();
}

TEST(LabScene, TheCupIsFoundOnTheTable) {
  Rig rig("models/scenes/lab.yaml");
  rig.settle(0, -40);
  const auto found = rig.perception().detect(rig.capture());
  const Detection* cup = find(found, "cup");
  ASSERT_NE(cup, nullptr);
  EXPECT_EQ(cup->colour, "red");
  const auto* o = rig.find("cup");
  const Eigen::Vector3d truth = rig.centre_world(*o);
  EXPECT_LT((rig.world(*cup) - truth).norm(), 0.02 + 0.03 * 0.3 + 0.5 * o->size.norm());
}

// The HOAP-3 with its right camera turned 1° in roll, 1.5° in pitch and 2° in yaw and
// shifted 3 mm: its kinematics say so, the frame carries it, and rectification restores
// the rows.
TEST(MoonScene, AnAskewRightCameraIsRectifiedFromTheKinematics) {
  rhr_test::TempDir dir("colour_blobs_askew");
  std::ifstream in(kSource + "/models/hoap3/hoap3.urdf");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string urdf = ss.str();
  const std::string from = "<origin xyz=\"0.05 -0.03 -0.004\" rpy=\"0 0 0\"/>";
  const auto at = urdf.find(from);
  ASSERT_NE(at, std::string::npos) << "the r_camera mount is not where the test expects it";
  urdf.replace(at, from.size(), "<origin xyz=\"0.053 -0.03 -0.002\" rpy=\"0.0175 0.026 0.035\"/>");
  // Meshes and other files are not referenced: the URDF stands alone.
  const auto model = dir.write("hoap3_askew.urdf", urdf);
  rhr::sdk::Params plant;
  plant.set("model", model.string());
  Rig rig("models/scenes/moon.yaml", plant);
  rig.settle();
  const auto frame = rig.capture();
  EXPECT_GT(Eigen::AngleAxisd(frame.right_in_left.linear()).angle(), 0.04);
  const auto* o = rig.find("antenna");
  const Eigen::Vector3d truth = rig.centre_world(*o);
  const double expected = true_distance(rig, truth);
  const auto* antenna = find(rig.perception().detect(frame), "antenna");
  ASSERT_NE(antenna, nullptr);
  EXPECT_NEAR(antenna->distance_m, expected, 0.05 * expected);

  rhr::sdk::Params as_rectified;
  as_rectified.set("rectify", false);
  colour_blobs_test::PerceptionUnderTest naive(as_rectified);
  naive.perception->set_catalogue(rig.catalogue);
  const auto* wrong = find(naive.perception->detect(frame), "antenna");
  if (wrong) {
    EXPECT_GT(std::abs(wrong->distance_m - expected), 0.05 * expected)
        << "taken as rectified, the askew pair should misjudge the distance";
  }
}

}  // namespace
