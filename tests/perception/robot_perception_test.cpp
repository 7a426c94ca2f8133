// The robot role's perception (issue 11 §3), whole: a graph of a simbody robot on the Moon
// with colour_blobs and a sqlite store holding the scene's objects. The role looks at its
// own plant's head cameras at its perception's rate, keeps a world model, and an operator's
// QUERY SENSOR [objects] lists the antenna where it is; GOTO and GRAB OBJECT are refused
// for want of a motion component, not of perception. Every plugin is loaded from the build.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rhr/core/graph/graph.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/runtime/runtime.hpp"
#include "rhr/sdk/scene_objects.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr_test/temp_dir.hpp"

namespace {

const std::string kSource = RHR_SOURCE_DIR;

rhr::core::PluginLoader make_loader() {
  rhr::core::SearchPath path;
  path.add(RHR_PLUGIN_DIR, "test");
  return rhr::core::PluginLoader(rhr::core::PluginCatalog::discover(path));
}

// Puts the scene's dynamic objects into a new sqlite store file, as `rhr store import` would.
void fill_store(const rhr::core::PluginLoader& loader, const std::string& file,
                const std::vector<std::string>& ids) {
  auto handle = loader.create("sqlite", rhr::sdk::Kind::Store);
  auto* store = handle.as<rhr::sdk::Store>();
  rhr::sdk::ComponentContext ctx;
  ctx.role = "test";
  ctx.name = "store";
  rhr::sdk::Params p;
  p.set("path", file);
  p.apply_defaults(handle.info().parameters);
  store->configure(ctx, p);
  store->start();
  for (const auto& o : rhr::sdk::read_scene_objects(kSource + "/models/scenes/moon.yaml")) {
    for (const auto& id : ids) {
      if (o.dynamic && o.record.id == id) store->put_object(o.record);
    }
  }
  store->stop();
}

std::vector<std::string> lines_of(const std::string& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(RobotPerception, TheRobotRoleSeesTheAntennaAndAnswersQuerySensorObjects) {
  const auto loader = make_loader();
  rhr_test::TempDir dir("rhr_robot_perception");
  const std::string store = (dir.path() / "moon.sqlite").string();
  fill_store(loader, store, {"antenna", "cup"});
  const std::string transcript = (dir.path() / "session.txt").string();
  const std::string graph_text =
      "rhr: 1\nname: moon_perception\nclock: { mode: simulated, step_s: 0.002 }\n"
      "store: { plugin: sqlite, params: { path: " +
      store +
      " } }\n"
      "links:\n  earth_moon: { plugin: inproc }\n"
      "roles:\n"
      "  robot:\n    kind: robot\n    components:\n"
      "      plant: { plugin: simbody, params: { scene: " +
      kSource +
      "/models/scenes/moon.yaml } }\n"
      "      perception: { plugin: colour_blobs, rate_hz: 5 }\n"
      "    serves: { rcp: earth_moon }\n"
      "  operator:\n    kind: operator\n    connects: { rcp: earth_moon }\n"
      "    components:\n      console:\n        plugin: scripted_operator\n        params:\n"
      "          transcript: " +
      transcript +
      "\n"
      "          script: ['CONNECT operator', 'QUERY SENSOR [objects]', 'CONTROL BEGIN',\n"
      "                   'GOTO OBJECT(antenna)', 'GRAB OBJECT(antenna)', 'QUERY SENSOR "
      "[sonar]']\n";
  const auto file = dir.path() / "moon_perception.yaml";
  std::ofstream(file) << graph_text;
  rhr::core::Graph g = rhr::core::parse_graph(file);
  rhr::core::check_components(g, loader);
  {
    rhr::core::Runtime rt(g, loader, {});
    rt.start();
    rt.run();
    rt.stop();
  }
  const auto t = lines_of(transcript);
  std::string all;
  for (const auto& l : t) all += l + "\n";
  // "<time> < SENSOR objects antenna x y z age confidence"
  const std::string* antenna = nullptr;
  for (const auto& l : t) {
    if (l.find("< SENSOR objects antenna ") != std::string::npos) antenna = &l;
  }
  ASSERT_NE(antenna, nullptr) << all;
  std::istringstream is(antenna->substr(antenna->find("antenna") + 7));
  double x = 0, y = 0, z = 0, age = -1, confidence = -1;
  is >> x >> y >> z >> age >> confidence;
  ASSERT_FALSE(is.fail()) << *antenna;
  // The antenna's centre stands at (1.6, -0.25) on its rock; the base starts at the origin.
  EXPECT_NEAR(x, 1.6, 0.08) << *antenna;
  EXPECT_NEAR(y, -0.25, 0.05) << *antenna;
  EXPECT_GE(age, 0);
  EXPECT_LE(age, 0.2 + 1e-9) << "perception runs at 5 Hz: never older than one period";
  EXPECT_GT(confidence, 0.5);
  EXPECT_EQ(all.find("SENSOR objects cup"), std::string::npos)
      << "the cup, 7 m away on its rock, is too small to be seen from the start: " << all;
  EXPECT_NE(all.find("502 GOTO needs a locomotion component"), std::string::npos) << all;
  EXPECT_NE(all.find("502 GRAB needs a manipulation component"), std::string::npos) << all;
  EXPECT_EQ(all.find("perception component"), std::string::npos) << all;
  EXPECT_NE(all.find("unknown sensor label 'sonar' (encoders, contacts, grips, imu, objects)"),
            std::string::npos)
      << all;
}

}  // namespace
