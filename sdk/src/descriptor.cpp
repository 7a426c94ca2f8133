#include "rhr/sdk/detail/descriptor.hpp"

namespace rhr::sdk::detail {

namespace {
std::vector<StaticComponent>& registry() {
  static std::vector<StaticComponent> components;
  return components;
}
}  // namespace

const std::vector<StaticComponent>& static_components() { return registry(); }

StaticRegistrar::StaticRegistrar(DescribeFn* describe, FactoryFn* factory) {
  registry().push_back({describe, factory});
}

}  // namespace rhr::sdk::detail
