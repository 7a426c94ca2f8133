// One whole teaching experiment (issue 13 §5): teach (the demonstrator on the passive arm),
// learn (seds_gmm, certified) and reproduce (dls_arm, a fresh scene per trial), beside its
// peer in the same run: the simbody plant alone, in the experiment's scene, stepped for the
// same simulated time. The ratio says what the experiment costs on top of the physics
// (building scenes, the learner, the arm's control, the ground-truth checks).
// Usage: rhr_bench_experiment [--trials N] (default 3, short for CI; the README's figure is
// of 100 trials).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "bench_report.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/experiment/teaching_experiment.hpp"
#include "rhr/sdk/plant.hpp"

int main(int argc, char** argv) {
  int trials = 3;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--trials") trials = std::atoi(argv[i + 1]);
  }
  if (trials < 1) {
    std::fprintf(stderr, "rhr_bench_experiment: --trials needs a whole number > 0\n");
    return 2;
  }
  rhr::core::SearchPath path;
  path.add(RHR_BENCH_PLUGIN_DIR, "bench");
  rhr::core::PluginLoader loader(rhr::core::PluginCatalog::discover(path));

  rhr::experiment::ExperimentOptions o;
  o.task = rhr::experiment::Task::SpoonInCup;
  o.controller = rhr::experiment::Controller::Coupled;
  o.trials = trials;
  o.seed = 1;
  o.models_dir = RHR_BENCH_MODELS_DIR;
  const auto result = rhr::experiment::run_experiment(loader, o);

  // The peer: the plant alone, the same scene, the same simulated time.
  const auto scene = std::filesystem::temp_directory_path() /
                     ("rhr-bench-experiment-" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(scene) << o.layout.scene_yaml();
  auto ph = loader.create("simbody", rhr::sdk::Kind::Plant);
  auto* plant = ph.as<rhr::sdk::Plant>();
  rhr::sdk::ComponentContext pc;
  pc.base_dir = RHR_BENCH_MODELS_DIR;
  rhr::sdk::Params pp;
  pp.set("scene", scene.string());
  pp.apply_defaults(ph.info().parameters);
  plant->configure(pc, pp);
  const auto steps = static_cast<long>(result.sim_time_s / 1e-3);
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < steps; ++i) plant->step(1e-3);
  const double peer = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::filesystem::remove(scene);

  const std::string name = "experiment_spoon_in_cup_coupled_" + std::to_string(trials) + "_trials";
  rhr::bench::emit(name, "wall_time", result.wall_time_s, "s", "simbody plant alone, same sim time",
                   peer);
  rhr::bench::emit(name, "wall_time_per_trial", result.wall_time_s / trials, "s",
                   "simbody plant alone, same sim time", peer / trials);
  rhr::bench::emit(name, "success_rate", static_cast<double>(result.successes) / trials, "1", "",
                   0);
  rhr::bench::emit(name, "sim_time", result.sim_time_s, "s", "", 0);
  return 0;
}
