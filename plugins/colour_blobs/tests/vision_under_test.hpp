#pragma once
// The colour_blobs component as the tests use it: loaded by name through the runtime's
// loader (its sources are linked into the test) and configured like a graph would.

#include <string>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/perception.hpp"

namespace colour_blobs_test {

inline const std::string kSource = RHR_TEST_SOURCE_DIR;

inline rhr::sdk::ComponentContext context(const std::string& name) {
  rhr::sdk::ComponentContext ctx;
  ctx.role = "test";
  ctx.name = name;
  ctx.base_dir = kSource;
  return ctx;
}

/// The colour_blobs component, configured with its defaults overridden by `overrides`.
struct PerceptionUnderTest {
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  rhr::core::ComponentHandle handle;
  rhr::sdk::Perception* perception = nullptr;

  explicit PerceptionUnderTest(rhr::sdk::Params overrides = {}) {
    handle = loader.create("colour_blobs", rhr::sdk::Kind::Perception);
    perception = handle.as<rhr::sdk::Perception>();
    overrides.apply_defaults(handle.info().parameters);
    perception->configure(context("vision"), overrides);
  }
};

}  // namespace colour_blobs_test
