// lipm_walk on the simbody plant (issue 12 §5): walking speed on flat ground at the seed's
// gait (5 cm steps, 0.7 s single + 0.1 s double support) and at a longer step, and the
// walker's cost per 1 kHz tick beside the plant's own step in the same run. Both plugins are
// loaded through the runtime's loader; ground truth measures the distance.
#include <chrono>
#include <cmath>
#include <string>

#include "bench_report.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/plant.hpp"

namespace {

struct Outcome {
  double speed_mps = 0;   // ground-truth distance over the time between lift-off and last landing
  double walker_us = 0;   // per update
  double plant_us = 0;    // per 1 ms step
  double fell_at_s = -1;  // -1: never fell
  double distance_m = 0;
};

Outcome walk(rhr::core::PluginLoader& loader, const std::string& scene, double step_m) {
  auto ph = loader.create("simbody", rhr::sdk::Kind::Plant);
  auto wh = loader.create("lipm_walk", rhr::sdk::Kind::Locomotion);
  auto* plant = ph.as<rhr::sdk::Plant>();
  auto* walker = wh.as<rhr::sdk::Locomotion>();
  rhr::sdk::ComponentContext pc;
  pc.role = "robot";
  pc.name = "plant";
  pc.base_dir = RHR_BENCH_MODELS_DIR;
  rhr::sdk::Params pp;
  pp.apply_defaults(ph.info().parameters);
  pp.set("scene", std::string(RHR_BENCH_MODELS_DIR "/scenes/") + scene);
  plant->configure(pc, pp);
  rhr::sdk::ComponentContext wc = pc;
  wc.name = "locomotion";
  wc.find_peer = [plant](const std::string& n) -> rhr::sdk::Component* {
    return n == "plant" ? plant : nullptr;
  };
  rhr::sdk::Params wp;
  wp.apply_defaults(wh.info().parameters);
  walker->configure(wc, wp);
  for (int i = 0; i < 300; ++i) plant->step(1e-3);
  const double standing = plant->ground_truth().base.translation().z();

  rhr::sdk::LocomotionRequest r;
  r.type = rhr::sdk::LocomotionRequest::Walk;
  r.steps = 10;
  r.step_length_m = step_m;
  walker->request(r);
  Outcome o;
  double walker_s = 0, plant_s = 0;
  long ticks = 0;
  double lift_s = -1, land_s = -1;
  Eigen::Vector3d at_lift = Eigen::Vector3d::Zero();
  for (double t = 0; t < 30 && walker->status() == rhr::sdk::MotionStatus::Running; t += 1e-3) {
    const auto a = std::chrono::steady_clock::now();
    plant->command(
        walker->update(plant->joint_state(), plant->sensors(), 1e-3, plant->joint_names()));
    const auto b = std::chrono::steady_clock::now();
    plant->step(1e-3);
    const auto c = std::chrono::steady_clock::now();
    walker_s += std::chrono::duration<double>(b - a).count();
    plant_s += std::chrono::duration<double>(c - b).count();
    ++ticks;
    const Eigen::Isometry3d base = plant->ground_truth().base;
    const rhr::sdk::GaitPhase phase = walker->state().phase;
    const bool swinging =
        phase == rhr::sdk::GaitPhase::LeftSupport || phase == rhr::sdk::GaitPhase::RightSupport;
    if (swinging && lift_s < 0) {
      lift_s = t;
      at_lift = base.translation();
    }
    if (swinging) land_s = t;
    if (o.fell_at_s < 0 &&
        (base.translation().z() < 0.6 * standing || base.linear()(2, 2) < std::cos(M_PI / 4))) {
      o.fell_at_s = t;
      break;
    }
    if (land_s > 0 && !swinging && lift_s > 0 && std::abs(t - land_s - 1e-3) < 1e-9) {
      o.distance_m = (base.translation() - at_lift).head<2>().norm();
    }
  }
  if (land_s > lift_s && lift_s >= 0) o.speed_mps = o.distance_m / (land_s - lift_s);
  o.walker_us = 1e6 * walker_s / static_cast<double>(ticks);
  o.plant_us = 1e6 * plant_s / static_cast<double>(ticks);
  return o;
}

}  // namespace

int main() {
  rhr::core::SearchPath path;
  path.add(RHR_BENCH_PLUGIN_DIR, "bench");
  rhr::core::PluginLoader loader(rhr::core::PluginCatalog::discover(path));
  for (const auto& [scene, name] :
       {std::pair{"moon.yaml", "moon"}, std::pair{"lab.yaml", "earth"}}) {
    for (double step : {0.05, 0.08}) {
      const Outcome o = walk(loader, scene, step);
      const std::string gait = step < 0.06 ? "seed_gait" : "step_8cm";
      // The peer of a speed is the plan's own: step length over step period.
      rhr::bench::emit("walk", std::string(name) + "_speed_" + gait,
                       o.fell_at_s < 0 ? o.speed_mps : 0, "m/s", "planned step/period", step / 0.8);
      rhr::bench::emit("walk", std::string(name) + "_fell_at_" + gait, o.fell_at_s, "s", "", 0);
      rhr::bench::emit("walk", std::string(name) + "_walker_per_tick_" + gait, o.walker_us, "us",
                       "simbody step", o.plant_us);
    }
  }
  return 0;
}
