// rhr-contract: loads one component by name through the runtime and runs the contract
// suite of its kind on it (GoogleTest; extra arguments go to GoogleTest).
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <string>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/testing/contract.hpp"

namespace {

void usage() {
  std::fprintf(stderr,
               "usage: rhr-contract --plugin NAME --kind KIND [--path DIRS] [gtest options]\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string plugin, kind_name, path;
  std::vector<char*> rest = {argv[0]};
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if ((a == "--plugin" || a == "--kind" || a == "--path") && i + 1 < argc) {
      (a == "--plugin" ? plugin : a == "--kind" ? kind_name : path) = argv[++i];
    } else {
      rest.push_back(argv[i]);
    }
  }
  auto kind = rhr::sdk::kind_from_string(kind_name);
  if (plugin.empty() || !kind) {
    usage();
    return 2;
  }
  spdlog::set_level(spdlog::level::warn);
  rhr::core::SearchPath sp;
  sp.add_list(path, "--path");
  auto standard = rhr::core::SearchPath::standard({});
  sp.dirs.insert(sp.dirs.end(), standard.dirs.begin(), standard.dirs.end());
  auto loader = std::make_shared<rhr::core::PluginLoader>(rhr::core::PluginCatalog::discover(sp));
  rhr::core::ComponentInfo info;
  try {
    info = loader->describe(plugin, *kind);
  } catch (const rhr::core::LoadError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  rhr::testing::Subject s;
  s.name = plugin;
  s.kind = *kind;
  s.parameters = info.parameters;
  s.make = [loader, plugin, kind, specs = info.parameters](const rhr::sdk::Params& overrides) {
    auto handle = std::make_shared<rhr::core::ComponentHandle>(loader->create(plugin, *kind));
    rhr::sdk::Component* c = handle->get();
    c->configure(rhr::testing::test_context(plugin), rhr::testing::with_defaults(specs, overrides));
    // The shared_ptr owns the handle, which owns the component and its library.
    return std::shared_ptr<rhr::sdk::Component>(handle, c);
  };
  rhr::testing::register_subject(std::move(s));
  int gargc = static_cast<int>(rest.size());
  ::testing::InitGoogleTest(&gargc, rest.data());
  return RUN_ALL_TESTS();
}
