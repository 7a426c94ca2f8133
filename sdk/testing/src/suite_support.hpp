#pragma once
// Pieces every contract suite shares: the fixture base, test naming and unique tokens.
// Private to the contract library.

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <memory>
#include <ostream>
#include <string>

#include "rhr/testing/contract.hpp"

// Skips a case that could run on a subject built or set up otherwise; `how` says what
// makes it run (rhr-contract then shows the test skipped; see kNotRun).
#define RHR_NOT_RUN(how) GTEST_SKIP() << ::rhr::testing::kNotRun << how

namespace rhr::testing {

// Lets GoogleTest print a subject by name instead of dumping its bytes.
inline void PrintTo(const Subject& subject, std::ostream* os) {
  *os << sdk::to_string(subject.kind) << " '" << subject.name << "'";
}

namespace detail {

// GoogleTest names may hold only letters, digits and '_'.
inline std::string sanitize(const std::string& text) {
  std::string out;
  for (char c : text) {
    out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  }
  return out.empty() ? std::string("unnamed") : out;
}

// Test name suffix: the subject's name, made unique by its index when two subjects of
// one kind share a name (GoogleTest refuses duplicate names).
inline std::string subject_test_name(const ::testing::TestParamInfo<Subject>& info) {
  std::size_t same = 0;
  for (const Subject& s : subjects(info.param.kind)) {
    if (s.name == info.param.name) ++same;
  }
  std::string name = sanitize(info.param.name);
  if (same > 1) name += "_" + std::to_string(info.index);
  return name;
}

// A token no other test of this or any concurrent process uses: for addresses, ids, ...
inline std::string unique_token(const std::string& prefix) {
  static std::atomic<unsigned> counter{0};
  const auto now = std::chrono::steady_clock::now().time_since_epoch();
  const auto micros = std::chrono::duration_cast<std::chrono::microseconds>(now).count();
  return sanitize(prefix) + "_" + std::to_string(::getpid()) + "_" +
         std::to_string(micros % 1000000000) + "_" + std::to_string(counter++);
}

// The current test's name, for tokens.
inline std::string current_test_name() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return info ? sanitize(info->name()) : std::string("test");
}

// Base of every suite: a fresh instance of the subject per test, as interface T.
template <class T>
class ContractTest : public ::testing::TestWithParam<Subject> {
 protected:
  void SetUp() override {
    subject_ = fresh();
    ASSERT_NE(subject_, nullptr) << "cannot test " << sdk::to_string(GetParam().kind) << " '"
                                 << GetParam().name << "'";
  }

  // Another independent instance; null (with a failure recorded) when the subject does
  // not implement T.
  std::shared_ptr<T> fresh(const sdk::Params& overrides = {}) const {
    const Subject& subject = GetParam();
    if (!subject.make) {
      ADD_FAILURE() << "subject '" << subject.name << "' has no factory";
      return nullptr;
    }
    std::shared_ptr<sdk::Component> component = subject.make(overrides);
    if (!component) {
      ADD_FAILURE() << "subject '" << subject.name << "' made no component";
      return nullptr;
    }
    std::shared_ptr<T> typed = std::dynamic_pointer_cast<T>(component);
    if (!typed) {
      ADD_FAILURE() << "subject '" << subject.name << "' does not implement " << T::interface_name;
    }
    return typed;
  }

  std::shared_ptr<T> subject_;
};

}  // namespace detail
}  // namespace rhr::testing
