// libFuzzer target for users files (core::UserDirectory::load): any bytes give a
// directory or an error that names the file, never a crash, hang or leak; every user read
// has a password hash and at least one known profile.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>

#include "fuzz_support.hpp"
#include "rhr/core/roles/users.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = rhr::fuzz::write_scratch("users.yaml", rhr::fuzz::as_text(data, size));
  rhr::core::UserDirectory users;
  try {
    users = rhr::core::UserDirectory::load(file);
  } catch (const std::runtime_error& e) {
    rhr::fuzz::expect_named(e.what(), file.string());
    return 0;
  }
  if (users.users.empty()) std::abort();
  for (const auto& [name, user] : users.users) {
    if (name != user.name || user.hash.empty() || user.profiles.empty()) std::abort();
    for (const auto& p : user.profiles) {
      if (!users.profiles.count(p)) std::abort();
    }
  }
  return 0;
}
