// A component registered with the same macro, built with RHR_STATIC_COMPONENTS, is found
// by the loader without any library.
#include <gtest/gtest.h>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/console.hpp"

TEST(StaticRegistration, LinkedComponentLoadsWithoutALibrary) {
  rhr::core::PluginLoader loader(rhr::core::PluginCatalog::discover({}));
  auto info = loader.describe("static_console");
  EXPECT_EQ(info.kind, rhr::sdk::Kind::Console);
  EXPECT_EQ(info.plugin_version, "2.1.0");
  EXPECT_TRUE(info.library.empty());
  ASSERT_EQ(info.parameters.size(), 1u);
  EXPECT_EQ(info.parameters[0].name, "lines");
  auto h = loader.create("static_console", rhr::sdk::Kind::Console);
  ASSERT_NE(h.as<rhr::sdk::Console>(), nullptr);
}
