// libFuzzer target for plugin manifests (core::PluginCatalog::discover on a directory
// holding one `.rhr.yaml` file): any bytes give entries or a problem that names the
// manifest, never a crash, hang or leak; discovery itself never throws.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "rhr/core/plugin/catalog.hpp"
#include "rhr/core/plugin/loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = rhr::fuzz::write_scratch("fuzz.rhr.yaml", rhr::fuzz::as_text(data, size));
  rhr::core::SearchPath path;
  path.add(rhr::fuzz::scratch_dir(), "fuzz");
  const auto catalog = rhr::core::PluginCatalog::discover(path);
  if (catalog.entries().empty() == catalog.problems().empty()) std::abort();  // one or the other
  for (const auto& p : catalog.problems()) rhr::fuzz::expect_named(p.reason(), file.string());
  for (const auto& e : catalog.entries()) {
    if (e.name.empty() || e.kind.empty() || e.library.parent_path() != file.parent_path()) {
      std::abort();
    }
  }
  return 0;
}
