// A scene's solids as object records (scene_objects.hpp): ids, attributes, the size added
// from the solids' bounding box at the scene pose, and malformed scenes named by line.
#include <gtest/gtest.h>

#include <string>

#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/scene_objects.hpp"
#include "rhr_test/temp_dir.hpp"

namespace {

using rhr::sdk::read_scene_objects;
using rhr::sdk::SceneReadError;

const rhr::sdk::SceneObject* find(const std::vector<rhr::sdk::SceneObject>& all,
                                  const std::string& id) {
  for (const auto& o : all) {
    if (o.record.id == id) return &o;
  }
  return nullptr;
}

TEST(SceneObjects, TheMoonsAntennaSpoonAndCup) {
  const auto all = read_scene_objects(RHR_TEST_MODELS_DIR "/scenes/moon.yaml");
  const auto* antenna = find(all, "antenna");
  ASSERT_NE(antenna, nullptr);
  EXPECT_TRUE(antenna->dynamic);
  EXPECT_FALSE(find(all, "rock")->dynamic);
  // Base 8 x 8 x 2 cm from z = 0, rod to 0.24, ball of radius 3 cm centred at 0.25.
  EXPECT_LT((antenna->size - Eigen::Vector3d(0.08, 0.08, 0.28)).norm(), 1e-9)
      << antenna->size.transpose();
  EXPECT_LT((antenna->centre - Eigen::Vector3d(0, 0, 0.14)).norm(), 1e-9);
  EXPECT_LT((antenna->pose.translation() - Eigen::Vector3d(1.6, -0.25, 0.16)).norm(), 1e-12);
  const auto catalogued = rhr::sdk::CatalogueObject::from_record(antenna->record);
  EXPECT_EQ(catalogued.colour, "blue");
  EXPECT_EQ(catalogued.part_colours, (std::vector<std::string>{"white", "silver"}));
  EXPECT_EQ(catalogued.tag, "AR:7");
  EXPECT_LT((catalogued.size - antenna->size).norm(), 1e-5);
  // The spoon lies turned by 90°: its extents along the world axes swap x and y.
  const auto* spoon = find(all, "spoon");
  ASSERT_NE(spoon, nullptr);
  EXPECT_NEAR(spoon->size.x(), 0.026, 1e-9);
  EXPECT_NEAR(spoon->size.y(), 0.1325, 1e-9);
  const auto* cup = find(all, "cup");
  EXPECT_LT((cup->size - Eigen::Vector3d(0.064, 0.064, 0.075)).norm(), 1e-9);
}

TEST(SceneObjects, MalformedScenesNameTheLine) {
  rhr_test::TempDir dir("rhr_scene_objects");
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {"objects:\n  - { shape: box, size: [1, 1, 1] }\n", ":2:5: objects[0]: missing 'id'"},
      {"objects:\n  - { id: a, shape: cone, size: [1] }\n",
       "objects[0].shape: unknown shape 'cone'"},
      {"static:\n  - { id: a, shape: box, size: [1, -1, 1] }\n", "sizes must be positive"},
      {"objects:\n  - { id: a, shape: sphere, size: [1, 2] }\n", "objects[0].size: expected 1"},
      {"objects:\n  - { id: a, shape: composite }\n", "a composite needs a list of parts"},
      {"objects:\n  - { id: a, shape: box, size: [1, 1, 1], at: [0, .inf, 0] }\n",
       "must be finite"},
      {"objects: [ { id: a\n", "not valid YAML"},
      {"objects: 3\n", "objects: expected a list"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const auto file = dir.write("s" + std::to_string(i++) + ".yaml", c.text);
    try {
      read_scene_objects(file);
      ADD_FAILURE() << "accepted:\n" << c.text;
    } catch (const SceneReadError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(read_scene_objects(dir.path() / "missing.yaml"), SceneReadError);
}

}  // namespace
