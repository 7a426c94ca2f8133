// `rhr validate` and load time of a 20-component graph, against the peer every graph pays
// anyway: yaml-cpp parsing the same file.
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>

#include "bench_report.hpp"
#include "rhr/core/graph/graph.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/runtime/runtime.hpp"

namespace fs = std::filesystem;

int main() {
  spdlog::set_level(spdlog::level::warn);  // the figures, not the components' logs
  // 8 robots (a plant each), 6 of them served to 6 operators (a console each) over 6
  // links (a transport each): 8 + 6 + 6 = 20 components.
  const fs::path file = fs::temp_directory_path() / "rhr_bench_graph20.yaml";
  {
    std::ofstream g(file);
    g << "rhr: 1\nclock: { mode: simulated, step_s: 0.001 }\nlinks:\n";
    for (int i = 0; i < 6; ++i) g << "  link" << i << ": { plugin: inproc }\n";
    g << "roles:\n";
    for (int i = 0; i < 8; ++i) {
      g << "  robot" << i << ":\n    kind: robot\n    components:\n"
        << "      plant: { plugin: kinematic, params: { model: " << RHR_MODELS_DIR
        << "/hoap3/hoap3.urdf, speed_scale: 0.5 } }\n";
      if (i < 6) g << "    serves: { rcp: link" << i << " }\n";
    }
    for (int i = 0; i < 6; ++i) {
      g << "  operator" << i << ":\n    kind: operator\n    connects: { rcp: link" << i
        << " }\n    components:\n      console: { plugin: scripted_operator, params: { script: "
           "[\"CONNECT operator\", \"QUERY POSITION\"] } }\n";
    }
  }
  rhr::core::SearchPath path;
  path.add(RHR_PLUGIN_DIR, "bench");

  std::size_t components = 0;
  const double validate_s = rhr::bench::median_seconds(
      [&] {
        auto graph = rhr::core::parse_graph(file);
        rhr::core::PluginLoader loader(rhr::core::PluginCatalog::discover(path));
        rhr::core::check_components(graph, loader);
        components = graph.links.size();
        for (const auto& r : graph.roles) components += r.components.size();
      },
      21);
  const double load_s = rhr::bench::median_seconds(
      [&] {
        auto graph = rhr::core::parse_graph(file);
        rhr::core::PluginLoader loader(rhr::core::PluginCatalog::discover(path));
        rhr::core::check_components(graph, loader);
        rhr::core::Runtime rt(graph, loader, {});
        rt.start();
        rt.stop();
      },
      11);
  const double yaml_s = rhr::bench::median_seconds([&] { YAML::LoadFile(file.string()); }, 21);
  fs::remove(file);
  if (components != 20) return 1;
  rhr::bench::emit("graph20", "validate_time", validate_s * 1e3, "ms", "yaml-cpp parse",
                   yaml_s * 1e3);
  rhr::bench::emit("graph20", "load_and_start_time", load_s * 1e3, "ms", "yaml-cpp parse",
                   yaml_s * 1e3);
  return 0;
}
