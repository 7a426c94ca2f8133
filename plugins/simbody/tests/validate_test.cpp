// The plant's validate(): what configure() would refuse, found and named by parameter
// before anything is built for a run.
#include <gtest/gtest.h>

#include "rhr_test/temp_dir.hpp"
#include "sim_fixture.hpp"

namespace {

using Problems = std::vector<rhr::sdk::ValidationContext::Problem>;

Problems validate(rhr::sdk::Params params) {
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  const auto info = loader.describe("simbody", rhr::sdk::Kind::Plant);
  EXPECT_NE(info.validate, nullptr) << "the simbody plant declares validate()";
  if (!info.validate) return {};
  params.apply_defaults(info.parameters);
  rhr::sdk::ValidationContext v;
  v.component.role = "robot";
  v.component.name = "plant";
  v.component.base_dir = RHR_TEST_MODELS_DIR;
  info.validate(params, v);
  return v.problems();
}

std::string dump(const Problems& ps) {
  std::string out;
  for (const auto& p : ps) out += "  " + p.parameter + ": " + p.message + "\n";
  return out;
}

TEST(SimbodyValidate, TheShippedScenesPass) {
  for (const char* scene : {"scenes/lab.yaml", "scenes/moon.yaml", ""}) {
    rhr::sdk::Params p;
    p.set("scene", std::string(scene));
    const auto problems = validate(p);
    EXPECT_TRUE(problems.empty()) << scene << "\n" << dump(problems);
  }
}

TEST(SimbodyValidate, EachProblemIsNamedByItsParameter) {
  rhr_test::TempDir dir;
  const auto scene = dir.write("bad.yaml",
                               "rhr_scene: 1\nground:\n  craters:\n"
                               "    - { at: [0, 0], radius: 1e300, depth: 0.1 }\n");
  rhr::sdk::Params p;
  p.set("scene", scene.string());
  p.set("initial", std::vector<double>{0.1, 0.2});
  p.set("cameras", std::vector<std::string>{"r_camera", "third_eye"});
  const auto problems = validate(p);
  ASSERT_EQ(problems.size(), 3u) << dump(problems);
  EXPECT_EQ(problems[0].parameter, "scene");
  EXPECT_NE(problems[0].message.find(scene.string() +
                                     ":4:29: ground.craters[0].radius: 1e300 is out of range"),
            std::string::npos)
      << problems[0].message;
  EXPECT_EQ(problems[1].parameter, "initial");
  EXPECT_NE(problems[1].message.find("'initial' has 2 angles; the model has 28 joints"),
            std::string::npos)
      << problems[1].message;
  EXPECT_EQ(problems[2].parameter, "cameras");
  EXPECT_NE(problems[2].message.find("no link or frame 'third_eye' for the camera"),
            std::string::npos)
      << problems[2].message;
}

TEST(SimbodyValidate, AModelThatIsNoFileIsSaidSoNotMissing) {
  rhr::sdk::Params p;
  p.set("model", std::string("/dev/zero"));
  auto problems = validate(p);
  ASSERT_EQ(problems.size(), 1u) << dump(problems);
  EXPECT_EQ(problems[0].parameter, "model");
  EXPECT_EQ(problems[0].message, "/dev/zero: not a regular file (a character device)");
  p.set("model", std::string("hoap3/none.urdf"));
  problems = validate(p);
  ASSERT_EQ(problems.size(), 1u) << dump(problems);
  EXPECT_NE(problems[0].message.find("cannot find 'hoap3/none.urdf'"), std::string::npos)
      << problems[0].message;
  // A model the world cannot simulate: the world's own check, at `model`.
  rhr_test::TempDir dir;
  std::string urdf = rhr_sim_test::hoap3_urdf();
  const std::string joint = "type=\"revolute\"";
  urdf.replace(urdf.find(joint), joint.size(), "type=\"prismatic\"");
  p.set("model", dir.write("slider.urdf", urdf).string());
  problems = validate(p);
  ASSERT_EQ(problems.size(), 1u) << dump(problems);
  EXPECT_EQ(problems[0].parameter, "model");
  EXPECT_NE(problems[0].message.find("only revolute, continuous and fixed joints"),
            std::string::npos)
      << problems[0].message;
}

}  // namespace
