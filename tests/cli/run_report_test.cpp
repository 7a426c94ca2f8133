// `rhr run --report FILE` as a user runs it: the JSON report of a run, from real runs of
// the kinematic and the Simbody plant.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The number after `"key": ` in `json`, searched from `from`; NaN when absent.
double number(const std::string& json, const std::string& key, std::size_t from = 0) {
  const std::size_t at = json.find("\"" + key + "\": ", from);
  if (at == std::string::npos) return std::nan("");
  return std::strtod(json.c_str() + at + key.size() + 4, nullptr);
}

class RunReport : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rhr_run_report_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  int rhr(const std::string& args, std::string* err = nullptr) {
    const std::string cmd = "cd '" + dir_.string() + "' && timeout 120 '" RHR_BINARY "' " + args +
                            " >'" + (dir_ / "stdout").string() + "' 2>'" +
                            (dir_ / "stderr").string() + "'";
    const int status = std::system(cmd.c_str());
    if (err) *err = slurp(dir_ / "stderr");
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  fs::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return dir_ / name;
  }
  // A robot on the Simbody plant with nothing to do but stand, in `gravity`.
  fs::path standing_graph(const std::string& gravity) {
    return write("stand.yaml",
                 "rhr: 1\nname: stand\nclock: { mode: simulated, step_s: 0.001 }\n"
                 "roles:\n  robot:\n    kind: robot\n    components:\n"
                 "      plant: { plugin: simbody, params: { gravity: " +
                     gravity + " } }\n");
  }

  fs::path dir_;
};

TEST_F(RunReport, EveryCommandWithItsOutcome) {
  ASSERT_EQ(rhr("run " RHR_SOURCE_DIR "/config/examples/hello.yaml --report report.json"), 0);
  const std::string j = slurp(dir_ / "report.json");
  // 0.32 s: MOVE HEAD UP 10 DEGREES turns the head's tilt joint at its speed (it once hit
  // the lower limit of the waist, which pitches about the same axis, at once).
  EXPECT_NE(j.find("{\"graph\": \"hello\", \"sim_time_s\": 0.32,"), std::string::npos) << j;
  EXPECT_GT(number(j, "wall_time_s"), 0);
  // Nine lines, ids counted from 1, in the order sent; each has its final answer.
  const std::regex command(
      R"re(\{"role": "operator", "id": (\d+), "line": "([^"]*)", "result": "([^"]*)", "sent_s": ([0-9.]+), "done_s": ([0-9.]+)\})re");
  std::vector<std::smatch> found;
  for (auto it = std::sregex_iterator(j.begin(), j.end(), command); it != std::sregex_iterator();
       ++it)
    found.push_back(*it);
  ASSERT_EQ(found.size(), 9u) << j;
  double last_sent = 0;
  for (std::size_t i = 0; i < found.size(); ++i) {
    EXPECT_EQ(std::stoul(found[i][1]), i + 1);
    const double sent = std::stod(found[i][4]), done = std::stod(found[i][5]);
    EXPECT_GE(sent, last_sent);
    EXPECT_GT(done, sent) << "an answer comes back a tick later at the soonest";
    last_sent = sent;
  }
  EXPECT_EQ(found[0][2], "CONNECT operator");
  EXPECT_EQ(found[2][2], "MOVE HEAD LEFT 30 DEGREES");
  EXPECT_EQ(found[2][3], "COMPLETED") << "QUEUED and STARTED are not final";
  EXPECT_EQ(found[6][2], "MOVE WALKING FORWARD 3 STEPS");
  EXPECT_EQ(found[6][3],
            "KO 502 MOVE WALKING needs a locomotion component, which this graph does not have");
  EXPECT_FALSE(fs::exists(dir_ / "report.json.tmp"));
}

TEST_F(RunReport, AStandingRobotHasNotFallen) {
  standing_graph("[0, 0, -9.81]");
  ASSERT_EQ(rhr("run stand.yaml --until 1 --report report.json"), 0);
  const std::string j = slurp(dir_ / "report.json");
  const std::size_t robot = j.find("\"robot\": {\"base_ground_truth\"");
  ASSERT_NE(robot, std::string::npos) << j;
  EXPECT_NE(j.find("\"fell\": false, \"fell_at_s\": null", robot), std::string::npos) << j;
  const double standing = number(j, "standing_height_m", robot);
  EXPECT_GT(standing, 0.15) << "the HOAP-3's base stands some 0.2 m up";
  EXPECT_LT(standing, 0.40);
  EXPECT_GT(number(j, "min_base_height_m", robot), 0.9 * standing);
  EXPECT_NEAR(number(j, "z", robot), standing, 0.05 * standing);
  EXPECT_LT(number(j, "max_tilt_deg", robot), 10);
  EXPECT_LT(number(j, "distance_walked_m", robot), 0.05) << "standing still";
  EXPECT_NEAR(number(j, "samples", robot), 201, 2) << "200 samples a second, and the first";
  EXPECT_NE(j.find("\"commands\": []"), std::string::npos) << "no operator, no commands";
}

TEST_F(RunReport, ARobotPushedOverByASidewaysPullHasFallen) {
  standing_graph("[0, 8, -9.81]");
  ASSERT_EQ(rhr("run stand.yaml --until 2 --report report.json"), 0);
  const std::string j = slurp(dir_ / "report.json");
  EXPECT_NE(j.find("\"fell\": true"), std::string::npos) << j;
  const double at = number(j, "fell_at_s");
  EXPECT_GT(at, 0);
  EXPECT_LT(at, 2);
  EXPECT_GT(number(j, "max_tilt_deg"), 45);
}

TEST_F(RunReport, AReportThatCannotBeWrittenIsRefusedBeforeTheRun) {
  std::string err;
  EXPECT_EQ(
      rhr("run " RHR_SOURCE_DIR "/config/examples/hello.yaml --report no/such/dir/r.json", &err),
      2);
  EXPECT_NE(err.find("cannot write the --report file 'no/such/dir/r.json'"), std::string::npos)
      << err;
  EXPECT_FALSE(fs::exists(dir_ / "hello-transcript.txt")) << "nothing ran";
}

}  // namespace

namespace {

// config/examples/walk.yaml: the HOAP-3 on the Moon walks 10 steps, turns left and back, and
// goes to a point, every command COMPLETED, never falling (issue 12).
TEST_F(RunReport, TheWalkExampleWalksOnTheMoonWithoutFalling) {
  ASSERT_EQ(rhr("run " RHR_SOURCE_DIR "/config/examples/walk.yaml --report report.json"), 0);
  const std::string j = slurp(dir_ / "report.json");
  EXPECT_NE(j.find("\"fell\": false"), std::string::npos) << j;
  EXPECT_LT(number(j, "max_tilt_deg"), 10) << j;
  EXPECT_GT(number(j, "min_base_height_m"), 0.9 * number(j, "standing_height_m")) << j;
  // 0.5 m forward, two turns in place, then 0.4 m more to x = 0.9: at least a metre of path.
  EXPECT_GT(number(j, "distance_walked_m"), 1.0) << j;
  EXPECT_NEAR(number(j, "x"), 0.85, 0.1) << "the base ends near the GOTO target" << j;
  EXPECT_NEAR(number(j, "y"), 0, 0.05) << j;
  for (const char* line : {"MOVE WALKING FORWARD 10 STEPS", "MOVE TURNING LEFT 90 DEGREES",
                           "MOVE TURNING RIGHT 90 DEGREES", "GOTO 0.9 0.0"}) {
    EXPECT_NE(j.find(std::string("\"line\": \"") + line + "\", \"result\": \"COMPLETED\""),
              std::string::npos)
        << line << " did not complete: " << j;
  }
}

}  // namespace

namespace {

// Every line on the link, with the Moon's delay on both directions, in the JSON report and
// drawn as a sequence diagram in the page; passwords and markup never reach either.
TEST_F(RunReport, EveryLineOnTheLinkWithItsDelayAndAPageThatShowsThem) {
  write("moon.yaml",
        "rhr: 1\nname: moon-link\nclock: { mode: simulated, step_s: 0.001 }\n"
        "links:\n  earth_moon: { plugin: inproc, delay: { one_way_s: 1.3 } }\n"
        "roles:\n  robot:\n    kind: robot\n    components:\n      plant: { plugin: kinematic }\n"
        "    serves: { rcp: earth_moon, users: " RHR_SOURCE_DIR
        "/config/examples/users.yaml }\n"
        "  ground:\n    kind: operator\n    connects: { rcp: earth_moon }\n    components:\n"
        "      console:\n        plugin: scripted_operator\n        params:\n          script:\n"
        "            - CONNECT operator demo moonwalk\n            - CONTROL BEGIN\n"
        "            - MOVE HEAD LEFT 10 DEGREES\n            - \"DIRECT <img src=x>\"\n"
        "            - CONTROL END\n            - DISCONNECT\n");
  ASSERT_EQ(rhr("run moon.yaml --report r.json --report-html r.html"), 0) << slurp(dir_ / "stderr");
  const std::string j = slurp(dir_ / "r.json");
  const std::regex message(
      R"re(\{"link": "earth_moon", "from": "(\w+)", "to": "(\w+)", "sent_s": ([0-9.e+-]+), "arrived_s": ([0-9.e+-]+), "line": "([^"]*)"\})re");
  int up = 0, down = 0;
  double last_sent = -1;
  for (auto it = std::sregex_iterator(j.begin(), j.end(), message); it != std::sregex_iterator();
       ++it) {
    const std::smatch& m = *it;
    const double sent = std::stod(m[3]), arrived = std::stod(m[4]);
    EXPECT_NEAR(arrived - sent, 1.3, 1e-6) << m[0];
    EXPECT_GE(sent, last_sent) << "messages are in the order they were sent";
    last_sent = sent;
    if (m[1] == "ground") {
      EXPECT_EQ(m[2], "robot");
      ++up;
    } else {
      EXPECT_EQ(m[1], "robot");
      EXPECT_EQ(m[2], "ground");
      ++down;
    }
  }
  EXPECT_EQ(up, 6) << j;
  EXPECT_GE(down, 6) << "every command is answered" << j;
  EXPECT_NE(j.find("\"line\": \"CONNECT operator demo ***\""), std::string::npos) << j;
  EXPECT_EQ(j.find("moonwalk"), std::string::npos) << "a password reached the report";
  // The operator waits for each reply: six round trips of 2.6 s at least.
  EXPECT_GT(number(j, "sim_time_s"), 6 * 2.6);
  EXPECT_NE(j.find("\"messages_dropped\": 0"), std::string::npos);

  const std::string h = slurp(dir_ / "r.html");
  EXPECT_EQ(h.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(h.find("aria-label=\"Sequence of messages between the roles\""), std::string::npos);
  EXPECT_NE(h.find(">ground</text>"), std::string::npos) << "a lane per role";
  EXPECT_NE(h.find(">robot</text>"), std::string::npos);
  EXPECT_NE(h.find("DIRECT &lt;img src=x&gt;"), std::string::npos) << "lines are shown as text";
  EXPECT_EQ(h.find("<img"), std::string::npos) << "markup from a run reached the page";
  EXPECT_EQ(h.find("moonwalk"), std::string::npos);
  EXPECT_NE(h.find("aria-label=\"Path of robot\""), std::string::npos);
  // Each arrow drops by the rows of what happens during its delay: none is level.
  const std::regex arrow(
      R"re(<line x1="[0-9.]+" y1="([0-9.]+)" x2="[0-9.]+" y2="([0-9.]+)" stroke="#[0-9a-f]+" stroke-width="1.4")re");
  int arrows = 0;
  for (auto it = std::sregex_iterator(h.begin(), h.end(), arrow); it != std::sregex_iterator();
       ++it) {
    EXPECT_GT(std::stod((*it)[2]), std::stod((*it)[1])) << (*it)[0];
    ++arrows;
  }
  EXPECT_EQ(arrows, up + down);
}

// The path of a robot that walks: points a tenth of a second apart, ending where it stands.
TEST_F(RunReport, TheWalkersPathIsSampledEveryTenthOfASecond) {
  standing_graph("[0, 0, -9.81]");
  ASSERT_EQ(rhr("run stand.yaml --until 2 --report r.json"), 0);
  const std::string j = slurp(dir_ / "r.json");
  const std::size_t at = j.find("\"path\": [");
  ASSERT_NE(at, std::string::npos) << j;
  const std::string path = j.substr(at, j.find("]]", at) + 1 - at);
  const std::regex point(R"re(\[([0-9.e+-]+), ([0-9.e+-]+), ([0-9.e+-]+), ([0-9.e+-]+)\])re");
  std::vector<double> t;
  for (auto it = std::sregex_iterator(path.begin(), path.end(), point);
       it != std::sregex_iterator(); ++it)
    t.push_back(std::stod((*it)[1]));
  ASSERT_GE(t.size(), 20u) << path;
  EXPECT_LE(t.size(), 22u) << path;
  EXPECT_EQ(t.front(), 0);
  EXPECT_NEAR(t.back(), 2.0, 0.006);
  for (std::size_t i = 1; i + 1 < t.size(); ++i) EXPECT_NEAR(t[i] - t[i - 1], 0.1, 0.006);
}

}  // namespace

namespace {

// hello.yaml's script with a `report:` section: parts of a mission judged from the commands
// (issue 14 §3), and a keep-out map drawn under the path.
const char* const kSubtaskGraph = R"(rhr: 1
name: parts
clock: { mode: simulated, step_s: 0.001 }
links:
  earth_robot: { plugin: inproc }
report:
  map: map.yaml
  subtasks:
    - { name: look around, from: MOVE HEAD LEFT, to: QUERY SENSOR }
    - { name: walk, from: MOVE WALKING }
    - { name: walk allowed to fail, from: QUERY POSITION, to: CONTROL END, allow: [502] }
    - { name: go somewhere, from: GOTO }
roles:
  robot:
    kind: robot
    components:
      plant: { plugin: kinematic }
    serves: { rcp: earth_robot }
  operator:
    kind: operator
    connects: { rcp: earth_robot }
    components:
      console:
        plugin: scripted_operator
        params:
          script:
            - CONNECT operator
            - CONTROL BEGIN
            - MOVE HEAD LEFT 30 DEGREES
            - MOVE HEAD UP 10 DEGREES
            - QUERY POSITION
            - QUERY SENSOR [encoders]
            - MOVE WALKING FORWARD 3 STEPS
            - CONTROL END
            - DISCONNECT
)";

TEST_F(RunReport, SubtasksAreJudgedFromTheCommandsAndDrawnWithTheMap) {
  write("parts.yaml", kSubtaskGraph);
  write("map.yaml",
        "rhr_keepout_map: 1\nframe: odometry\ncircles:\n"
        "  - { name: first crater, at: [1.5, 0.4], radius: 0.3 }\n");
  ASSERT_EQ(rhr("run parts.yaml --report r.json --report-html r.html"), 0)
      << slurp(dir_ / "stderr");
  const std::string j = slurp(dir_ / "r.json");
  const std::regex subtask(
      R"re(\{"name": "([^"]+)", "ok": (true|false), "start_s": ([0-9.e+-]+|null), "end_s": ([0-9.e+-]+|null), "commands": (\d+)(, "why": "([^"]*)")?\})re");
  std::vector<std::smatch> found;
  for (auto it = std::sregex_iterator(j.begin(), j.end(), subtask); it != std::sregex_iterator();
       ++it)
    found.push_back(*it);
  ASSERT_EQ(found.size(), 4u) << j;
  EXPECT_EQ(found[0][1], "look around");
  EXPECT_EQ(found[0][2], "true") << found[0][0];
  EXPECT_EQ(found[0][5], "4") << "MOVE HEAD twice, QUERY POSITION, QUERY SENSOR";
  EXPECT_LT(std::stod(found[0][3]), std::stod(found[0][4]));
  // MOVE WALKING on a plant without a walker ends KO 502.
  EXPECT_EQ(found[1][2], "false");
  EXPECT_NE(found[1][7].str().find("'MOVE WALKING FORWARD 3 STEPS': KO 502"), std::string::npos)
      << found[1][0];
  EXPECT_EQ(found[2][2], "true") << "502 is allowed inside: " << found[2][0];
  EXPECT_EQ(found[2][5], "4");
  EXPECT_EQ(found[3][2], "false");
  EXPECT_EQ(found[3][3], "null");
  EXPECT_EQ(found[3][7], "no command began with 'GOTO'");
  // The kinematic plant has no scene objects.
  EXPECT_NE(j.find("\"objects_end\": {}"), std::string::npos) << j;

  const std::string h = slurp(dir_ / "r.html");
  EXPECT_NE(h.find("<h2>Subtasks</h2>"), std::string::npos);
  EXPECT_NE(h.find("aria-label=\"Subtasks over time\""), std::string::npos);
  EXPECT_NE(h.find("<title>keep out: first crater</title>"), std::string::npos) << h;
}

TEST_F(RunReport, ABadMapOrSubtaskIsRefusedBeforeTheRunNamingWhere) {
  std::string graph = kSubtaskGraph;
  write("parts.yaml", graph);
  write("map.yaml", "rhr_keepout_map: 1\ncircles:\n  - { name: hole, at: [1.5], radius: 0.3 }\n");
  std::string err;
  EXPECT_EQ(rhr("run parts.yaml --report r.json", &err), 1);
  EXPECT_NE(err.find("report.map: "), std::string::npos) << err;
  EXPECT_NE(err.find("map.yaml:3: a circle needs at: [x, y] and radius"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir_ / "r.json"));

  graph.replace(graph.find("to: QUERY SENSOR"), 16, "until: QUERY SENSOR");
  write("parts.yaml", graph);
  EXPECT_NE(rhr("run parts.yaml --report r.json", &err), 0);
  EXPECT_NE(err.find("report.subtasks[0].until"), std::string::npos) << err;
  EXPECT_NE(err.find("unknown key 'until'"), std::string::npos) << err;
}

}  // namespace

namespace {

// A robot on the Moon that sees and has a learner and a store with a skill: the page shows
// what its camera saw and the skill as its learner runs it.
TEST_F(RunReport, APageShowsTheCameraWhenAnObjectIsFirstSeenAndTheStoresSkills) {
  ASSERT_EQ(
      rhr("store import --url sqlite:s.db --in " RHR_SOURCE_DIR "/config/examples/moon-store.yaml"),
      0)
      << slurp(dir_ / "stderr");
  write("look.yaml",
        "rhr: 1\nname: look\nclock: { mode: simulated, step_s: 0.001 }\n"
        "store: { plugin: sqlite, params: { path: s.db } }\n"
        "links:\n  earth_moon: { plugin: inproc }\n"
        "roles:\n  robot:\n    kind: robot\n    components:\n"
        "      plant: { plugin: simbody, params: { scene: " RHR_SOURCE_DIR
        "/models/scenes/moon.yaml } }\n"
        "      perception: { plugin: colour_blobs }\n      learner: { plugin: seds_gmm }\n"
        "    serves: { rcp: earth_moon }\n"
        "  operator:\n    kind: operator\n    connects: { rcp: earth_moon }\n    components:\n"
        "      console:\n        plugin: scripted_operator\n        params:\n          script:\n"
        "            - CONNECT operator\n            - \"@sleep 1\"\n            - DISCONNECT\n");
  ASSERT_EQ(rhr("run look.yaml --report r.json --report-html r.html"), 0) << slurp(dir_ / "stderr");
  const std::string j = slurp(dir_ / "r.json");
  // moon.yaml's antenna stands in front of the robot: the first capture shows it.
  EXPECT_NE(
      j.find("\"snapshots\": [{\"robot\": \"robot\", \"t_s\": 0, \"objects\": [\"antenna\"]}"),
      std::string::npos)
      << j;
  EXPECT_NE(j.find("\"antenna\": [1.6, -0.25, "), std::string::npos) << "objects_end";
  const std::string h = slurp(dir_ / "r.html");
  EXPECT_NE(h.find("<img alt=\"robot camera at 0.0 s\" width=\"320\""), std::string::npos) << h;
  EXPECT_NE(h.find("src=\"data:image/jpeg;base64,/9j/"), std::string::npos) << "a JPEG";
  EXPECT_NE(h.find("<h2>Skill reach v1 of antenna</h2>"), std::string::npos);
  EXPECT_NE(h.find("aria-label=\"Skill model and policy\""), std::string::npos);
  // Six ellipses (the skill's six Gaussians) in its one x-y panel.
  std::size_t ellipses = 0;
  for (std::size_t at = h.find("<ellipse"); at != std::string::npos;
       at = h.find("<ellipse", at + 1))
    ++ellipses;
  EXPECT_EQ(ellipses, 6u);
}

}  // namespace
