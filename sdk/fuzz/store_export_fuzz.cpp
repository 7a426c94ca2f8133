// libFuzzer target for store exports (what `rhr store import` reads, through
// apps::read_store_export): any bytes give the export's contents or an error that names
// the file, never a crash, hang or leak. Nothing is written to a store.
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "fuzz_support.hpp"
#include "store_command.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = rhr::fuzz::write_scratch("export.yaml", rhr::fuzz::as_text(data, size));
  try {
    rhr::apps::read_store_export(file.string());
  } catch (const std::runtime_error& e) {
    rhr::fuzz::expect_named(e.what(), file.string());
  }
  return 0;
}
