// libFuzzer target for role graphs (core::parse_graph_text, then check_roles): any bytes
// give a graph or a GraphError whose every diagnostic names the file, never a crash, hang
// or leak.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "rhr/core/graph/graph.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(rhr::fuzz::as_text(data, size));
  try {
    const rhr::core::Graph graph = rhr::core::parse_graph_text(text, "fuzz.yaml");
    rhr::core::check_roles(graph);
  } catch (const rhr::core::GraphError& e) {
    for (const auto& d : e.diagnostics()) rhr::fuzz::expect_named(d.str(), "fuzz.yaml");
  }
  return 0;
}
