#pragma once
// Helpers shared by the simbody plant's tests: the plant made through the loader (its
// source is linked in statically), and worlds built from scene text.

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr_test/temp_dir.hpp"
#include "scene.hpp"
#include "stepping.hpp"
#include "world.hpp"

namespace rhr_sim_test {

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string hoap3_urdf() { return read_file(RHR_TEST_MODELS_DIR "/hoap3/hoap3.urdf"); }

/// The plugin's defaults, as WorldOptions.
inline rhr::plugins::simbody::WorldOptions hoap3_options() {
  rhr::plugins::simbody::WorldOptions o;
  o.contact_frames = {"r_sole_fl", "r_sole_fr", "r_sole_rl", "r_sole_rr",
                      "l_sole_fl", "l_sole_fr", "l_sole_rl", "l_sole_rr"};
  o.grasp_frames = {"r_hand_tip", "l_hand_tip"};
  o.gripper_joints = {"r_gripper", "l_gripper"};
  o.grip_frames = {"r_grip_sensor", "l_grip_sensor"};
  o.camera_frames = {"r_camera", "l_camera"};
  return o;
}

struct PlantFixture {
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  rhr::core::ComponentHandle handle;
  rhr::sdk::Plant* plant = nullptr;

  explicit PlantFixture(rhr::sdk::Params overrides = {}) {
    handle = loader.create("simbody", rhr::sdk::Kind::Plant);
    plant = handle.as<rhr::sdk::Plant>();
    rhr::sdk::ComponentContext ctx;
    ctx.role = "test";
    ctx.name = "plant";
    ctx.base_dir = RHR_TEST_MODELS_DIR;
    overrides.apply_defaults(handle.info().parameters);
    plant->configure(ctx, overrides);
  }
  void run(double seconds, double dt = 1e-3) {
    const long n = std::lround(seconds / dt);
    for (long i = 0; i < n; ++i) plant->step(dt);
  }
};

}  // namespace rhr_sim_test
