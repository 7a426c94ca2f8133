// The scene format: the shipped scenes load, and every malformed scene is an error that
// names the file, the line and the problem.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "rhr_test/temp_dir.hpp"
#include "scene.hpp"

namespace {

using rhr::plugins::simbody::load_scene;
using rhr::plugins::simbody::parse_scene;
using rhr::plugins::simbody::SceneError;
using rhr::plugins::simbody::ShapeType;

TEST(Scene, TheShippedMoonAndLabScenesLoad) {
  const auto moon = load_scene(RHR_TEST_MODELS_DIR "/scenes/moon.yaml");
  EXPECT_EQ(moon.name, "moon");
  EXPECT_NEAR(moon.gravity.z(), -1.62, 1e-12);
  EXPECT_GE(moon.ground.craters.size(), 2u);
  std::set<std::string> ids;
  for (const auto& o : moon.objects) ids.insert(o.id);
  for (const auto& o : moon.statics) ids.insert(o.id);
  for (const char* id : {"antenna", "antenna_site", "spoon", "cup", "cliff_left", "cliff_right"}) {
    EXPECT_EQ(ids.count(id), 1u) << id;
  }
  const auto lab = load_scene(RHR_TEST_MODELS_DIR "/scenes/lab.yaml");
  EXPECT_NEAR(lab.gravity.z(), -9.81, 1e-12);
  EXPECT_EQ(lab.objects.size(), 2u);
  EXPECT_EQ(lab.objects[1].parts[0].type, ShapeType::Cylinder);
  EXPECT_EQ(lab.objects[0].attributes.at("shape"), "spoon");
}

TEST(Scene, CompositesColoursAndPosesAreRead) {
  const auto s = parse_scene(R"(rhr_scene: 1
objects:
  - id: t
    mass: 1
    shape: composite
    colour: [255, 0, 0]
    at: [1, 2, 3]
    rpy_deg: [0, 0, 90]
    parts:
      - { shape: box, size: [0.2, 0.4, 0.6] }
      - { shape: sphere, size: [0.1], at: [0, 0, 0.5], colour: [0, 0, 255] }
)",
                             "t.yaml");
  ASSERT_EQ(s.objects.size(), 1u);
  const auto& o = s.objects[0];
  EXPECT_EQ(o.parts[0].half, Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(o.parts[0].colour.r, 255);
  EXPECT_EQ(o.parts[1].colour.b, 255);
  EXPECT_NEAR((o.pose.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0,
              1e-12);
  EXPECT_NEAR(o.parts[1].pose.translation().z(), 0.5, 1e-12);
}

void expect_error(const std::string& yaml, const std::string& fragment, int line) {
  try {
    parse_scene(yaml, "bad.yaml");
    ADD_FAILURE() << "accepted; expected an error with '" << fragment << "'";
  } catch (const SceneError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
    const std::string place = line > 0 ? "bad.yaml:" + std::to_string(line) + ":" : "bad.yaml: ";
    EXPECT_EQ(what.rfind(place, 0), 0u) << what;
  }
}

TEST(Scene, BadScenesNameTheFileLineAndProblem) {
  expect_error("rhr_scene: 1\nobjects:\n  - { id: a, mass: 1, shape: cone, size: [1] }\n",
               "unknown shape 'cone'", 3);
  expect_error("rhr_scene: 1\nobjects:\n  - { id: a, mass: 1, shape: box, size: [1, -2, 1] }\n",
               "sizes must be positive", 3);
  expect_error("rhr_scene: 1\nobjects:\n  - { id: a, shape: box, size: [1, 1, 1] }\n",
               "needs 'mass'", 3);
  expect_error("rhr_scene: 1\nobjects:\n  - { id: a, mass: 0, shape: box, size: [1, 1, 1] }\n",
               "mass must be positive", 3);
  expect_error("rhr_scene: 1\nstatic:\n  - { id: a, shape: box, size: [1, 1] }\n",
               "expected 3 numbers", 3);
  expect_error(
      "rhr_scene: 1\nstatic:\n  - { id: a, shape: box, size: [1, 1, 1] }\n  - { id: a, shape: "
      "sphere, size: [1] }\n",
      "repeats", 4);
  expect_error("rhr_scene: 2\n", "not supported", 1);
  expect_error("name: x\n", "rhr_scene", 1);
  expect_error("rhr_scene: 1\ngravty: [0, 0, -1]\n", "unknown key 'gravty'", 2);
  expect_error("rhr_scene: 1\ngravity: [0, 0, .nan]\n", "finite", 2);
  expect_error("rhr_scene: 1\ngravity: [0, 0, x]\n", "is not a number", 2);
  expect_error("rhr_scene: 1\nground: { craters: [ { at: [0, 0], radius: -1, depth: 1 } ] }\n",
               "positive", 2);
  expect_error(
      "rhr_scene: 1\nobjects: [ {id: a, mass: 1, shape: box, size: [1,1,1], colour: "
      "[300, 0, 0]} ]\n",
      "0..255", 2);
  expect_error("rhr_scene: [1\n", "not valid YAML", 2);
}

// 200,000 nested collections once reached yaml-cpp (whose guard said "bad file"), and a
// scene file was read whole before its size was checked.
TEST(Scene, DeepAndOversizedScenesAreRefusedWithThePlace) {
  for (const char* open : {"[", "{a: "}) {
    SCOPED_TRACE(open);
    std::string deep = "rhr_scene: 1\nobjects: ";
    for (int i = 0; i < 200000; ++i) deep += open;
    expect_error(deep, "nesting is too deep: more than 64 levels", 2);
  }
  expect_error("rhr_scene: 1\nstatic: &s [*s]\n", "alias '*s' is inside the node it names", 2);
  expect_error(std::string(rhr::plugins::simbody::kMaxSceneBytes + 1, '#'),
               "bad.yaml: scene is 8388609 bytes; the limit is 8388608 (8 MiB)", 0);

  rhr_test::TempDir dir;
  const auto big = dir.path() / "big.yaml";
  std::ofstream(big).close();
  std::filesystem::resize_file(big, std::uintmax_t{1} << 32);  // sparse: nothing is written
  try {
    load_scene(big);
    ADD_FAILURE() << "read";
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()),
              big.string() +
                  ": file is 4294967296 bytes; the limit is 8388608 (8 MiB) (a scene file)");
  }
}

TEST(Scene, FilesThatAreNotScenesAreRefused) {
  EXPECT_THROW(load_scene("/no/such/scene.yaml"), SceneError);
  EXPECT_THROW(load_scene(RHR_TEST_MODELS_DIR), SceneError);
  try {
    load_scene(RHR_TEST_MODELS_DIR "/hoap3/hoap3.urdf");
    ADD_FAILURE() << "a URDF was read as a scene";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("hoap3.urdf"), std::string::npos) << e.what();
  }
}

}  // namespace

namespace {

using rhr::plugins::simbody::kMaxSceneObjects;

TEST(Scene, AbsurdValuesAreRefusedWhereTheyAre) {
  const std::string head = "rhr_scene: 1\nobjects:\n";
  const std::string box = "  - { id: a, mass: 1, shape: box, size: [0.1, 0.1, 0.1]";
  expect_error(head + box + ", at: [1e300, 0, 0] }\n", "objects[0].at[0]: 1e300 is out of range",
               3);
  expect_error(head + box + ", at: [0, 0, -20000] }\n", "positions are within ±10 km", 3);
  expect_error(head + "  - { id: a, mass: 1e300, shape: sphere, size: [0.1] }\n",
               "objects[0].mass: 1e300 is out of range: a mass is 0.1 g to 10 t", 3);
  expect_error(head + "  - { id: a, mass: 1e-9, shape: sphere, size: [0.1] }\n",
               "out of range: a mass", 3);
  expect_error(head + "  - { id: a, mass: 1, shape: sphere, size: [1e-300] }\n", "size under 1 mm",
               3);
  expect_error(head + "  - { id: a, mass: 1, shape: cylinder, size: [0.1, 1e300] }\n",
               "size over 10 km", 3);
  expect_error(head + box + ", rpy_deg: [0, 1e300, 0] }\n", "objects[0].rpy_deg[1]", 3);
  expect_error("rhr_scene: 1\nground: { craters: [ { at: [0, 0], radius: 1e300, depth: 1 } ] }\n",
               "ground.craters[0].radius: 1e300 is out of range: sizes are 1 mm to 10 km", 2);
  expect_error("rhr_scene: 1\nground: { craters: [ { at: [1e300, 0], radius: 1, depth: 1 } ] }\n",
               "ground.craters[0].at[0]", 2);
  expect_error("rhr_scene: 1\nground: { craters: [ { at: [0, 0], radius: 1, depth: 1e9 } ] }\n",
               "depth is 1 mm to 1 km", 2);
  expect_error("rhr_scene: 1\nrobot: { at: [0, 1e300] }\n", "robot.at[1]", 2);
  expect_error("rhr_scene: 1\nrobot: { yaw_deg: 1e300 }\n", "robot.yaw_deg", 2);
  expect_error(
      "rhr_scene: 1\nstatic:\n  - { id: s, shape: box, size: [1, 1, 1], at: [0, 1e300, 0] }\n",
      "static[0].at[1]", 3);
  // The bounds themselves are accepted.
  EXPECT_NO_THROW(parse_scene(head + box + ", at: [10000, -10000, 0], rpy_deg: [360, 0, -360] }\n" +
                                  "  - { id: b, mass: 10000, shape: sphere, size: [0.001] }\n" +
                                  "  - { id: c, mass: 0.0001, shape: sphere, size: [10000] }\n",
                              "edge.yaml"));
}

std::string objects_scene(std::size_t n, const char* key = "objects") {
  std::string yaml = std::string("rhr_scene: 1\n") + key + ":\n";
  for (std::size_t i = 0; i < n; ++i) {
    yaml += "  - { id: o" + std::to_string(i) + (std::string(key) == "objects" ? ", mass: 1" : "") +
            ", shape: sphere, size: [0.01], at: [" + std::to_string(i) + ", 0, 0.01] }\n";
  }
  return yaml;
}

TEST(Scene, MoreObjectsThanTheLimitAreRefusedAtTheFirstOneTooMany) {
  EXPECT_EQ(parse_scene(objects_scene(kMaxSceneObjects), "full.yaml").objects.size(),
            kMaxSceneObjects);
  // Line 1 is the version, line 2 `objects:`, so entry i is on line i + 3.
  expect_error(objects_scene(kMaxSceneObjects + 1), "objects[1000]: more than 1000 objects",
               static_cast<int>(kMaxSceneObjects) + 3);
  expect_error(objects_scene(rhr::plugins::simbody::kMaxSceneStatics + 1, "static"),
               "static[1000]: more than 1000 static bodies", 1003);
  std::string parts =
      "rhr_scene: 1\nobjects:\n  - id: c\n    mass: 1\n    shape: composite\n"
      "    parts:\n";
  for (int i = 0; i < 65; ++i) parts += "      - { shape: sphere, size: [0.01] }\n";
  expect_error(parts, "objects[0].parts[64]: more than 64 parts", 71);
}

TEST(Scene, AFifoOrADeviceIsRefusedWithoutWaiting) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("rhr-scene-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto fifo = dir / "scene.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  try {
    load_scene(fifo);  // no writer: a plain open() would wait forever
    ADD_FAILURE() << "a FIFO was read as a scene";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find(fifo.string() + ": not a regular file (a FIFO)"),
              std::string::npos)
        << e.what();
  }
  try {
    load_scene("/dev/zero");
    ADD_FAILURE() << "/dev/zero was read as a scene";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/zero: not a regular file (a character device)"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
