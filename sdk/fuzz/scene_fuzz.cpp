// libFuzzer target for simbody scenes (parse_scene): any bytes give a scene or a
// SceneError that names the source, never a crash, hang or leak.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(rhr::fuzz::as_text(data, size));
  try {
    (void)rhr::plugins::simbody::parse_scene(text, "fuzz.yaml");
  } catch (const rhr::plugins::simbody::SceneError& e) {
    rhr::fuzz::expect_named(e.what(), "fuzz.yaml");
  }
  return 0;
}
