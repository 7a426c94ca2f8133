// How fast the Moon robot runs (issue 14 §3, issue 12 §5), each figure beside its peer in
// the same run:
// - the simbody plant alone, HOAP-3 standing on the Moon, integrated every step, beside the
//   same plant with the every-pair contact search (the broad phase's reference);
// - the same plant at rest (a quiescent plant: still, constant commands, see
//   plugins/simbody/README.md) beside it integrated every step;
// - `rhr run` of config/examples/walk.yaml (walk, turn, GOTO on the Moon), of the same with
//   colour_blobs perception at 10 Hz, and of a robot standing through a 1200 s wait for a
//   reply over a Mars link (600 s one way), each as a real-time factor from its run
//   report, beside the target of 10×; and that wait's wall time beside the same graph's
//   over a Moon link (1.3 s one way).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "bench_report.hpp"
#include "hoap3_world.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr_test/temp_dir.hpp"
#include "stepping.hpp"
#include "world.hpp"

namespace {

using rhr::plugins::simbody::World;

using rhr_sim_test::hoap3_options;
using rhr_sim_test::read_file;

// Real-time factor of the plant standing on the Moon for `sim_s`.
double standing_rtf(bool exhaustive, bool rest, double sim_s) {
  const std::string urdf = read_file(RHR_SOURCE_DIR "/models/hoap3/hoap3.urdf");
  const auto model = rhr::sdk::RobotModel::from_urdf_string(urdf);
  auto o = hoap3_options();
  o.exhaustive_contacts = exhaustive;
  if (!rest) o.rest_speed = 0;
  World w(urdf, "hoap3.urdf",
          rhr::plugins::simbody::load_scene(RHR_SOURCE_DIR "/models/scenes/moon.yaml"), o,
          rhr_sim_test::standing(model.joint_names()));
  const auto steps = std::lround(sim_s / 1e-3);
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < steps; ++i) w.step(1e-3);
  return sim_s / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double number_after(const std::string& text, const std::string& key) {
  const auto at = text.find(key);
  if (at == std::string::npos) return std::nan("");
  return std::atof(text.c_str() + at + key.size());
}

struct Run {
  double sim_s = 0, wall_s = 0;
  double rtf() const { return wall_s > 0 ? sim_s / wall_s : 0; }
};

// `rhr run GRAPH [--until S]`, read back from its report; a run that did not complete every
// command, or fell, says so on stderr.
Run rhr_run(const std::string& graph, const std::string& report, const std::string& until = "") {
  const std::string command = "'" RHR_BENCH_RHR "' run '" + graph + "' --report '" + report + "'" +
                              (until.empty() ? "" : " --until " + until) + " > /dev/null 2>&1";
  const int status = std::system(command.c_str());
  const std::string r = read_file(report);
  Run run{number_after(r, "\"sim_time_s\":"), number_after(r, "\"wall_time_s\":")};
  const bool fell =
      r.find("\"fell\": true") != std::string::npos || r.find("\"fell\":true") != std::string::npos;
  const bool failed = r.find("\"result\": \"KO") != std::string::npos ||
                      r.find("\"result\":\"KO") != std::string::npos;
  if (status != 0 || fell || failed || !(run.wall_s > 0)) {
    std::fprintf(stderr, "%s: status %d%s%s; report: %s\n", graph.c_str(), status,
                 fell ? ", fell" : "", failed ? ", a command failed" : "", r.c_str());
  }
  return run;
}

std::string robot(bool perception) {
  return std::string("  robot:\n    kind: robot\n    components:\n") +
         "      plant: { plugin: simbody, params: { scene: " RHR_SOURCE_DIR
         "/models/scenes/moon.yaml } }\n" +
         (perception ? "      perception: { plugin: colour_blobs }\n" : "") +
         "      locomotion: { plugin: lipm_walk, params: { map: " RHR_SOURCE_DIR
         "/models/scenes/moon-map.yaml } }\n    serves: { rcp: link }\n";
}

std::string graph(const std::string& name, const std::string& delay, bool perception,
                  const std::string& script) {
  return "rhr: 1\nname: " + name + "\nclock: { mode: simulated, step_s: 0.001 }\n" +
         "links:\n  link: { plugin: inproc" + (delay.empty() ? "" : ", delay: " + delay) +
         " }\nroles:\n" + robot(perception) +
         "  operator:\n    kind: operator\n    connects: { rcp: link }\n    components:\n"
         "      console:\n        plugin: scripted_operator\n        params:\n"
         "          reply_timeout_s: 3000\n          script:\n" +
         script;
}

}  // namespace

int main() {
  const bool ci = std::getenv("CI") && std::string(std::getenv("CI")) == "true";
  const double sim_s = ci ? 3 : 6;
  const double exhaustive = standing_rtf(true, false, sim_s);
  const double integrated = standing_rtf(false, false, sim_s);
  rhr::bench::emit("speed", "plant_standing_moon_real_time_factor", integrated, "x",
                   "every-pair contact search", exhaustive);
  const double resting = standing_rtf(false, true, 10 * sim_s);
  rhr::bench::emit("speed", "plant_resting_moon_real_time_factor", resting, "x",
                   "integrated every step", integrated);

  const rhr_test::TempDir dir;
  const auto path = [&](const std::string& name) { return (dir.path() / name).string(); };
  const Run walk = rhr_run(RHR_SOURCE_DIR "/config/examples/walk.yaml", path("walk.json"));
  rhr::bench::emit("speed", "walk_example_real_time_factor", walk.rtf(), "x", "target", 10);

  const std::string walk_script =
      "            - CONNECT operator\n            - CONTROL BEGIN\n"
      "            - MOVE WALKING FORWARD 10 STEPS\n            - MOVE TURNING LEFT 90 DEGREES\n"
      "            - MOVE TURNING RIGHT 90 DEGREES\n            - GOTO 0.9 0.0\n"
      "            - QUERY POSITION\n            - CONTROL END\n            - DISCONNECT\n";
  std::ofstream(path("seeing.yaml")) << graph("seeing", "", true, walk_script);
  const Run seeing = rhr_run(path("seeing.yaml"), path("seeing.json"));
  rhr::bench::emit("speed", "walk_with_perception_real_time_factor", seeing.rtf(), "x", "target",
                   10);
  rhr::bench::emit("speed", "walk_with_perception_vs_without", seeing.rtf(), "x",
                   "the walk example without perception", walk.rtf());

  const std::string wait_script = "            - CONNECT operator\n            - DISCONNECT\n";
  std::ofstream(path("mars.yaml")) << graph("mars", "{ one_way_s: 600 }", true, wait_script);
  std::ofstream(path("moon.yaml")) << graph("moon", "{ one_way_s: 1.3 }", true, wait_script);
  const Run mars = rhr_run(path("mars.yaml"), path("mars.json"), "1200");
  const Run moon = rhr_run(path("moon.yaml"), path("moon.json"));
  rhr::bench::emit("speed", "mars_wait_1200s_real_time_factor", mars.rtf(), "x", "target", 10);
  rhr::bench::emit("speed", "mars_wait_1200s_wall_time", mars.wall_s, "s",
                   "the same graph over a Moon link (1.3 s one way)", moon.wall_s);
  return 0;
}
