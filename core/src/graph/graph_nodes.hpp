#pragma once
// Private to the graph's files: the parsed YAML a component keeps for check_components,
// and the scalar readers both the parser and the checks use.

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rhr/core/graph/graph.hpp"

namespace rhr::core {

namespace detail {
struct ComponentNodes {
  std::vector<YAML::Node> values;  // one per raw_params entry
};
}  // namespace detail

namespace graph_text {

/// "a scalar", "a list", ... for messages.
const char* node_type(const YAML::Node& n);
/// A decimal number, the whole text (no hex floats); nullopt otherwise.
std::optional<double> parse_double(const std::string& s);
/// A decimal integer, the whole text; nullopt otherwise.
std::optional<std::int64_t> parse_int(const std::string& s);

}  // namespace graph_text

}  // namespace rhr::core
