// The contact broad phase and the per-island solve: the same contacts as a test of every
// pair, the same step as one solve of the whole system, and scenes of many objects, some
// touching, that settle.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <sstream>

#include "aabb_tree.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "sim_fixture.hpp"

namespace {

using rhr::plugins::simbody::AabbTree;
using rhr::plugins::simbody::parse_scene;
using rhr::plugins::simbody::World;
using rhr_sim_test::hoap3_options;
using rhr_sim_test::hoap3_urdf;
using rhr_sim_test::standing;

TEST(AabbTree, ListsEverySphereABallMayTouch) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pos(-5, 5), rad(0.01, 1.5);
  std::vector<Eigen::Vector3d> centres;
  std::vector<double> radii;
  for (int i = 0; i < 700; ++i) {
    centres.emplace_back(pos(rng), pos(rng), 0.2 * pos(rng));
    radii.push_back(i % 50 == 0 ? 8.0 : rad(rng));  // a few huge ones, as cliffs are
  }
  AabbTree tree;
  tree.build(centres, radii, 0);
  EXPECT_EQ(tree.size(), centres.size());
  std::vector<int> found;
  for (int q = 0; q < 300; ++q) {
    const Eigen::Vector3d p(pos(rng), pos(rng), pos(rng));
    const double r = 0.5 * rad(rng);
    found.clear();
    tree.query(p, r, found);
    std::sort(found.begin(), found.end());
    EXPECT_TRUE(std::adjacent_find(found.begin(), found.end()) == found.end()) << "listed twice";
    for (std::size_t i = 0; i < centres.size(); ++i) {
      const Eigen::Vector3d d = (p - centres[i]).cwiseAbs();
      const bool boxes_meet = (d.array() <= radii[i] + r).all();
      const bool listed = std::binary_search(found.begin(), found.end(), static_cast<int>(i));
      EXPECT_EQ(listed, boxes_meet) << "sphere " << i << " query " << q;
    }
  }
  tree.build({}, {}, 0);
  found.clear();
  tree.query(Eigen::Vector3d::Zero(), 1, found);
  EXPECT_TRUE(found.empty());
}

// A table (static), a stack of three boxes, a ball against a box, and a cylinder lying
// across two blocks: objects resting on objects, so the broad phase has near pairs.
const char* kNearPairs = R"(rhr_scene: 1
static:
  - { id: table, shape: box, size: [0.4, 0.6, 0.2], at: [0.7, 0, 0.1] }
objects:
  - { id: b0, mass: 0.2, shape: box, size: [0.06, 0.06, 0.06], at: [0.7, -0.15, 0.231] }
  - { id: b1, mass: 0.2, shape: box, size: [0.06, 0.06, 0.06], at: [0.705, -0.15, 0.292], rpy_deg: [0, 0, 10] }
  - { id: b2, mass: 0.2, shape: box, size: [0.06, 0.06, 0.06], at: [0.71, -0.15, 0.353] }
  - { id: ball, mass: 0.1, shape: sphere, size: [0.03], at: [0.7, 0.02, 0.231] }
  - { id: wall, mass: 0.3, shape: box, size: [0.02, 0.1, 0.06], at: [0.7, 0.06, 0.231] }
  - { id: l, mass: 0.1, shape: box, size: [0.03, 0.03, 0.03], at: [1.2, -0.05, 0.016] }
  - { id: r, mass: 0.1, shape: box, size: [0.03, 0.03, 0.03], at: [1.2, 0.05, 0.016] }
  - { id: rod, mass: 0.1, shape: cylinder, size: [0.012, 0.2], at: [1.2, 0, 0.045], rpy_deg: [90, 0, 0] }
)";

std::vector<double> trajectory(const std::string& scene, bool exhaustive, bool single, int steps) {
  const auto urdf = hoap3_urdf();
  auto options = hoap3_options();
  options.exhaustive_contacts = exhaustive;
  options.single_island = single;
  World w(urdf, "hoap3.urdf", parse_scene(scene, "near.yaml"), options,
          standing(rhr::sdk::RobotModel::from_urdf_string(urdf).joint_names()));
  std::vector<double> out;
  for (int i = 0; i < steps; ++i) {
    w.step(1e-3);
    if (i % 25 != 24) continue;
    for (const auto& o : w.scene().objects) {
      const Eigen::Isometry3d x = w.ground_truth().objects.at(o.id);
      out.insert(out.end(), x.translation().data(), x.translation().data() + 3);
      out.insert(out.end(), x.linear().data(), x.linear().data() + 9);
    }
    const auto q = w.joint_state().position;
    out.insert(out.end(), q.data(), q.data() + q.size());
  }
  return out;
}

TEST(SimbodyBroadPhase, FindsTheSameContactsAsTestingEveryPairBitForBit) {
  const auto every_pair = trajectory(kNearPairs, true, true, 300);
  const auto broad = trajectory(kNearPairs, false, true, 300);
  ASSERT_EQ(every_pair.size(), broad.size());
  for (std::size_t i = 0; i < broad.size(); ++i)
    ASSERT_EQ(every_pair[i], broad[i]) << "sample " << i;
}

TEST(SimbodyBroadPhase, IslandBySolveMatchesTheWholeSystemSolve) {
  const auto whole = trajectory(kNearPairs, false, true, 300);
  const auto islands = trajectory(kNearPairs, false, false, 300);
  ASSERT_EQ(whole.size(), islands.size());
  double worst = 0;
  for (std::size_t i = 0; i < whole.size(); ++i)
    worst = std::max(worst, std::abs(whole[i] - islands[i]));
  EXPECT_LT(worst, 1e-9) << "the islands' step differs from the whole system's beyond rounding";
}

// A tower of 24 boxes, each resting on the one below: one island of 144 mobilities, which
// is solved as a sparse matrix. Wide and narrow boxes alternate, so that the corners of one
// lie on a face of the next (contacts are corner points).
std::string tower(int boxes) {
  std::ostringstream os;
  os << "rhr_scene: 1\nobjects:\n";
  for (int k = 0; k < boxes; ++k) {
    const char* width = k % 2 == 0 ? "0.06" : "0.04";
    os << "  - { id: t" << k << ", mass: 0.1, shape: box, size: [" << width << ", " << width
       << ", 0.05], at: [1, 0, " << 0.025 + 0.0502 * k << "] }\n";
  }
  return os.str();
}

TEST(SimbodyBroadPhase, ATowerOfTouchingObjectsStandsAndMatchesTheDenseSolve) {
  const std::string scene = tower(24);
  const auto sparse = trajectory(scene, false, false, 400);
  const auto dense = trajectory(scene, false, true, 400);
  ASSERT_EQ(sparse.size(), dense.size());
  double worst = 0;
  for (std::size_t i = 0; i < dense.size(); ++i)
    worst = std::max(worst, std::abs(dense[i] - sparse[i]));
  EXPECT_LT(worst, 1e-8) << "the sparse solve of the tower differs from the dense one";

  const auto urdf = hoap3_urdf();
  World w(urdf, "hoap3.urdf", parse_scene(scene, "tower.yaml"), hoap3_options(),
          standing(rhr::sdk::RobotModel::from_urdf_string(urdf).joint_names()));
  double worst_pen = 0;
  for (int i = 0; i < 400; ++i) {
    w.step(1e-3);
    worst_pen = std::max(worst_pen, w.max_penetration());
  }
  // The bottom contacts carry the whole tower, 23.5 N on four corners of 4,000 N/m each
  // (object_stiffness_per_kg · 0.1 kg): 1.5 mm at rest, more while the boxes land.
  EXPECT_LT(worst_pen, 0.005) << "boxes sank into each other or the floor";
  const auto top = w.ground_truth().objects.at("t23").translation();
  EXPECT_NEAR(top.x(), 1.0, 0.005) << "the tower leans";
  EXPECT_NEAR(top.y(), 0.0, 0.005) << "the tower leans";
  // 23 boxes below it, each contact compressed by the weight above it (about 18 mm in all).
  EXPECT_NEAR(top.z(), 0.025 + 23 * 0.05, 0.03) << "the top box does not rest on the others";
}

TEST(SimbodyBroadPhase, AThousandObjectsStepAndRestOnTheFloor) {
  std::ostringstream os;
  os << "rhr_scene: 1\nobjects:\n";
  for (int i = 0; i < 1000; ++i) {
    os << "  - { id: o" << i << ", mass: 0.1, shape: sphere, size: [0.02], at: ["
       << 1.0 + 0.1 * (i / 32) << ", " << 0.1 * (i % 32 - 16) << ", 0.0205] }\n";
  }
  const auto urdf = hoap3_urdf();
  World w(urdf, "hoap3.urdf", parse_scene(os.str(), "many.yaml"), hoap3_options(),
          standing(rhr::sdk::RobotModel::from_urdf_string(urdf).joint_names()));
  for (int i = 0; i < 50; ++i) w.step(1e-3);
  const auto truth = w.ground_truth().objects;
  EXPECT_EQ(truth.size(), 1000u);
  for (const auto& [id, x] : truth) {
    ASSERT_TRUE(x.translation().allFinite()) << id;
    EXPECT_NEAR(x.translation().z(), 0.02, 0.002) << id;
  }
}

}  // namespace
