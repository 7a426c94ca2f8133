// The keep-out map: what a map file may say, how a bad one is refused, and the way around.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "keepout_map.hpp"

namespace {

using rhr::lipm::KeepOutMap;
using rhr::lipm::load_keepout_map;
using rhr::lipm::MapError;
using rhr::lipm::parse_keepout_map;
using rhr::lipm::plan_path;

std::string error_of(const std::string& yaml) {
  try {
    parse_keepout_map(yaml, "m.yaml");
  } catch (const MapError& e) {
    return e.what();
  }
  return "";
}

TEST(KeepOutMap, TheMoonMapHoldsTheCratersOfTheScene) {
  const KeepOutMap m = load_keepout_map(RHR_SOURCE_DIR "/models/scenes/moon-map.yaml");
  ASSERT_EQ(m.circles.size(), 3u);
  EXPECT_EQ(m.circles[0].name, "first crater");
  EXPECT_NEAR(m.circles[0].centre.x(), 3.221, 1e-12);
  EXPECT_NEAR(m.circles[1].radius, 0.40, 1e-12);
}

TEST(KeepOutMap, BadFilesAreRefusedNamingFileLineAndWhy) {
  EXPECT_EQ(error_of("rhr_keepout_map: 1\ncircles:\n  - { at: [1, 2], radius: -0.3 }\n"),
            "m.yaml:3:27: circles[0].radius: -0.3 must be positive");
  EXPECT_EQ(error_of("rhr_keepout_map: 1\ncircles:\n  - { at: [1], radius: 0.3 }\n"),
            "m.yaml:3:11: circles[0].at: expected [x, y] in metres");
  EXPECT_EQ(error_of("rhr_keepout_map: 1\ncircles:\n  - { at: [1, x], radius: 0.3 }\n"),
            "m.yaml:3:15: circles[0].at: 'x' is not a number");
  EXPECT_EQ(error_of("rhr_keepout_map: 1\ncircles:\n  - { at: [1, .nan], radius: 0.3 }\n"),
            "m.yaml:3:15: circles[0].at: must be finite");
  EXPECT_EQ(error_of("rhr_keepout_map: 1\ncircles:\n  - { at: [1, 2], radius: 0.3, r: 1 }\n"),
            "m.yaml:3:32: circles[0]: unknown key 'r' (expected one of: at, name, radius)");
  EXPECT_EQ(error_of("rhr_keepout_map: 2\ncircles: []\n"),
            "m.yaml:1:18: rhr_keepout_map: version 2 is not 1");
  EXPECT_EQ(error_of("circles: []\n"),
            "m.yaml:1:1: rhr_keepout_map: missing (this reader reads "
            "version 1)");
  EXPECT_EQ(error_of("rhr_keepout_map: 1\nframe: world\ncircles: []\n"),
            "m.yaml:2:8: frame: the only frame is 'odometry'");
  EXPECT_NE(error_of("rhr_keepout_map: 1\ncircles: [\n").find("m.yaml:"), std::string::npos);
  EXPECT_NE(error_of("rhr_keepout_map: 1\ncircles: [\n").find("not valid YAML"), std::string::npos);
  EXPECT_EQ(error_of(""), "m.yaml: empty; a keep-out map has rhr_keepout_map: 1 and circles");
  try {
    load_keepout_map("/nonexistent/map.yaml");
    ADD_FAILURE() << "a missing file is refused";
  } catch (const MapError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/map.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("keep-out map"), std::string::npos) << e.what();
  }
}

TEST(KeepOutMap, TheWayGoesAroundACircleKeepingTheClearance) {
  KeepOutMap m;
  m.circles.push_back({"hole", {1.0, 0.05}, 0.3});
  const auto path = plan_path(m, {0, 0}, {2, 0}, 0.15);
  ASSERT_TRUE(path.has_value());
  ASSERT_GE(path->size(), 2u) << "around the hole, not through it";
  EXPECT_EQ(path->back(), Eigen::Vector2d(2, 0));
  double length = 0;
  Eigen::Vector2d at(0, 0);
  for (const auto& p : *path) {
    // Every leg of the way keeps 0.45 m from the centre.
    const Eigen::Vector2d d = p - at;
    for (double s = 0; s <= 1; s += 0.01) {
      EXPECT_GE((at + s * d - m.circles[0].centre).norm(), 0.45 - 1e-6);
    }
    length += d.norm();
    at = p;
  }
  // Around the side the hole leaves wider (y < 0): about 2 · √(1 + 0.5²) ≈ 2.24 m.
  EXPECT_LT(length, 2.4);
  EXPECT_LT((*path)[0].y(), 0) << "the shorter side";
  // Nothing in the way: straight there.
  EXPECT_EQ(plan_path(m, {0, 1}, {2, 1}, 0.15)->size(), 1u);
}

TEST(KeepOutMap, AnEnclosedTargetHasNoWay) {
  KeepOutMap m;
  for (int k = 0; k < 8; ++k) {
    const double a = k * 3.14159265358979 / 4;
    m.circles.push_back({"ring", {2 + 0.6 * std::cos(a), 0.6 * std::sin(a)}, 0.25});
  }
  EXPECT_FALSE(plan_path(m, {0, 0}, {2, 0}, 0.1).has_value());
  ASSERT_NE(rhr::lipm::keepout_at(m, {2.6, 0.0}, 0.1), nullptr);
  EXPECT_EQ(rhr::lipm::keepout_at(m, {2.0, 0.0}, 0.1), nullptr);
}

}  // namespace
