// rhr-contract: loads one component by name through the runtime and runs the contract
// suite of its kind on it (GoogleTest; extra arguments go to GoogleTest).
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/testing/contract.hpp"

namespace {

constexpr int kSkipped = 77;  // CTest's SKIP_RETURN_CODE for contract tests

void usage() {
  std::fprintf(stderr,
               "usage: rhr-contract --plugin NAME --kind KIND [--path DIRS] [--param NAME=VALUE]\n"
               "                    [--param-env NAME=VAR] [--skip-if-unavailable] "
               "[gtest options]\n");
}

// A parameter given on the command line, typed by the component's declaration.
rhr::sdk::ParamValue typed(const rhr::sdk::ParamSpec& spec, const std::string& text) {
  using rhr::sdk::ParamType;
  switch (spec.type) {
    case ParamType::Bool:
      return text == "true" || text == "1";
    case ParamType::Int:
      return static_cast<std::int64_t>(std::stoll(text));
    case ParamType::Double:
      return std::stod(text);
    default:
      return text;
  }
}

// A fresh directory for {tmp} in parameter values, removed when the run ends.
struct RunDir {
  std::filesystem::path path;
  const std::filesystem::path& get() {
    if (path.empty()) {
      path =
          std::filesystem::temp_directory_path() / ("rhr_contract_" + std::to_string(::getpid()) +
                                                    "_" + std::to_string(std::random_device{}()));
      std::filesystem::create_directories(path);
    }
    return path;
  }
  ~RunDir() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove_all(path, ec);
  }
};

// After a run without failures: lists the cases that did not run (their skip message
// starts with rhr::testing::kNotRun and says what makes them run) and returns kSkipped
// when there is one, so that CTest shows the test as skipped instead of passed. Cases
// that do not apply to the subject (a plant without torque mode) skip without it.
int report_skips(const std::string& plugin) {
  const ::testing::UnitTest& unit = *::testing::UnitTest::GetInstance();
  std::vector<std::string> lines;
  for (int i = 0; i < unit.total_test_suite_count(); ++i) {
    const ::testing::TestSuite& suite = *unit.GetTestSuite(i);
    for (int j = 0; j < suite.total_test_count(); ++j) {
      const ::testing::TestInfo& test = *suite.GetTestInfo(j);
      const ::testing::TestResult& result = *test.result();
      if (!test.should_run() || !result.Skipped()) continue;
      std::string why;
      for (int k = 0; k < result.total_part_count(); ++k) {
        const auto& part = result.GetTestPartResult(k);
        if (part.skipped()) why = part.message();
      }
      const std::string prefix = rhr::testing::kNotRun;
      if (why.compare(0, prefix.size(), prefix) != 0) continue;
      lines.push_back(std::string(test.name()) + ": " + why.substr(prefix.size()));
    }
  }
  if (lines.empty()) return 0;
  std::printf("rhr-contract: '%s' passed every case it ran; %zu case(s) not run:\n", plugin.c_str(),
              lines.size());
  for (const auto& line : lines) std::printf("  %s\n", line.c_str());
  return kSkipped;
}

}  // namespace

int main(int argc, char** argv) {
  std::string plugin, kind_name, path;
  std::vector<std::pair<std::string, std::string>> given;  // NAME, VALUE
  bool skip_if_unavailable = false;
  RunDir run_dir;
  std::vector<char*> rest = {argv[0]};
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if ((a == "--plugin" || a == "--kind" || a == "--path") && i + 1 < argc) {
      (a == "--plugin" ? plugin : a == "--kind" ? kind_name : path) = argv[++i];
    } else if ((a == "--param" || a == "--param-env") && i + 1 < argc) {
      const std::string item = argv[++i];
      const auto eq = item.find('=');
      if (eq == std::string::npos) {
        usage();
        return 2;
      }
      std::string name = item.substr(0, eq), value = item.substr(eq + 1);
      if (a == "--param-env") {
        const char* env = std::getenv(value.c_str());
        if (!env || !*env) {
          std::printf("skipped: %s is not set, so '%s' has no %s to test against\n", value.c_str(),
                      plugin.c_str(), name.c_str());
          return kSkipped;
        }
        value = env;
      }
      for (auto at = value.find("{tmp}"); at != std::string::npos; at = value.find("{tmp}")) {
        value.replace(at, 5, run_dir.get().string());
      }
      given.emplace_back(std::move(name), std::move(value));
    } else if (a == "--skip-if-unavailable") {
      skip_if_unavailable = true;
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
  rhr::sdk::Params fixed;
  for (const auto& [name, value] : given) {
    auto spec = std::find_if(info.parameters.begin(), info.parameters.end(),
                             [&](const rhr::sdk::ParamSpec& p) { return p.name == name; });
    if (spec == info.parameters.end()) {
      std::fprintf(stderr, "rhr-contract: '%s' has no parameter '%s'\n", plugin.c_str(),
                   name.c_str());
      return 2;
    }
    try {
      fixed.set(name, typed(*spec, value));
    } catch (const std::exception&) {
      std::fprintf(stderr, "rhr-contract: --param %s: '%s' is not a %s\n", name.c_str(),
                   value.c_str(), rhr::sdk::to_string(spec->type));
      return 2;
    }
  }
  rhr::testing::Subject s;
  s.name = plugin;
  s.kind = *kind;
  s.parameters = info.parameters;
  s.interface_version = info.interface_version;
  s.make = [loader, plugin, kind, specs = info.parameters,
            fixed](const rhr::sdk::Params& overrides) {
    auto handle = std::make_shared<rhr::core::ComponentHandle>(loader->create(plugin, *kind));
    rhr::sdk::Component* c = handle->get();
    // The command line's parameters, then the suite's own overrides.
    rhr::sdk::Params p = fixed;
    for (const auto& [name, value] : overrides.values()) p.set(name, value);
    c->configure(rhr::testing::test_context(plugin), rhr::testing::with_defaults(specs, p));
    // The shared_ptr owns the handle, which owns the component and its library.
    return std::shared_ptr<rhr::sdk::Component>(handle, c);
  };
  if (skip_if_unavailable) {
    try {
      s.make({});
    } catch (const std::exception& e) {
      std::printf("skipped: '%s' cannot be configured here: %s\n", plugin.c_str(), e.what());
      return kSkipped;
    }
  }
  rhr::testing::register_subject(std::move(s));
  int gargc = static_cast<int>(rest.size());
  ::testing::InitGoogleTest(&gargc, rest.data());
  if (RUN_ALL_TESTS() != 0) return 1;
  return report_skips(plugin);
}
