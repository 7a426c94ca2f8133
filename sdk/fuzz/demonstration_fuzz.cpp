// libFuzzer target for demonstration files (sdk::read_demonstrations): any bytes give a
// set or a DemonstrationFileError that names the file, never a crash, hang or leak; what
// is read keeps the documented shape (D x N positions, increasing times, finite values).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "rhr/sdk/demonstration_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = rhr::fuzz::write_scratch("demos.csv", rhr::fuzz::as_text(data, size));
  struct Request {
    std::vector<std::string> state;
    std::vector<std::string> velocity;
  };
  const Request requests[] = {{{"x", "y"}, {}}, {{"x"}, {"vx"}}};
  for (const Request& r : requests) {
    rhr::sdk::DemonstrationSet set;
    try {
      set = rhr::sdk::read_demonstrations(file, r.state, r.velocity);
    } catch (const rhr::sdk::DemonstrationFileError& e) {
      rhr::fuzz::expect_named(e.what(), file.string());
      continue;
    }
    if (set.demos.empty() || set.state_names != r.state) std::abort();
    const auto d = static_cast<Eigen::Index>(r.state.size());
    for (const auto& demo : set.demos) {
      const Eigen::Index n = demo.time_s.size();
      if (n < 2 || demo.position.rows() != d || demo.position.cols() != n) std::abort();
      if (!demo.position.allFinite() || !demo.time_s.allFinite()) std::abort();
      for (Eigen::Index i = 1; i < n; ++i) {
        if (!(demo.time_s[i] > demo.time_s[i - 1])) std::abort();
      }
      if (r.velocity.empty() != (demo.velocity.size() == 0)) std::abort();
    }
  }
  return 0;
}
