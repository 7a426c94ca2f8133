// The delay stage on a whole graph (seed §3.3.1): a Mars delay on the simulated clock
// costs seconds of wall time, arrival times follow the model to the millisecond, and the
// delay of a link can be changed while the graph runs.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rhr/core/graph/graph.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/runtime/runtime.hpp"
#include "rhr_test/temp_dir.hpp"

namespace {

struct Entry {
  double t;
  std::string dir;
  std::string line;
};

std::vector<Entry> read_transcript(const std::filesystem::path& file) {
  std::vector<Entry> out;
  std::ifstream in(file);
  std::string l;
  while (std::getline(in, l)) {
    std::istringstream is(l);
    Entry e;
    is >> e.t >> e.dir;
    std::getline(is >> std::ws, e.line);
    out.push_back(e);
  }
  return out;
}

const Entry* find(const std::vector<Entry>& t, const std::string& dir, const std::string& line) {
  for (const auto& e : t) {
    if (e.dir == dir && e.line == line) return &e;
  }
  return nullptr;
}

std::string graph_text(const rhr_test::TempDir& dir_, double one_way_s,
                       const std::string& transcript, const std::string& extra_script = "") {
  return "rhr: 1\nname: mars\nclock: { mode: simulated, step_s: 0.01 }\n"
         "links:\n  earth_mars: { plugin: inproc, delay: { one_way_s: " +
         std::to_string(one_way_s) +
         " } }\n"
         "roles:\n"
         "  robot:\n    kind: robot\n    components:\n      plant: { plugin: kinematic }\n"
         "    serves: { rcp: earth_mars }\n"
         "  operator:\n    kind: operator\n    connects: { rcp: earth_mars }\n"
         "    components:\n      console:\n        plugin: scripted_operator\n        params:\n"
         "          reply_timeout_s: 100000\n          transcript: " +
         (dir_.path() / transcript).string() +
         "\n          script: [CONNECT operator, QUERY POSITION" + extra_script + "]\n";
}

class RuntimeDelay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    rhr::core::SearchPath p;
    p.add(RHR_TEST_PLUGIN_DIR, "test");
    loader_ = std::make_unique<rhr::core::PluginLoader>(rhr::core::PluginCatalog::discover(p));
  }
  static void TearDownTestSuite() { loader_.reset(); }

  rhr::core::Graph graph(const std::string& text) {
    const auto file = dir_.path() / "mars.yaml";
    std::ofstream(file) << text;
    rhr::core::Graph g = rhr::core::parse_graph(file);
    rhr::core::check_components(g, *loader_);
    return g;
  }

  static std::unique_ptr<rhr::core::PluginLoader> loader_;
  rhr_test::TempDir dir_{"rhr_delay"};
};

std::unique_ptr<rhr::core::PluginLoader> RuntimeDelay::loader_;

TEST_F(RuntimeDelay, MarsDelayTakesSecondsOfWallTime) {
  const double one_way = 20 * 60;  // 20 minutes, Earth to Mars near conjunction
  rhr::core::Graph g = graph(graph_text(dir_, one_way, "mars.txt"));
  const auto wall0 = std::chrono::steady_clock::now();
  {
    rhr::core::Runtime rt(g, *loader_, {});
    rt.start();
    const auto summary = rt.run();
    rt.stop();
    EXPECT_GT(summary.sim_time_s, 4 * one_way - 1);
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  EXPECT_LT(wall, 30.0) << "80 minutes of simulated Mars link";

  const auto t = read_transcript(dir_.path() / "mars.txt");
  const Entry* connect = find(t, ">", "CONNECT operator");
  const Entry* connected = find(t, "<", "OK COMMAND 1 COMPLETED");
  const Entry* query = find(t, ">", "QUERY POSITION");
  const Entry* position = find(t, "<", "POSITION 0.000 0.000 1.00");
  const Entry* done = find(t, "<", "OK COMMAND 2 COMPLETED");
  ASSERT_TRUE(connect && connected && query && position && done);
  // One round trip is two one-way delays; the robot answers on the tick a line arrives.
  EXPECT_NEAR(connected->t - connect->t, 2 * one_way, 0.001);
  EXPECT_NEAR(position->t - query->t, 2 * one_way, 0.001);
  EXPECT_NEAR(done->t, position->t, 0.001) << "data and its reply travel together";
  EXPECT_NEAR(query->t, connected->t, 0.011) << "the script goes on at the next tick";
}

TEST_F(RuntimeDelay, MoonDelayChangedWhileRunning) {
  // The Moon's 1.3 s one way; at t = 1.5 s, with the reply to CONNECT in flight, 0.2 s.
  rhr::core::Graph g = graph(graph_text(dir_, 1.3, "moon.txt"));
  rhr::core::Runtime rt(g, *loader_, {});
  rt.start();
  EXPECT_THROW(rt.set_link_delay("nowhere", {}), rhr::core::RuntimeError);
  EXPECT_THROW(rt.set_link_delay("earth_mars", {-1, 0, 0}), rhr::core::RuntimeError);
  rt.run_until(1.5);
  rt.set_link_delay("earth_mars", {0.2, 0, 0});
  rt.run();
  rt.stop();
  const auto t = read_transcript(dir_.path() / "moon.txt");
  const Entry* connect = find(t, ">", "CONNECT operator");
  const Entry* connected = find(t, "<", "OK COMMAND 1 COMPLETED");
  const Entry* query = find(t, ">", "QUERY POSITION");
  const Entry* done = find(t, "<", "OK COMMAND 2 COMPLETED");
  ASSERT_TRUE(connect && connected && query && done);
  EXPECT_NEAR(connected->t - connect->t, 2.6, 0.001) << "in flight: the old delay";
  EXPECT_NEAR(done->t - query->t, 0.4, 0.001) << "sent after the change: the new delay";
}

TEST_F(RuntimeDelay, ABadUsersFileStopsTheStartNamingIt) {
  std::string text = graph_text(dir_, 0, "unused.txt");
  const std::string serves = "serves: { rcp: earth_mars }";
  text.replace(text.find(serves), serves.size(),
               "serves: { rcp: earth_mars, users: missing-users.yaml }");
  rhr::core::Graph g = graph(text);
  EXPECT_EQ(g.roles.at(0).users_file, "missing-users.yaml");
  rhr::core::Runtime rt(g, *loader_, {});
  try {
    rt.start();
    ADD_FAILURE() << "started without its users file";
  } catch (const rhr::core::RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("roles.robot.serves.users: "), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("missing-users.yaml"), std::string::npos) << e.what();
  }
  rt.stop();
}

}  // namespace
