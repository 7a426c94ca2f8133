#include "rhr/sdk/skill_io.hpp"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include "io_support.hpp"
#include "rhr/sdk/input_limits.hpp"
#include "skill_reader.hpp"
#include "utf8.hpp"

namespace rhr::sdk {
namespace {

namespace fs = std::filesystem;

constexpr double kPriorSumTolerance = 1e-6;
constexpr double kSymmetryTolerance = 1e-9;  // relative to the matrix's largest entry
constexpr const char* kModelSource = "<model>";

[[noreturn]] void fail(const std::string& source, const std::string& field,
                       const std::string& why) {
  throw SkillDocumentError(source + ": " + (field.empty() ? std::string() : field + ": ") + why);
}

std::string indexed(const std::string& field, std::size_t i) {
  return field + "[" + std::to_string(i) + "]";
}

// A noun for counts in messages: "1 number", "4 numbers".
struct Noun {
  const char* one;
  const char* many;
};
constexpr Noun kNumbers{"number", "numbers"};
constexpr Noun kNames{"state name", "state names"};
constexpr Noun kMeans{"mean", "means"};
constexpr Noun kMatrices{"matrix", "matrices"};
constexpr Noun kRows{"row", "rows"};

std::string count(std::size_t n, const Noun& noun) {
  return std::to_string(n) + " " + (n == 1 ? noun.one : noun.many);
}

// ---------------------------------------------------------------------------------------
// Checks shared by writing and reading: what a well-formed SkillModel is.

void check_finite(const Eigen::Ref<const Eigen::MatrixXd>& m, const std::string& source,
                  const std::string& field) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      if (std::isfinite(m(r, c))) continue;
      std::string at = indexed(field, static_cast<std::size_t>(r));
      if (m.cols() > 1) at = indexed(at, static_cast<std::size_t>(c));
      fail(source, at, "not a finite number (" + detail::format_double(m(r, c)) + ")");
    }
  }
}

void check_covariance(const Eigen::MatrixXd& c, const std::string& source,
                      const std::string& field) {
  const double scale = c.cwiseAbs().maxCoeff();
  for (Eigen::Index i = 0; i < c.rows(); ++i) {
    for (Eigen::Index j = i + 1; j < c.cols(); ++j) {
      if (std::abs(c(i, j) - c(j, i)) > kSymmetryTolerance * scale) {
        fail(source, field,
             "not symmetric: (" + std::to_string(i) + "," + std::to_string(j) + ") is " +
                 detail::format_double(c(i, j)) + " but (" + std::to_string(j) + "," +
                 std::to_string(i) + ") is " + detail::format_double(c(j, i)));
      }
    }
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(c);
  if (llt.info() != Eigen::Success) fail(source, field, "not symmetric positive definite");
}

// Text that is not UTF-8 would not survive a write: YAML writers replace such bytes.
void check_text(const std::string& text, const std::string& source, const std::string& field) {
  const std::size_t at = detail::first_invalid_utf8(text);
  if (at == std::string::npos) return;
  char hex[8];
  std::snprintf(hex, sizeof hex, "%02x", static_cast<unsigned char>(text[at]));
  fail(source, field,
       std::string("not valid UTF-8 (byte 0x") + hex + " at " + std::to_string(at) + ")");
}

void check_model(const SkillModel& m, const std::string& source) {
  if (m.method.empty()) fail(source, "method", "must name the learning method");
  check_text(m.method, source, "method");
  check_text(m.frame, source, "frame");
  for (const auto& [key, value] : m.metadata) {
    check_text(key, source, "metadata");
    check_text(value, source, "metadata." + detail::printable(key));
  }
  const std::size_t d = m.dimension();
  if (d == 0) fail(source, "state", "must name at least one state");
  std::set<std::string> seen;
  for (std::size_t i = 0; i < d; ++i) {
    const std::string& name = m.state_names[i];
    if (name.empty()) fail(source, indexed("state", i), "a state name cannot be empty");
    check_text(name, source, indexed("state", i));
    if (!seen.insert(name).second) {
      fail(source, indexed("state", i), "state '" + name + "' is named twice");
    }
  }
  const auto di = static_cast<Eigen::Index>(d);
  if (m.target.size() != di) {
    fail(source, "target",
         "expected " + count(d, kNumbers) + " (one per state), got " +
             std::to_string(m.target.size()));
  }
  check_finite(m.target, source, "target");

  const std::size_t k = m.components();
  if (k == 0) fail(source, "priors", "a model needs at least one component");
  check_finite(m.priors, source, "priors");
  for (std::size_t i = 0; i < k; ++i) {
    if (m.priors[static_cast<Eigen::Index>(i)] < 0) {
      fail(source, indexed("priors", i),
           "a prior cannot be negative (" +
               detail::format_double(m.priors[static_cast<Eigen::Index>(i)]) + ")");
    }
  }
  const double sum = m.priors.sum();
  if (!(std::abs(sum - 1.0) <= kPriorSumTolerance)) {
    fail(source, "priors", "sum to " + detail::format_double(sum) + ", not 1");
  }

  if (m.means.size() != k) {
    fail(source, "means",
         "expected " + count(k, kMeans) + " (one per component), got " +
             std::to_string(m.means.size()));
  }
  if (m.covariances.size() != k) {
    fail(source, "covariances",
         "expected " + count(k, kMatrices) + " (one per component), got " +
             std::to_string(m.covariances.size()));
  }
  for (std::size_t i = 0; i < k; ++i) {
    const std::string field = indexed("means", i);
    if (m.means[i].size() != 2 * di) {
      fail(source, field,
           "expected " + count(2 * d, kNumbers) + " (state and velocity), got " +
               std::to_string(m.means[i].size()));
    }
    check_finite(m.means[i], source, field);
  }
  for (std::size_t i = 0; i < k; ++i) {
    const std::string field = indexed("covariances", i);
    const Eigen::MatrixXd& c = m.covariances[i];
    if (c.rows() != 2 * di || c.cols() != 2 * di) {
      fail(source, field,
           "expected " + std::to_string(2 * d) + " x " + std::to_string(2 * d) + ", got " +
               std::to_string(c.rows()) + " x " + std::to_string(c.cols()));
    }
    check_finite(c, source, field);
    check_covariance(c, source, field);
  }

  const std::vector<double>& margins = m.stability_margins;
  if (!margins.empty() && margins.size() != k) {
    fail(source, "certificate.max_eigenvalues",
         "expected " + count(k, kNumbers) + " (one per component) or none, got " +
             std::to_string(margins.size()));
  }
  for (std::size_t i = 0; i < margins.size(); ++i) {
    if (!std::isfinite(margins[i])) {
      fail(source, indexed("certificate.max_eigenvalues", i),
           "not a finite number (" + detail::format_double(margins[i]) + ")");
    }
  }
}

// ---------------------------------------------------------------------------------------
// Reading: typed access to YAML nodes with messages that name the field and the place.

template <class Node>
std::string describe(const Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) return "'" + detail::printable(n.Scalar()) + "'";
  if (n.IsSequence()) return "a list";
  return "a mapping";
}

// One key of a mapping, with the key's node for messages that point at it.
template <class Node>
struct Entry {
  std::string key;
  Node key_node;
  Node value;
};
template <class Node>
using Entries = std::vector<Entry<Node>>;

template <class Node>
const Node* find_entry(const Entries<Node>& entries, const std::string& key) {
  for (const Entry<Node>& entry : entries) {
    if (entry.key == key) return &entry.value;
  }
  return nullptr;
}

template <class Node>
class Reader {
 public:
  // `budget` bounds the numbers read: each takes at least one byte of an honest document,
  // so only aliases can exceed it, and through them a small text could demand gigabytes.
  Reader(std::string source, std::size_t budget) : source_(std::move(source)), budget_(budget) {}

  const std::string& source() const { return source_; }

  [[noreturn]] void fail_at(const Node& n, const std::string& field, const std::string& why) const {
    std::string where;
    if (n.IsDefined()) {
      const auto m = n.Mark();
      if (m.line >= 0) {
        where = " (line " + std::to_string(m.line + 1) + ", column " +
                std::to_string(m.column + 1) + ")";
      }
    }
    fail(source_, field, why + where);
  }

  std::string text(const Node& n, const std::string& field) const {
    if (!n.IsScalar()) fail_at(n, field, "expected a string, got " + describe(n));
    return std::string(n.Scalar());
  }

  double number(const Node& n, const std::string& field) const {
    if (!n.IsScalar()) fail_at(n, field, "expected a number, got " + describe(n));
    double v = 0;
    switch (detail::parse_double(n.Scalar(), v)) {
      case detail::NumberParse::Ok:
        return v;
      case detail::NumberParse::NotFinite:
        fail_at(n, field, describe(n) + " is not a finite number");
      case detail::NumberParse::OutOfRange:
        fail_at(n, field, describe(n) + " is outside the range of a double");
      case detail::NumberParse::NotANumber:
        break;
    }
    fail_at(n, field, "expected a number, got " + describe(n));
  }

  long long integer(const Node& n, const std::string& field) const {
    long long v = 0;
    if (!n.IsScalar() || !detail::parse_integer(n.Scalar(), v)) {
      fail_at(n, field, "expected a whole number, got " + describe(n));
    }
    return v;
  }

  bool boolean(const Node& n, const std::string& field) const {
    if (n.IsScalar()) {
      if (n.Scalar() == "true") return true;
      if (n.Scalar() == "false") return false;
    }
    fail_at(n, field, "expected true or false, got " + describe(n));
  }

  // The length of a list of `what`; `expected` is its required length, or kAny.
  static constexpr std::size_t kAny = static_cast<std::size_t>(-1);
  std::size_t list(const Node& n, const std::string& field, const Noun& what,
                   std::size_t expected = kAny, const std::string& note = "") const {
    if (!n.IsSequence()) {
      fail_at(n, field, std::string("expected a list of ") + what.many + ", got " + describe(n));
    }
    if (expected != kAny && n.size() != expected) {
      fail_at(n, field,
              "expected " + count(expected, what) + note + ", got " + std::to_string(n.size()));
    }
    return n.size();
  }

  Eigen::VectorXd vector(const Node& n, const std::string& field, std::size_t expected,
                         const std::string& note = "") {
    list(n, field, kNumbers, expected, note);
    spend(expected, n, field);
    Eigen::VectorXd v(static_cast<Eigen::Index>(expected));
    for (std::size_t i = 0; i < expected; ++i) {
      v[static_cast<Eigen::Index>(i)] = number(n[i], indexed(field, i));
    }
    return v;
  }

  Eigen::MatrixXd matrix(const Node& n, const std::string& field, std::size_t size) {
    list(n, field, kRows, size, " (2 x dimension)");
    spend(size * size, n, field);  // before allocating what the text may not hold
    Eigen::MatrixXd m(static_cast<Eigen::Index>(size), static_cast<Eigen::Index>(size));
    for (std::size_t r = 0; r < size; ++r) {
      const std::string row_field = indexed(field, r);
      const Node row = n[r];
      list(row, row_field, kNumbers, size);
      for (std::size_t c = 0; c < size; ++c) {
        m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
            number(row[c], indexed(row_field, c));
      }
    }
    return m;
  }

  // The entries of a mapping in document order, refusing non-string and repeated keys.
  Entries<Node> entries(const Node& n, const std::string& field) const {
    if (!n.IsMap()) {
      fail_at(n, field,
              (field.empty() ? "expected a mapping of fields, got " : "expected a mapping, got ") +
                  describe(n));
    }
    Entries<Node> out;
    std::set<std::string> seen;
    for (const auto& kv : n) {
      const std::string key = text(kv.first, field.empty() ? "key" : field + " key");
      if (!seen.insert(key).second) {
        fail_at(kv.first, field, "key '" + detail::printable(key) + "' appears twice");
      }
      out.push_back({key, kv.first, kv.second});
    }
    return out;
  }

 private:
  void spend(std::size_t values, const Node& n, const std::string& field) {
    if (values > budget_) {
      fail_at(n, field,
              "refers to more numbers than the document holds (YAML aliases are not supported)");
    }
    budget_ -= values;
  }

  std::string source_;
  std::size_t budget_;
};

// The first byte that no YAML text contains (C0 controls other than tab, LF, CR; DEL).
std::size_t find_control_byte(const std::string& text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f) return i;
  }
  return std::string::npos;
}

std::string line_column(const std::string& text, std::size_t at) {
  const auto begin = text.begin();
  const auto line = 1 + std::count(begin, begin + static_cast<std::ptrdiff_t>(at), '\n');
  const std::size_t line_start = at == 0 ? std::string::npos : text.rfind('\n', at - 1);
  const std::size_t column = line_start == std::string::npos ? at + 1 : at - line_start;
  return std::to_string(line) + ":" + std::to_string(column);
}

SkillDocumentError yaml_error(const std::string& source, const YAML::Exception& e) {
  std::string where = source;
  if (e.mark.line >= 0) {
    where += ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1);
  }
  // yaml-cpp reports its nesting guard as "bad file"; say what happened.
  const bool too_deep = dynamic_cast<const YAML::DeepRecursion*>(&e) != nullptr;
  return SkillDocumentError(
      where + ": not valid YAML: " + (too_deep ? std::string("nested too deeply") : e.msg));
}

// Parse events are ignored: only the number of documents matters.
class DocumentCounter : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

// 1 or 2 (meaning "more than one"); the bound keeps clear of the same yaml-cpp loop.
std::size_t count_documents(const std::string& text) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  DocumentCounter counter;
  std::size_t n = 0;
  while (n < 2 && parser.HandleNextDocument(counter)) ++n;
  return n;
}

const std::vector<std::string>& top_level_keys() {
  static const std::vector<std::string> keys = {
      "format",     "format_version", "method", "state",       "frame",       "target",
      "components", "priors",         "means",  "covariances", "certificate", "metadata"};
  return keys;
}

template <class Node>
SkillModel parse(const Node& root, Reader<Node>& in) {
  const Entries<Node> top = in.entries(root, "");
  const auto find = [&](const std::string& key) { return find_entry(top, key); };
  const auto require = [&](const std::string& key) -> const Node& {
    const Node* n = find(key);
    if (!n) fail(in.source(), key, "missing");
    return *n;
  };

  // Format and version first: a newer document may legitimately have keys unknown here.
  const Node* format = find("format");
  if (!format) fail(in.source(), "format", "missing (this is not a skill document)");
  if (!format->IsScalar() || format->Scalar() != kSkillFormat) {
    in.fail_at(*format, "format",
               std::string("expected '") + kSkillFormat + "', got " + describe(*format));
  }
  const Node& version_node = require("format_version");
  const long long version = in.integer(version_node, "format_version");
  if (version > kSkillFormatVersion) {
    fail(in.source(), "",
         "format_version " + std::to_string(version) + " is newer than this rhr reads (" +
             std::to_string(kSkillFormatVersion) + ")");
  }
  if (version < 1) {
    in.fail_at(version_node, "format_version",
               "expected 1 to " + std::to_string(kSkillFormatVersion) + ", got " +
                   std::to_string(version));
  }
  const auto& known = top_level_keys();
  for (const Entry<Node>& e : top) {
    if (std::find(known.begin(), known.end(), e.key) == known.end()) {
      in.fail_at(e.key_node, "", "unknown key '" + detail::printable(e.key) + "'");
    }
  }

  SkillModel m;
  m.method = in.text(require("method"), "method");
  const Node state = require("state");
  const std::size_t d = in.list(state, "state", kNames);
  if (d == 0) in.fail_at(state, "state", "must name at least one state");
  for (std::size_t i = 0; i < d; ++i) {
    m.state_names.push_back(in.text(state[i], indexed("state", i)));
  }
  m.frame = in.text(require("frame"), "frame");
  m.target = in.vector(require("target"), "target", d, " (one per state)");

  const Node components = require("components");
  const long long k_value = in.integer(components, "components");
  if (k_value < 1) {
    in.fail_at(components, "components",
               "a model needs at least one component, got " + std::to_string(k_value));
  }
  const Node priors = require("priors");
  // Compare before converting: `components` alone must not size an allocation.
  if (static_cast<unsigned long long>(k_value) != in.list(priors, "priors", kNumbers)) {
    in.fail_at(priors, "priors",
               "expected " + count(static_cast<std::size_t>(k_value), kNumbers) +
                   " (one per component), got " + std::to_string(priors.size()));
  }
  const auto k = static_cast<std::size_t>(k_value);
  m.priors = in.vector(priors, "priors", k, " (one per component)");

  const Node means = require("means");
  in.list(means, "means", kMeans, k, " (one per component)");
  for (std::size_t i = 0; i < k; ++i) {
    m.means.push_back(in.vector(means[i], indexed("means", i), 2 * d, " (state and velocity)"));
  }
  const Node covariances = require("covariances");
  in.list(covariances, "covariances", kMatrices, k, " (one per component)");
  for (std::size_t i = 0; i < k; ++i) {
    m.covariances.push_back(in.matrix(covariances[i], indexed("covariances", i), 2 * d));
  }

  if (const Node* cert = find("certificate")) {
    const Entries<Node> fields = in.entries(*cert, "certificate");
    for (const Entry<Node>& e : fields) {
      if (e.key != "max_eigenvalues" && e.key != "certified") {
        in.fail_at(e.key_node, "certificate", "unknown key '" + detail::printable(e.key) + "'");
      }
    }
    const std::string field = "certificate.max_eigenvalues";
    const Node* eigen = find_entry(fields, "max_eigenvalues");
    if (!eigen) fail(in.source(), field, "missing");
    const std::size_t n = in.list(*eigen, field, kNumbers);
    if (n != 0 && n != k) {
      in.fail_at(*eigen, field,
                 "expected " + count(k, kNumbers) + " (one per component) or none, got " +
                     std::to_string(n));
    }
    const Eigen::VectorXd margins = in.vector(*eigen, field, n);
    m.stability_margins.assign(margins.data(), margins.data() + margins.size());
    if (const Node* certified = find_entry(fields, "certified")) {
      // The flag is derived; a disagreement means the document was edited or is corrupt.
      const bool claimed = in.boolean(*certified, "certificate.certified");
      if (claimed != is_certified(m)) {
        in.fail_at(*certified, "certificate.certified",
                   claimed ? "is true, but the max_eigenvalues are not all negative"
                           : "is false, but the max_eigenvalues certify the model");
      }
    }
  }

  if (const Node* meta = find("metadata")) {
    for (const Entry<Node>& e : in.entries(*meta, "metadata")) {
      m.metadata[e.key] = in.text(e.value, "metadata." + detail::printable(e.key));
    }
  }

  check_model(m, in.source());
  return m;
}

void emit_numbers(YAML::Emitter& out, const Eigen::Ref<const Eigen::VectorXd>& v) {
  out << YAML::Flow << YAML::BeginSeq;
  for (Eigen::Index i = 0; i < v.size(); ++i) out << detail::format_double(v[i]);
  out << YAML::EndSeq;
}

}  // namespace

bool is_certified(const SkillModel& model) {
  const auto& margins = model.stability_margins;
  return !margins.empty() && margins.size() == model.components() &&
         std::all_of(margins.begin(), margins.end(), [](double m) { return m < 0; });
}

std::string to_document(const SkillModel& model) {
  check_model(model, kModelSource);
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << kSkillFormat;
  out << YAML::Key << "format_version" << YAML::Value << kSkillFormatVersion;
  out << YAML::Key << "method" << YAML::Value << model.method;
  out << YAML::Key << "state" << YAML::Value << YAML::Flow << model.state_names;
  out << YAML::Key << "frame" << YAML::Value << model.frame;
  out << YAML::Key << "target" << YAML::Value;
  emit_numbers(out, model.target);
  out << YAML::Key << "components" << YAML::Value << model.components();
  out << YAML::Key << "priors" << YAML::Value;
  emit_numbers(out, model.priors);
  out << YAML::Key << "means" << YAML::Value << YAML::BeginSeq;
  for (const auto& mean : model.means) emit_numbers(out, mean);
  out << YAML::EndSeq;
  out << YAML::Key << "covariances" << YAML::Value << YAML::BeginSeq;
  for (const auto& cov : model.covariances) {
    out << YAML::BeginSeq;
    for (Eigen::Index r = 0; r < cov.rows(); ++r) emit_numbers(out, cov.row(r).transpose());
    out << YAML::EndSeq;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "certificate" << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "max_eigenvalues" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double m : model.stability_margins) out << detail::format_double(m);
  out << YAML::EndSeq;
  out << YAML::Key << "certified" << YAML::Value << is_certified(model);
  out << YAML::EndMap;
  out << YAML::Key << "metadata" << YAML::Value << YAML::BeginMap;
  for (const auto& [key, value] : model.metadata) out << YAML::Key << key << YAML::Value << value;
  out << YAML::EndMap;
  out << YAML::EndMap;
  if (!out.good()) fail(kModelSource, "", "cannot be written as YAML: " + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

SkillModel from_document(const std::string& text, const std::string& source) {
  if (text.size() > kMaxSkillDocumentBytes) {
    fail(source, "",
         "document is " + std::to_string(text.size()) + " bytes; the limit is " +
             std::to_string(kMaxSkillDocumentBytes) + " (16 MiB)");
  }
  if (const std::size_t at = find_control_byte(text); at != std::string::npos) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "%02x", static_cast<unsigned char>(text[at]));
    throw SkillDocumentError(source + ":" + line_column(text, at) +
                             ": not a text document (control byte 0x" + hex + ")");
  }
  if (const std::size_t at = detail::first_invalid_utf8(text); at != std::string::npos) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "%02x", static_cast<unsigned char>(text[at]));
    throw SkillDocumentError(source + ":" + line_column(text, at) +
                             ": not a text document (invalid UTF-8, byte 0x" + hex + ")");
  }
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    fail(source, "", "the document is empty");
  }
  // The fast path first; whatever it does not cover, and every error, goes through
  // yaml-cpp, whose messages name the places.
  detail::FastTree tree;
  if (const std::optional<std::uint32_t> fast_root = detail::read_fast_tree(text, tree)) {
    try {
      Reader<detail::FastNode> in(source, text.size());
      return parse(detail::FastNode(&tree, *fast_root), in);
    } catch (const SkillDocumentError&) {
    }
  }
  // The fast reader stops at kMaxInputDepth too; yaml-cpp recurses once per level.
  if (const auto problem = check_yaml_nesting(text)) throw SkillDocumentError(problem->str(source));
  YAML::Node root;
  try {
    // Not YAML::LoadAll: in yaml-cpp 0.7 it can loop forever on malformed input like ",".
    root = YAML::Load(text);
    if (root.IsMap() && count_documents(text) > 1) {
      fail(source, "", "holds more than one YAML document; a skill is exactly one");
    }
  } catch (const YAML::Exception& e) {
    throw yaml_error(source, e);
  }
  Reader<YAML::Node> in(source, text.size());
  try {
    return parse(root, in);
  } catch (const YAML::Exception& e) {
    // Only a bug here could raise one; still refuse the document rather than crash.
    fail(source, "", std::string("cannot be read: ") + e.what());
  }
}

void save_skill(const SkillModel& model, const fs::path& path) {
  const std::string text = to_document(model);
  if (const std::string error = detail::write_file_atomically(path, text); !error.empty()) {
    fail(path.string(), "", error);
  }
}

SkillModel load_skill(const fs::path& path) {
  std::string text;
  const std::string error = detail::read_file_limited(path, kMaxSkillDocumentBytes, "16 MiB", text);
  if (!error.empty()) fail(path.string(), "", error);
  return from_document(text, path.string());
}

}  // namespace rhr::sdk
