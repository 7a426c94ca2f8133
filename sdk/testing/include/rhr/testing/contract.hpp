#pragma once
/// @file
/// The contract test kit: GoogleTest suites, one per kind, that check what every
/// implementation of that kind must do. A suite runs on every *subject* registered for
/// its kind before GoogleTest starts. The `rhr-contract` runner registers one subject,
/// loaded by name through the runtime; a plugin author's own test may also register an
/// object built directly:
///
/// ```cpp
/// int main(int argc, char** argv) {
///   rhr::testing::register_subject({"my_plant", rhr::sdk::Kind::Plant,
///                                   [](const rhr::sdk::Params& p) { ... }});
///   ::testing::InitGoogleTest(&argc, argv);
///   return RUN_ALL_TESTS();
/// }
/// ```

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"
#include "rhr/sdk/parameter.hpp"

namespace rhr::testing {

/// Something a contract suite can test.
struct Subject {
  std::string name;  ///< the component's name (test names carry it)
  sdk::Kind kind = sdk::Kind::Plant;
  /// Creates a fresh component, configured with its declared defaults overridden by
  /// `overrides`. Each call returns an independent instance.
  std::function<std::shared_ptr<sdk::Component>(const sdk::Params& overrides)> make;
  /// The component's declared parameters.
  std::vector<sdk::ParamSpec> parameters;
  /// The interface version the component was built against (ComponentInfo); suites skip
  /// the calls a later minor version added. 0.0: unknown, taken as this SDK's.
  sdk::Version interface_version{0, 0};

  /// make() cast to the kind's interface; null when the component is of another kind.
  template <class T>
  std::shared_ptr<T> make_as(const sdk::Params& overrides = {}) const {
    return std::dynamic_pointer_cast<T>(make(overrides));
  }
};

/// The start of the message of a case that skips because of how its subject was built or
/// set up, not because the case does not apply to it (a plant without torque mode), e.g.
/// "not run: instances do not share data; ...". The rest says what makes the case run.
/// rhr-contract lists such cases after the run and exits with 77, which CTest
/// (rhr_add_contract_test) shows as skipped; other skips leave the test passed.
inline constexpr const char* kNotRun = "not run: ";

/// Registers a subject; call before ::testing::InitGoogleTest.
void register_subject(Subject subject);
/// The registered subjects of one kind.
const std::vector<Subject>& subjects(sdk::Kind kind);

/// Makes a context for configuring a component outside the runtime: a named logger,
/// the given base directory and seed.
sdk::ComponentContext test_context(const std::string& name, const std::string& base_dir = ".",
                                   std::uint64_t seed = 1);

/// Merges overrides into defaults: the declared defaults, then `overrides`.
sdk::Params with_defaults(const std::vector<sdk::ParamSpec>& specs, const sdk::Params& overrides);

}  // namespace rhr::testing
