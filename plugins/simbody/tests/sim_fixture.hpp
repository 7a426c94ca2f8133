#pragma once
// Helpers shared by the simbody plant's tests: the plant made through the loader (its
// source is linked in statically), and worlds built from scene text.

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "hoap3_world.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr_test/temp_dir.hpp"
#include "scene.hpp"
#include "stepping.hpp"
#include "world.hpp"

namespace rhr_sim_test {

inline std::string hoap3_urdf() { return read_file(RHR_TEST_MODELS_DIR "/hoap3/hoap3.urdf"); }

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
