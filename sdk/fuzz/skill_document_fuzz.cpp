// libFuzzer target for skill documents (sdk::from_document): any bytes give a model or a
// SkillDocumentError that names the source, never a crash, hang or leak. A model that is
// read is written again and reads back equal, bit for bit.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_support.hpp"
#include "rhr/sdk/skill_io.hpp"

namespace {

using rhr::sdk::SkillModel;

bool same(const SkillModel& a, const SkillModel& b) {
  const auto equal = [](const auto& x, const auto& y) {
    return x.rows() == y.rows() && x.cols() == y.cols() && (x.array() == y.array()).all();
  };
  if (a.method != b.method || a.state_names != b.state_names || a.frame != b.frame ||
      a.stability_margins != b.stability_margins || a.metadata != b.metadata ||
      !equal(a.target, b.target) || !equal(a.priors, b.priors) ||
      a.means.size() != b.means.size() || a.covariances.size() != b.covariances.size()) {
    return false;
  }
  for (std::size_t k = 0; k < a.means.size(); ++k) {
    if (!equal(a.means[k], b.means[k]) || !equal(a.covariances[k], b.covariances[k])) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(rhr::fuzz::as_text(data, size));
  SkillModel model;
  try {
    model = rhr::sdk::from_document(text, "fuzz.yaml");
  } catch (const rhr::sdk::SkillDocumentError& e) {
    rhr::fuzz::expect_named(e.what(), "fuzz.yaml");
    return 0;
  }
  // Everything read must be writable, and read back the same.
  const std::string again = rhr::sdk::to_document(model);
  if (!same(rhr::sdk::from_document(again, "again.yaml"), model)) std::abort();
  return 0;
}
