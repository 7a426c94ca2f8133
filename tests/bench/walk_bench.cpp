// lipm_walk on the simbody plant (issue 12 §5), both loaded through the runtime's loader:
// - walking speed on flat ground, Earth (lab.yaml's floor, the robot 2 m behind the teaching
//   table) and Moon, at the seed's gait (5 cm steps, 0.7 s single + 0.1 s double support)
//   and at the fastest gait the tests walk (10 cm steps in 0.8 s), from
//   ground truth between the first lift-off and the last landing, beside the plan's own;
// - the walker's cost per 1 kHz tick beside the plant's own step in the same run;
// - the real-time factor of a whole GOTO across the Moon's corridor, around its three
//   craters, through `rhr run` (plant + walker + command server + scripted operator), read
//   from its run report, beside the target of 10×;
// - the largest push survived: a force on the torso for 0.1 s in mid single support,
//   sideways (towards the swing foot) and forward, as an impulse in N·s.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "bench_report.hpp"
#include "walk_harness.hpp"

namespace {

using namespace walk_harness;

struct Outcome {
  double speed_mps = 0;   // ground-truth distance over the time between lift-off and last landing
  double walker_us = 0;   // per update
  double plant_us = 0;    // per 1 ms step
  double fell_at_s = -1;  // -1: never fell
};

Outcome walk(const std::string& scene, double step_m, double single_s, double double_s) {
  Walk w(scene, {{"single_support_s", single_s}, {"double_support_s", double_s}});
  auto& plant = w.plant();
  auto& walker = w.walker();
  walker.request(walk_harness::walk(20, step_m));
  const double standing = plant.ground_truth().base.translation().z();
  Outcome o;
  double walker_s = 0, plant_s = 0;
  long ticks = 0;
  double lift_s = -1, land_s = -1, distance = 0;
  Eigen::Vector3d at_lift = Eigen::Vector3d::Zero();
  bool was_swinging = false;
  for (double t = 0; t < 60 && walker.status() == rhr::sdk::MotionStatus::Running; t += 1e-3) {
    const auto a = std::chrono::steady_clock::now();
    plant.command(walker.update(plant.joint_state(), plant.sensors(), 1e-3, plant.joint_names()));
    const auto b = std::chrono::steady_clock::now();
    plant.step(1e-3);
    const auto c = std::chrono::steady_clock::now();
    walker_s += std::chrono::duration<double>(b - a).count();
    plant_s += std::chrono::duration<double>(c - b).count();
    ++ticks;
    const Eigen::Isometry3d base = plant.ground_truth().base;
    const rhr::sdk::GaitPhase phase = walker.state().phase;
    const bool swinging =
        phase == rhr::sdk::GaitPhase::LeftSupport || phase == rhr::sdk::GaitPhase::RightSupport;
    const Eigen::Vector3d feet = w.feet_middle();
    if (swinging && lift_s < 0) {
      lift_s = t;
      at_lift = feet;
    }
    if (was_swinging && !swinging) {  // a landing
      land_s = t;
      distance = (feet - at_lift).head<2>().norm();
    }
    was_swinging = swinging;
    if (base.translation().z() < 0.6 * standing || base.linear()(2, 2) < std::cos(kPi / 4)) {
      o.fell_at_s = t;
      break;
    }
  }
  if (land_s > lift_s && lift_s >= 0) o.speed_mps = distance / (land_s - lift_s);
  o.walker_us = 1e6 * walker_s / static_cast<double>(ticks);
  o.plant_us = 1e6 * plant_s / static_cast<double>(ticks);
  return o;
}

double number_after(const std::string& text, const std::string& key) {
  const auto at = text.find(key);
  if (at == std::string::npos) return std::nan("");
  return std::atof(text.c_str() + at + key.size());
}

// `rhr run` of a graph that walks from the corridor's start to behind the third crater.
void corridor_goto() {
  const auto dir = scratch_dir();
  const auto graph = dir / "corridor.yaml";
  const auto report = dir / "corridor-report.json";
  std::ofstream(graph) << "rhr: 1\nname: corridor\nclock: { mode: simulated, step_s: 0.001 }\n"
                          "links:\n  earth_moon: { plugin: inproc }\nroles:\n  robot:\n"
                          "    kind: robot\n    components:\n      plant: { plugin: simbody, "
                          "params: { scene: " RHR_SOURCE_DIR
                          "/models/scenes/moon.yaml } }\n"
                          "      locomotion: { plugin: lipm_walk, params: { map: " RHR_SOURCE_DIR
                          "/models/scenes/moon-map.yaml } }\n"
                          "    serves: { rcp: earth_moon }\n  operator:\n    kind: operator\n"
                          "    connects: { rcp: earth_moon }\n    components:\n      console:\n"
                          "        plugin: scripted_operator\n        params:\n"
                          "          reply_timeout_s: 600\n          script:\n"
                          "            - CONNECT operator\n            - CONTROL BEGIN\n"
                          "            - GOTO 9.0 0.0\n            - QUERY POSITION\n"
                          "            - CONTROL END\n            - DISCONNECT\n";
  const std::string command = "'" RHR_BENCH_RHR "' run '" + graph.string() + "' --report '" +
                              report.string() + "' > /dev/null 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream in(report);
  std::stringstream text;
  text << in.rdbuf();
  const std::string r = text.str();
  const double sim = number_after(r, "\"sim_time_s\":"), wall = number_after(r, "\"wall_time_s\":");
  const bool done = r.find("\"result\": \"COMPLETED\"") != std::string::npos ||
                    r.find("\"result\":\"COMPLETED\"") != std::string::npos;
  const bool fell =
      r.find("\"fell\": true") != std::string::npos || r.find("\"fell\":true") != std::string::npos;
  if (status != 0 || !done || fell || !(wall > 0)) {
    std::fprintf(stderr, "corridor GOTO: status %d, %s%s; report: %s\n", status,
                 done ? "completed" : "not completed", fell ? ", fell" : "", r.c_str());
  }
  // The peer: the plant alone, standing on the Moon, in the same run (what the machine
  // allows at all), integrated at every step (not at rest).
  double plant_rtf = 0;
  {
    Walk standing("moon.yaml", {}, {}, {{"rest_speed", 0.0}});
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 5000; ++i) standing.plant().step(1e-3);
    plant_rtf = 5.0 / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  rhr::bench::emit("walk", "moon_corridor_goto_real_time_factor", wall > 0 ? sim / wall : 0, "x",
                   "simbody plant alone, standing", plant_rtf);
  rhr::bench::emit("walk", "moon_corridor_goto_real_time_factor_vs_target",
                   wall > 0 ? sim / wall : 0, "x", "target", 10);
  rhr::bench::emit("walk", "moon_corridor_goto_sim_time", sim, "s", "", 0);
}

// Whether the robot walks 8 steps to their end, pushed on the torso by `force` for 0.1 s
// 0.3 s into the third swing (the left foot's, on the right foot).
bool survives(const std::string& scene, const Eigen::Vector3d& force) {
  Walk w(scene);
  w.walker().request(walk_harness::walk(8));
  w.push(force, 0.1, 1.0 + 0.8 + 2 * 0.8 + 0.1 + 0.3);
  const auto status =
      w.drive(30, [&] { return w.walker().status() != rhr::sdk::MotionStatus::Running; });
  return status == rhr::sdk::MotionStatus::Completed && !w.fell();
}

// The largest impulse (N·s) survived in `direction`, by bisection of the force to 1/64 of
// `most_n` (1/32 in CI, CI=true: one walk fewer per figure, each ~10 s of clock).
double largest_push(const std::string& scene, const Eigen::Vector3d& direction, double most_n) {
  const char* ci = std::getenv("CI");
  const int halvings = ci && std::string(ci) == "true" ? 5 : 6;
  double lo = 0, hi = most_n;
  if (survives(scene, hi * direction)) return hi * 0.1;
  for (int i = 0; i < halvings; ++i) {
    const double mid = (lo + hi) / 2;
    (survives(scene, mid * direction) ? lo : hi) = mid;
  }
  return lo * 0.1;
}

}  // namespace

int main() {
  struct Gait {
    const char* name;
    double step_m, single_s, double_s;
  };
  const struct {
    const char* scene;
    const char* name;
    Gait fastest;
  } worlds[] = {{"moon.yaml", "moon", {"fastest", 0.10, 0.7, 0.1}},
                {"lab.yaml", "earth", {"fastest", 0.10, 0.7, 0.1}}};
  for (const auto& world : worlds) {
    for (const Gait& g : {Gait{"seed_gait", 0.05, 0.7, 0.1}, world.fastest}) {
      const Outcome o = walk(world.scene, g.step_m, g.single_s, g.double_s);
      const double planned = g.step_m / (g.single_s + g.double_s);
      const std::string metric = std::string(world.name) + "_speed_" + g.name;
      // The peer of a speed is the plan's own: step length over step period.
      rhr::bench::emit("walk", metric, o.fell_at_s < 0 ? o.speed_mps : 0, "m/s",
                       "planned step/period", planned);
      rhr::bench::emit("walk", metric + "_vs_target", o.fell_at_s < 0 ? o.speed_mps : 0, "m/s",
                       "target 0.1 m/s", 0.1);
      rhr::bench::emit("walk", std::string(world.name) + "_fell_at_" + g.name, o.fell_at_s, "s", "",
                       0);
      rhr::bench::emit("walk", std::string(world.name) + "_walker_per_tick_" + g.name, o.walker_us,
                       "us", "simbody step", o.plant_us);
    }
  }
  for (const auto& world : worlds) {
    const double most = world.name == std::string("earth") ? 200 : 60;
    for (const auto& [dir, name] : {std::pair{Eigen::Vector3d(0, 1, 0), "sideways"},
                                    std::pair{Eigen::Vector3d(1, 0, 0), "forward"}}) {
      rhr::bench::emit("walk", std::string(world.name) + "_largest_push_" + name,
                       largest_push(world.scene, dir, most), "N*s", "", 0);
    }
  }
  corridor_goto();
  return 0;
}
