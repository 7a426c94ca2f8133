#pragma once
// What the reader fuzz targets share: a scratch file for the readers that take a path,
// and the check that an error names the input it refuses.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace rhr::fuzz {

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// A directory of this process's own, made once and removed at exit: in memory (/dev/shm)
// when the machine has it, since a file written per input costs ~5 ms on some disks and
// ~40 us in tmpfs; otherwise under the temporary directory.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::error_code ec;
    const bool shm =
        std::filesystem::is_directory("/dev/shm", ec) && ::access("/dev/shm", W_OK) == 0;
    const auto d =
        (shm ? std::filesystem::path("/dev/shm") : std::filesystem::temp_directory_path()) /
        ("rhr-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch_dir(), ec);
    });
    return d;
  }();
  return dir;
}

// Writes `text` to `name` in the scratch directory and returns its path.
inline std::filesystem::path write_scratch(const std::string& name, std::string_view text) {
  const std::filesystem::path file = scratch_dir() / name;
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) std::abort();
  return file;
}

// Every refusal must say which input it refuses: its message starts with `source`.
inline void expect_named(std::string_view message, std::string_view source) {
  if (message.substr(0, source.size()) == source) return;
  std::fprintf(stderr, "the error does not name %.*s: %.*s\n", static_cast<int>(source.size()),
               source.data(), static_cast<int>(message.size()), message.data());
  std::abort();
}

}  // namespace rhr::fuzz
