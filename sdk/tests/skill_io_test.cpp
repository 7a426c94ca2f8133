#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include "rhr/sdk/skill_io.hpp"
#include "rhr_test/temp_dir.hpp"

namespace fs = std::filesystem;
using rhr::sdk::from_document;
using rhr::sdk::SkillDocumentError;
using rhr::sdk::SkillModel;
using rhr::sdk::to_document;

namespace {

// Each test's files live in their own temporary directory.
class TempDir : public rhr_test::TempDir {
 public:
  TempDir() : rhr_test::TempDir("rhr_skill_io_test") {}
};

std::uint64_t bits(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// Equal bit for bit: -0 differs from 0, and every last digit counts.
void expect_same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const char* what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  for (Eigen::Index r = 0; r < a.rows(); ++r) {
    for (Eigen::Index c = 0; c < a.cols(); ++c) {
      EXPECT_EQ(bits(a(r, c)), bits(b(r, c)))
          << what << "(" << r << "," << c << "): " << a(r, c) << " vs " << b(r, c);
    }
  }
}

void expect_same_model(const SkillModel& a, const SkillModel& b) {
  EXPECT_EQ(a.method, b.method);
  EXPECT_EQ(a.state_names, b.state_names);
  EXPECT_EQ(a.frame, b.frame);
  expect_same_bits(a.target, b.target, "target");
  expect_same_bits(a.priors, b.priors, "priors");
  ASSERT_EQ(a.means.size(), b.means.size());
  ASSERT_EQ(a.covariances.size(), b.covariances.size());
  for (std::size_t k = 0; k < a.means.size(); ++k) {
    expect_same_bits(a.means[k], b.means[k], "mean");
    expect_same_bits(a.covariances[k], b.covariances[k], "covariance");
  }
  ASSERT_EQ(a.stability_margins.size(), b.stability_margins.size());
  for (std::size_t k = 0; k < a.stability_margins.size(); ++k) {
    EXPECT_EQ(bits(a.stability_margins[k]), bits(b.stability_margins[k])) << "margin " << k;
  }
  EXPECT_EQ(a.metadata, b.metadata);
}

// Three components over (x, y, z): awkward numbers (thirds, tiny, huge, -0), dense random
// covariances, names and metadata that need quoting.
SkillModel make_model() {
  SkillModel m;
  m.method = "seds";
  m.state_names = {"x", "y", "null"};
  m.frame = "spoon tip";
  m.target = Eigen::Vector3d(1.0 / 3.0, -0.0, 1e-300);
  m.priors = Eigen::Vector3d(0.1, 0.2, 0.7);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 3; ++k) {
    Eigen::VectorXd mean(6);
    for (Eigen::Index i = 0; i < 6; ++i) mean[i] = u(rng) * std::pow(10.0, 3 * k - 3);
    m.means.push_back(mean);
    Eigen::MatrixXd a(6, 6);
    for (Eigen::Index i = 0; i < a.size(); ++i) a(i) = u(rng);
    Eigen::MatrixXd cov = a * a.transpose() + 1e-3 * Eigen::MatrixXd::Identity(6, 6);
    cov = 0.5 * (cov + cov.transpose()).eval();
    m.covariances.push_back(cov);
  }
  m.stability_margins = {-0.5, -1e-3, -2.0 / 3.0};
  m.metadata = {{"learner", "seds"},
                {"demos", "7"},
                {"note", "x: y, \"quoted\" # not a comment\nsecond line"},
                {"empty", ""},
                {"true", "yes"}};
  return m;
}

// A small valid document (D = 1, K = 2) for the corruption tests to edit by hand.
const char* const kSmall =
    "format: rhr-skill\n"                                            // 1
    "format_version: 1\n"                                            // 2
    "method: seds\n"                                                 // 3
    "state: [x]\n"                                                   // 4
    "frame: target\n"                                                // 5
    "target: [0]\n"                                                  // 6
    "components: 2\n"                                                // 7
    "priors: [0.25, 0.75]\n"                                         // 8
    "means: [[1, -1], [2, -2]]\n"                                    // 9
    "covariances:\n"                                                 // 10
    "  - [[1, 0.5], [0.5, 1]]\n"                                     // 11
    "  - [[2, 0], [0, 2]]\n"                                         // 12
    "certificate: {max_eigenvalues: [-1, -0.5], certified: true}\n"  // 13
    "metadata: {learner: test}\n";                                   // 14

// kSmall with the line that starts with `key:` (and the indented lines after it)
// replaced by `line`; `line` is appended when there is no such key.
std::string with_line(const std::string& key, const std::string& line) {
  std::string doc = kSmall;
  std::size_t begin = std::string::npos;
  if (doc.compare(0, key.size() + 1, key + ":") == 0) {
    begin = 0;
  } else if (const std::size_t at = doc.find("\n" + key + ":"); at != std::string::npos) {
    begin = at + 1;
  }
  if (begin == std::string::npos) return doc + line + "\n";
  std::size_t end = doc.find('\n', begin);
  while (end + 1 < doc.size() && doc[end + 1] == ' ') end = doc.find('\n', end + 1);
  return doc.replace(begin, end - begin, line);
}

// The message of the SkillDocumentError that reading `text` raises, or a note that none
// (or another exception) was raised.
std::string error_of(const std::string& text) {
  try {
    from_document(text, "spoon.yaml");
  } catch (const SkillDocumentError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("unexpected exception: ") + e.what();
  }
  return "no error";
}

}  // namespace

TEST(SkillDocument, RoundTripIsBitExact) {
  const SkillModel model = make_model();
  const std::string doc = to_document(model);
  EXPECT_EQ(doc.rfind("format: rhr-skill\nformat_version: 1\nmethod: seds\n", 0), 0u) << doc;
  EXPECT_NE(doc.find("components: 3\n"), std::string::npos) << doc;
  EXPECT_NE(doc.find("certified: true"), std::string::npos) << doc;
  EXPECT_NE(doc.find("0.3333333333333333"), std::string::npos) << "shortest exact form";
  const SkillModel back = from_document(doc);
  expect_same_model(model, back);
  EXPECT_TRUE(std::signbit(back.target[1])) << "-0 survives";
  EXPECT_EQ(to_document(back), doc) << "writing is deterministic";
}

TEST(SkillDocument, ReadsTheHandWrittenLayout) {
  const SkillModel m = from_document(kSmall);
  EXPECT_EQ(m.method, "seds");
  EXPECT_EQ(m.state_names, std::vector<std::string>{"x"});
  EXPECT_EQ(m.frame, "target");
  EXPECT_EQ(m.components(), 2u);
  EXPECT_EQ(m.priors[1], 0.75);
  EXPECT_EQ(m.means[1][1], -2.0);
  EXPECT_EQ(m.covariances[0](1, 0), 0.5);
  EXPECT_EQ(m.stability_margins, (std::vector<double>{-1, -0.5}));
  EXPECT_EQ(m.metadata.at("learner"), "test");
  EXPECT_TRUE(rhr::sdk::is_certified(m));
  // certificate and metadata are optional.
  std::string bare = with_line("certificate", "");
  bare.erase(bare.find("metadata:"));
  const SkillModel m2 = from_document(bare);
  EXPECT_TRUE(m2.stability_margins.empty());
  EXPECT_TRUE(m2.metadata.empty());
}

TEST(SkillDocument, CertificationNeedsOneNegativeMarginPerComponent) {
  SkillModel m = make_model();
  EXPECT_TRUE(rhr::sdk::is_certified(m));
  m.stability_margins = {-0.5, 1e-9, -1};
  EXPECT_FALSE(rhr::sdk::is_certified(m));
  EXPECT_NE(to_document(m).find("certified: false"), std::string::npos);
  m.stability_margins = {-0.5, 0.0, -1};
  EXPECT_FALSE(rhr::sdk::is_certified(m)) << "zero is not negative";
  m.stability_margins.clear();
  EXPECT_FALSE(rhr::sdk::is_certified(m));
  EXPECT_TRUE(from_document(to_document(m)).stability_margins.empty());
  m.stability_margins = {-1, -1};
  EXPECT_FALSE(rhr::sdk::is_certified(m)) << "two margins for three components";
}

TEST(SkillDocument, SaveAndLoadThroughAFile) {
  TempDir dir;
  const fs::path file = dir.path() / "spoon.yaml";
  SkillModel model = make_model();
  rhr::sdk::save_skill(model, file);
  expect_same_model(model, rhr::sdk::load_skill(file));

  model.method = "gmr";  // replacing an existing file
  rhr::sdk::save_skill(model, file);
  EXPECT_EQ(rhr::sdk::load_skill(file).method, "gmr");
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    ++entries;
    EXPECT_EQ(e.path().filename(), "spoon.yaml") << "no temporary file is left behind";
  }
  EXPECT_EQ(entries, 1u);
}

TEST(SkillDocument, FileErrorsNameThePath) {
  TempDir dir;
  const fs::path missing = dir.path() / "missing.yaml";
  try {
    rhr::sdk::load_skill(missing);
    FAIL() << "a missing file was read";
  } catch (const SkillDocumentError& e) {
    EXPECT_EQ(std::string(e.what()), missing.string() + ": no such file");
  }
  EXPECT_THROW(rhr::sdk::save_skill(make_model(), dir.path() / "no" / "such" / "dir.yaml"),
               SkillDocumentError);
  EXPECT_FALSE(fs::exists(dir.path() / "no"));

  // 20 MB of text is refused before parsing.
  const fs::path big = dir.path() / "big.yaml";
  {
    std::ofstream out(big, std::ios::binary);
    const std::string line = "metadata_padding_line: 0123456789012345678901234567890123456789\n";
    for (std::size_t written = 0; written < 20'000'000; written += line.size()) out << line;
  }
  try {
    rhr::sdk::load_skill(big);
    FAIL() << "a 20 MB file was read";
  } catch (const SkillDocumentError& e) {
    EXPECT_NE(std::string(e.what()).find(big.string() + ": file is 20000"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("the limit is 16777216 (16 MiB)"), std::string::npos)
        << e.what();
  }
}

TEST(SkillDocument, OversizedTextIsRefusedUnparsed) {
  const std::string text(20 << 20, 'a');
  EXPECT_EQ(error_of(text),
            "spoon.yaml: document is 20971520 bytes; the limit is 16777216 (16 MiB)");
}

TEST(SkillDocument, RefusesWhatItCannotReadBack) {
  SkillModel m = make_model();
  m.covariances[2](0, 0) = -1;
  try {
    to_document(m);
    FAIL() << "a covariance that is not positive definite was written";
  } catch (const SkillDocumentError& e) {
    EXPECT_EQ(std::string(e.what()), "<model>: covariances[2]: not symmetric positive definite");
  }
  m = make_model();
  m.means.pop_back();
  EXPECT_THROW(to_document(m), SkillDocumentError);
  m = make_model();
  m.target[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(to_document(m), SkillDocumentError);
  m = make_model();
  m.method.clear();
  EXPECT_THROW(to_document(m), SkillDocumentError);
}

TEST(SkillDocument, CorruptDocumentsNameTheField) {
  const auto expect_error = [](const std::string& doc, const std::string& message) {
    EXPECT_EQ(error_of(doc), message) << "document:\n" << doc;
  };
  expect_error(with_line("priors", "priors: abc"),
               "spoon.yaml: priors: expected a list of numbers, got 'abc' (line 8, column 9)");
  expect_error(with_line("means", "means: [[1, -1], [2, two]]"),
               "spoon.yaml: means[1][1]: expected a number, got 'two' (line 9, column 22)");
  expect_error(
      with_line("state", "state: {x: 1}"),
      "spoon.yaml: state: expected a list of state names, got a mapping (line 4, column 8)");
  expect_error(with_line("components", "components: two"),
               "spoon.yaml: components: expected a whole number, got 'two' (line 7, column 13)");
  expect_error(with_line("method", "method: [seds]"),
               "spoon.yaml: method: expected a string, got a list (line 3, column 9)");
  expect_error(with_line("target", "target: [0, 0]"),
               "spoon.yaml: target: expected 1 number (one per state), got 2 (line 6, column 9)");
  expect_error(with_line("means", "means: [[1, -1]]"),
               "spoon.yaml: means: expected 2 means (one per component), got 1 (line 9, column 8)");
  expect_error(with_line("covariances", "covariances: [[[1, 0.5], [0.5, 1]], [[1, 2], [2, 1]]]"),
               "spoon.yaml: covariances[1]: not symmetric positive definite");
  expect_error(with_line("covariances", "covariances: [[[1, 0.5], [0.5, 1]], [[2, 0.1], [0, 2]]]"),
               "spoon.yaml: covariances[1]: not symmetric: (0,1) is 0.1 but (1,0) is 0");
  expect_error(with_line("covariances", "covariances: [[[1, 0.5], [0.5, 1]], [[2, 0], [0]]]"),
               "spoon.yaml: covariances[1][1]: expected 2 numbers, got 1 (line 10, column 46)");
  expect_error(with_line("priors", "priors: [0.25, 0.7]"),
               "spoon.yaml: priors: sum to 0.95, not 1");
  expect_error(with_line("priors", "priors: [1.25, -0.25]"),
               "spoon.yaml: priors[1]: a prior cannot be negative (-0.25)");
  expect_error(with_line("priors", "priors: [.inf, 0]"),
               "spoon.yaml: priors[0]: '.inf' is not a finite number (line 8, column 10)");
  expect_error(with_line("priors", "priors: [nan, 0]"),
               "spoon.yaml: priors[0]: 'nan' is not a finite number (line 8, column 10)");
  expect_error(
      with_line("priors", "priors: [1e999, 0]"),
      "spoon.yaml: priors[0]: '1e999' is outside the range of a double (line 8, column 10)");
  expect_error(with_line("colour", "colour: blue"),
               "spoon.yaml: unknown key 'colour' (line 15, column 1)");
  expect_error(with_line("means", ""), "spoon.yaml: means: missing");
  expect_error(with_line("format", "format: rhr-graph"),
               "spoon.yaml: format: expected 'rhr-skill', got 'rhr-graph' (line 1, column 9)");
  expect_error(with_line("format", ""),
               "spoon.yaml: format: missing (this is not a skill document)");
  expect_error(with_line("format_version", "format_version: 0"),
               "spoon.yaml: format_version: expected 1 to 1, got 0 (line 2, column 17)");
  expect_error(with_line("certificate", "certificate: {max_eigenvalues: [-1]}"),
               "spoon.yaml: certificate.max_eigenvalues: expected 2 numbers (one per component) or "
               "none, got 1 (line 13, column 32)");
  expect_error(
      with_line("certificate", "certificate: {max_eigenvalues: [-1, 0.5], certified: true}"),
      "spoon.yaml: certificate.certified: is true, but the max_eigenvalues are not all "
      "negative (line 13, column 54)");
  expect_error(with_line("metadata", "metadata: {learner: [a, b]}"),
               "spoon.yaml: metadata.learner: expected a string, got a list (line 14, column 21)");
  expect_error(with_line("frame", "frame: target\nframe: world"),
               "spoon.yaml: key 'frame' appears twice (line 6, column 1)");
  expect_error(std::string(kSmall) + "---\n" + kSmall,
               "spoon.yaml: holds more than one YAML document; a skill is exactly one");
}

TEST(SkillDocument, ANewerFormatIsNamedBeforeItsUnknownKeys) {
  const std::string newer = with_line("format_version", "format_version: 2") + "hologram: [1, 2]\n";
  EXPECT_EQ(error_of(newer), "spoon.yaml: format_version 2 is newer than this rhr reads (1)");
}

TEST(SkillDocument, TruncatedDocumentsAreRefusedCleanly) {
  const std::string doc = to_document(make_model());
  // Cut inside a flow list: a syntax error with its place.
  const std::size_t in_list = doc.find("covariances:") + 40;
  const std::string message = error_of(doc.substr(0, in_list));
  EXPECT_EQ(message.rfind("spoon.yaml:", 0), 0u) << message;
  EXPECT_NE(message.find(": not valid YAML: "), std::string::npos) << message;
  // Cut at a line end inside the covariances: a shape error naming them.
  const std::size_t at_line = doc.find('\n', doc.find("covariances:") + 60);
  EXPECT_NE(error_of(doc.substr(0, at_line + 1)).find("spoon.yaml: covariances"),
            std::string::npos);
  // Every cut gives a SkillDocumentError or, once the required fields are complete (up
  // to the ']' that closes the covariances), a model.
  const std::size_t complete_from = doc.find("certificate:") - 1;
  for (std::size_t n = 0; n < doc.size(); ++n) {
    const std::string error = error_of(doc.substr(0, n));
    if (n < complete_from) {
      EXPECT_EQ(error.rfind("spoon.yaml", 0), 0u) << "cut at " << n << ": " << error;
    } else {
      EXPECT_TRUE(error == "no error" || error.rfind("spoon.yaml", 0) == 0)
          << "cut at " << n << ": " << error;
    }
  }
}

TEST(SkillDocument, GarbageIsRefusedWithoutCrashing) {
  EXPECT_EQ(error_of(""), "spoon.yaml: the document is empty");
  EXPECT_EQ(error_of(" \n\t\n"), "spoon.yaml: the document is empty");
  EXPECT_EQ(error_of(std::string("format: rhr-skill\n\0\x01\x02", 21)),
            "spoon.yaml:2:1: not a text document (control byte 0x00)");
  EXPECT_EQ(error_of("[1, 2]"),
            "spoon.yaml: expected a mapping of fields, got a list (line 1, column 1)");
  EXPECT_EQ(error_of(std::string(5000, '[')),
            "spoon.yaml:1:65: nesting is too deep: more than 64 levels");
  // Inputs that hang some yaml-cpp versions' parsers (LoadAll on ",", the scanner on "{:").
  EXPECT_EQ(error_of(","),
            "spoon.yaml: expected a mapping of fields, got nothing (line 1, column 1)");
  EXPECT_EQ(error_of("{:").rfind("spoon.yaml:1:2: not valid YAML: ", 0), 0u);
  EXPECT_EQ(error_of("[:").rfind("spoon.yaml:1:2: not valid YAML: ", 0), 0u);
  // Random bytes, with and without control bytes: always a SkillDocumentError.
  std::mt19937 rng(7);
  for (int round = 0; round < 200; ++round) {
    std::string bytes(1 + rng() % 512, '\0');
    for (char& c : bytes) {
      c = static_cast<char>(round % 2 ? 0x80 + rng() % 0x80 : 0x20 + rng() % 0x5f);
    }
    const std::string error = error_of(bytes);
    EXPECT_EQ(error.rfind("spoon.yaml", 0), 0u) << "round " << round << ": " << error;
  }
}

TEST(SkillDocument, AliasesCannotMultiplyTheWork) {
  // 300 states: one covariance needs 360000 numbers, which the ~2 KB text can only reach by
  // repeating one aliased row.
  std::string names;
  std::string zeros;
  std::string row;
  for (int i = 0; i < 300; ++i) {
    names += (i ? ", s" : "s") + std::to_string(i);
    zeros += i ? ",0" : "0";
  }
  for (int i = 0; i < 600; ++i) row += i ? ",1" : "1";
  std::string rows;
  for (int i = 0; i < 600; ++i) rows += i ? ", *r" : "*r";
  const std::string doc = "format: rhr-skill\nformat_version: 1\nmethod: seds\nstate: [" + names +
                          "]\nframe: f\ntarget: [" + zeros + "]\ncomponents: 1\npriors: [1]\n" +
                          "means: [&r [" + row + "]]\ncovariances: [[" + rows + "]]\n";
  EXPECT_EQ(error_of(doc),
            "spoon.yaml: covariances[0]: refers to more numbers than the document holds (YAML "
            "aliases are not supported) (line 10, column 15)");
}

TEST(SkillDocument, EveryLayoutOfTheSameModelReadsTheSame) {
  // Written documents take the reader's fast path when nothing in them needs full YAML;
  // the same model with comments, anchors, quotes or other layouts goes through yaml-cpp.
  SkillModel model = make_model();
  model.metadata = {
      {"learner", "seds_gmm:learner 1.0.0"}, {"certificate", "none: plain GMR"}, {"demos", "7"}};
  const std::string doc = to_document(model);
  expect_same_model(model, from_document(doc));
  const SkillModel small = from_document(kSmall);
  for (const std::string& variant : {
           std::string(kSmall) + "# a comment\n",
           "\n\n" + std::string(kSmall) + "\n  \n",
           with_line("means", "means:\n  - [1, -1]\n  - [2, -2]"),
           with_line("means", "means:\n- [1, -1]\n- [2, -2]"),
           with_line("means", "means: [&m [1, -1], [2, -2]]"),
           with_line("means", "means: [[1, -1], ['2', \"-2\"]]"),
           with_line("means", "means: [[1, -1],\n  [2, -2]]"),
           with_line("metadata", "metadata:\n  learner: test"),
           with_line("metadata", "metadata: {\"learner\": \"test\"}"),
           with_line("covariances",
                     "covariances:\n  -\n    - [1, 0.5]\n    - [0.5, 1]\n  - - [2, 0]\n"
                     "    - [0, 2]"),
       }) {
    expect_same_model(small, from_document(variant));
  }
  // Values yaml-cpp reads as null stay errors.
  EXPECT_EQ(error_of(with_line("method", "method: null")),
            "spoon.yaml: method: expected a string, got nothing (line 3, column 9)");
  EXPECT_EQ(error_of(with_line("method", "method:")),
            "spoon.yaml: method: expected a string, got nothing (line 4, column 1)");
}

namespace {

// 200,000 nested flow collections, a few hundred KB: the fast reader once recursed once per
// level and overflowed the stack (of the robot too, for a strategy stored so); now the
// document is refused with an error that names it.
// Found by the fuzz target: a metadata value with bytes that are not UTF-8 was read, then
// written with U+FFFD in their place, so the model changed on its way through a file.
TEST(SkillDocument, TextThatIsNotUtf8IsRefusedBothWays) {
  EXPECT_EQ(error_of(with_line("metadata", "metadata: {note: \"stabil\x8e\x8by\"}")),
            "spoon.yaml:14:25: not a text document (invalid UTF-8, byte 0x8e)");
  EXPECT_EQ(error_of(with_line("frame", "frame: \xc0\xaf")),
            "spoon.yaml:5:8: not a text document (invalid UTF-8, byte 0xc0)");
  SkillModel m = make_model();
  m.metadata["note"] = "stabil\x8e\x8by";
  try {
    to_document(m);
    FAIL() << "written";
  } catch (const SkillDocumentError& e) {
    EXPECT_EQ(std::string(e.what()), "<model>: metadata.note: not valid UTF-8 (byte 0x8e at 6)");
  }
  m = make_model();
  m.state_names[0] = "\xff";
  EXPECT_THROW(to_document(m), SkillDocumentError);
  // Characters written as escapes are text like any other, and survive.
  const SkillModel escaped = from_document(with_line("frame", "frame: \"caf\\u00e9 \\x8e\""));
  EXPECT_EQ(escaped.frame, "caf\xc3\xa9 \xc2\x8e");
  EXPECT_EQ(from_document(to_document(escaped)).frame, escaped.frame);
}

TEST(SkillDocument, DeepNestingIsAnErrorNotACrash) {
  struct Case {
    const char* open;
    const char* place;  // of the 64th opener, at depth 65
  };
  for (const Case& c : {Case{"[", "2:70"}, Case{"{a: ", "2:259"}, Case{"- ", "3:129"}}) {
    SCOPED_TRACE(c.open);
    std::string text = "rhr_skill: 1\ntask: ";
    if (std::string(c.open) == "- ") text += "\n  ";
    for (int i = 0; i < 200000; ++i) text += c.open;
    EXPECT_EQ(error_of(text + "\n"),
              std::string("spoon.yaml:") + c.place + ": nesting is too deep: more than 64 levels");
  }
  // Aliases that would build a tree deeper than the text, or one without end.
  std::string chain = "format: rhr-skill\na0: &a0 [1]\n";
  for (int i = 1; i <= 8; ++i) {
    chain += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [[[[[[[[[[*a" +
             std::to_string(i - 1) + "]]]]]]]]]]\n";
  }
  EXPECT_NE(error_of(chain).find("spoon.yaml:9:"), std::string::npos) << error_of(chain);
  EXPECT_EQ(error_of("format: rhr-skill\nmetadata: &m {a: *m}\n"),
            "spoon.yaml:2:18: alias '*m' is inside the node it names (a cycle)");
  // Nesting within the limit is still read: a parameter 40 lists deep.
  std::string ok = "rhr_skill: 1\ntask: ";
  for (int i = 0; i < 40; ++i) ok += "[";
  ok += "1";
  for (int i = 0; i < 40; ++i) ok += "]";
  const std::string message = error_of(ok + "\n");
  EXPECT_EQ(message.find("unexpected exception"), std::string::npos) << message;
}

}  // namespace
