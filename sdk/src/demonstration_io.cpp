#include "rhr/sdk/demonstration_io.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "io_support.hpp"

namespace rhr::sdk {
namespace {

namespace fs = std::filesystem;

constexpr const char* kDemoColumn = "demo";
constexpr const char* kTimeColumn = "t";

[[noreturn]] void fail(const std::string& file, const std::string& why) {
  throw DemonstrationFileError(file + ": " + why);
}

[[noreturn]] void fail(const std::string& file, std::size_t line, const std::string& why) {
  throw DemonstrationFileError(file + ":" + std::to_string(line) + ": " + why);
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Splits a line at commas into `cells` (reused between lines to spare allocations).
void split(std::string_view line, std::vector<std::string_view>& cells) {
  cells.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      cells.push_back(trim(line.substr(start)));
      return;
    }
    cells.push_back(trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

// The header's columns for a message, shortened when the "header" is really garbage.
std::string list_columns(const std::vector<std::string>& header) {
  constexpr std::size_t kMaxListed = 30;
  std::string out;
  for (std::size_t i = 0; i < header.size() && i < kMaxListed; ++i) {
    out += (i ? ", " : "") + detail::printable(header[i]);
  }
  if (header.size() > kMaxListed) {
    out += ", ... (" + std::to_string(header.size()) + " columns)";
  }
  return out;
}

// Samples of one demo as read, in file order.
struct Accumulator {
  int id = 0;
  std::size_t first_line = 0;
  std::size_t last_line = 0;
  std::vector<double> time;
  std::vector<double> position;  // sample-major: D values per sample
  std::vector<double> velocity;
};

void check_request(const std::vector<std::string>& state_columns,
                   const std::vector<std::string>& velocity_columns) {
  if (state_columns.empty()) {
    throw std::invalid_argument("read_demonstrations: name at least one state column");
  }
  if (!velocity_columns.empty() && velocity_columns.size() != state_columns.size()) {
    throw std::invalid_argument("read_demonstrations: " + std::to_string(state_columns.size()) +
                                " state columns but " + std::to_string(velocity_columns.size()) +
                                " velocity columns");
  }
  std::set<std::string> seen;
  for (const auto* names : {&state_columns, &velocity_columns}) {
    for (const std::string& name : *names) {
      if (!seen.insert(name).second) {
        throw std::invalid_argument("read_demonstrations: column '" + name +
                                    "' is requested twice");
      }
    }
  }
}

// One numeric cell; throws naming the line and column.
double cell_number(std::string_view cell, const std::string& file, std::size_t line,
                   const std::string& column) {
  double v = 0;
  const detail::NumberParse result = detail::parse_double(cell, v);
  if (result == detail::NumberParse::Ok) return v;
  std::string why = "column '" + column + "': ";
  const std::string quoted = "'" + detail::printable(cell) + "'";
  switch (result) {
    case detail::NumberParse::NotFinite:
      why += quoted + " is not a finite number";
      break;
    case detail::NumberParse::OutOfRange:
      why += quoted + " is outside the range of a double";
      break;
    default:
      why += cell.empty() ? std::string("the cell is empty") : quoted + " is not a number";
      break;
  }
  fail(file, line, why);
}

// A column name that the writer can put in a header and the reader gets back unchanged.
std::string name_problem(const std::string& name) {
  if (name.empty()) return "is empty";
  if (name.find_first_of(",\"\r\n") != std::string::npos) {
    return "holds a comma, quote or line break";
  }
  if (trim(name).size() != name.size()) return "begins or ends with a blank";
  if (name == kDemoColumn || name == kTimeColumn) return "is reserved for the demo id or time";
  return {};
}

// Why demo `d` (D states) cannot be read back or resampled; empty when it is sound.
std::string demo_problem(const Demonstration& d, Eigen::Index dim) {
  const Eigen::Index n = d.time_s.size();
  const auto shape = [](const Eigen::MatrixXd& m) {
    return std::to_string(m.rows()) + " x " + std::to_string(m.cols());
  };
  if (n < 2) return "has " + std::to_string(n) + " samples; at least 2 are needed";
  if (d.position.rows() != dim || d.position.cols() != n) {
    return "position is " + shape(d.position) + ", expected " + std::to_string(dim) + " x " +
           std::to_string(n);
  }
  if (d.velocity.size() != 0 && (d.velocity.rows() != dim || d.velocity.cols() != n)) {
    return "velocity is " + shape(d.velocity) + ", expected " + std::to_string(dim) + " x " +
           std::to_string(n) + " or empty";
  }
  if (!d.time_s.allFinite()) return "a time is not finite";
  for (Eigen::Index i = 1; i < n; ++i) {
    if (!(d.time_s[i] > d.time_s[i - 1])) {
      return "time does not increase at sample " + std::to_string(i) + " (" +
             detail::format_double(d.time_s[i - 1]) + " then " +
             detail::format_double(d.time_s[i]) + ")";
    }
  }
  if (!d.position.allFinite()) return "a position is not finite";
  if (!d.velocity.allFinite()) return "a velocity is not finite";
  return {};
}

}  // namespace

DemonstrationSet read_demonstrations(const fs::path& path,
                                     const std::vector<std::string>& state_columns,
                                     const std::vector<std::string>& velocity_columns) {
  check_request(state_columns, velocity_columns);
  const std::string file = path.string();
  if (const std::string error =
          detail::check_input_file(path, kMaxDemonstrationFileBytes, "256 MiB");
      !error.empty()) {
    fail(file, error);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(file, "cannot open for reading");

  std::string text;
  std::size_t line_no = 0;
  std::size_t bytes = 0;
  // The next line without its line end; false at the end of the file.
  const auto next_line = [&]() {
    if (!std::getline(in, text)) return false;
    ++line_no;
    bytes += text.size() + 1;
    if (bytes > kMaxDemonstrationFileBytes + 1)
      fail(file, "file grew beyond 256 MiB while being read");
    if (!text.empty() && text.back() == '\r') text.pop_back();
    return true;
  };

  // Header: the first line that is not blank, without a UTF-8 byte order mark.
  std::vector<std::string_view> cells;
  bool have_header = false;
  while (!have_header && next_line()) {
    if (line_no == 1 && text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
    have_header = !trim(text).empty();
  }
  if (in.bad()) fail(file, "read error");
  if (!have_header) fail(file, "the file is empty; expected a header line");
  const std::size_t header_line = line_no;
  split(text, cells);
  const std::vector<std::string> header(cells.begin(), cells.end());

  const auto column = [&](const std::string& name) {
    std::size_t found = header.size();
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] != name) continue;
      if (found != header.size()) {
        fail(file, header_line,
             "column '" + name + "' appears twice (columns " + std::to_string(found + 1) + " and " +
                 std::to_string(i + 1) + ")");
      }
      found = i;
    }
    if (found == header.size()) {
      fail(file, header_line,
           "no column '" + detail::printable(name) + "'; the header has: " + list_columns(header));
    }
    return found;
  };
  const std::size_t demo_col = column(kDemoColumn);
  const std::size_t time_col = column(kTimeColumn);
  std::vector<std::size_t> state_cols;
  std::vector<std::size_t> velocity_cols;
  for (const auto& name : state_columns) state_cols.push_back(column(name));
  for (const auto& name : velocity_columns) velocity_cols.push_back(column(name));
  const std::size_t dim = state_cols.size();

  std::vector<Accumulator> demos;
  std::unordered_map<int, std::size_t> index_of;  // demo id -> position in `demos`
  while (next_line()) {
    if (trim(text).empty()) continue;
    split(text, cells);
    if (cells.size() != header.size()) {
      fail(file, line_no,
           std::to_string(cells.size()) + " cells, but the header has " +
               std::to_string(header.size()) + " columns");
    }
    int id = 0;
    if (!detail::parse_integer(cells[demo_col], id)) {
      fail(file, line_no,
           std::string("column 'demo': '") + detail::printable(cells[demo_col]) +
               "' is not an integer demo id");
    }
    const double t = cell_number(cells[time_col], file, line_no, kTimeColumn);
    auto [it, added] = index_of.emplace(id, demos.size());
    if (added) {
      demos.emplace_back();
      demos.back().id = id;
      demos.back().first_line = line_no;
    }
    Accumulator& demo = demos[it->second];
    if (!demo.time.empty() && !(t > demo.time.back())) {
      fail(file, line_no,
           "demo " + std::to_string(id) + ": t = " + detail::format_double(t) +
               " does not increase (line " + std::to_string(demo.last_line) +
               " has t = " + detail::format_double(demo.time.back()) + ")");
    }
    demo.time.push_back(t);
    demo.last_line = line_no;
    for (std::size_t j = 0; j < dim; ++j) {
      demo.position.push_back(cell_number(cells[state_cols[j]], file, line_no, state_columns[j]));
    }
    for (std::size_t j = 0; j < velocity_cols.size(); ++j) {
      demo.velocity.push_back(
          cell_number(cells[velocity_cols[j]], file, line_no, velocity_columns[j]));
    }
  }
  if (in.bad()) fail(file, "read error");
  if (demos.empty()) {
    fail(file, "no data rows after the header (line " + std::to_string(header_line) + ")");
  }

  DemonstrationSet set;
  set.state_names = state_columns;
  for (const Accumulator& a : demos) {
    if (a.time.size() < 2) {
      fail(file, a.first_line,
           "demo " + std::to_string(a.id) + " has only 1 sample; at least 2 are needed");
    }
    const auto n = static_cast<Eigen::Index>(a.time.size());
    const auto d = static_cast<Eigen::Index>(dim);
    Demonstration demo;
    demo.id = a.id;
    demo.time_s = Eigen::Map<const Eigen::VectorXd>(a.time.data(), n);
    // Samples were stored one after another, which is column-major D x N.
    demo.position = Eigen::Map<const Eigen::MatrixXd>(a.position.data(), d, n);
    if (!a.velocity.empty()) {
      demo.velocity = Eigen::Map<const Eigen::MatrixXd>(a.velocity.data(), d, n);
    }
    set.demos.push_back(std::move(demo));
  }
  return set;
}

void write_demonstrations(const DemonstrationSet& set, const fs::path& path) {
  const std::string file = path.string();
  const std::size_t dim = set.state_names.size();
  if (dim == 0) fail(file, "the set names no states");
  if (set.demos.empty()) fail(file, "the set has no demos");
  const bool with_velocity = set.demos.front().velocity.size() != 0;

  std::vector<std::string> columns = {kDemoColumn, kTimeColumn};
  for (const auto& name : set.state_names) columns.push_back(name);
  if (with_velocity) {
    for (const auto& name : set.state_names) columns.push_back("v" + name);
  }
  std::set<std::string> seen = {kDemoColumn, kTimeColumn};
  for (std::size_t i = 2; i < columns.size(); ++i) {
    if (const std::string problem = name_problem(columns[i]); !problem.empty()) {
      fail(file, "column name '" + detail::printable(columns[i]) + "' " + problem);
    }
    if (!seen.insert(columns[i]).second) {
      fail(file, "column name '" + columns[i] + "' would appear twice");
    }
  }

  std::set<int> ids;
  for (const Demonstration& d : set.demos) {
    const std::string which = "demo " + std::to_string(d.id) + ": ";
    if (!ids.insert(d.id).second) fail(file, which + "the id is used by another demo");
    const std::string problem = demo_problem(d, static_cast<Eigen::Index>(dim));
    if (!problem.empty()) fail(file, which + problem);
    if ((d.velocity.size() != 0) != with_velocity) {
      fail(file, which + (with_velocity ? "has no velocity, but the first demo has"
                                        : "has velocity, but the first demo has none"));
    }
  }

  std::string text;
  for (std::size_t i = 0; i < columns.size(); ++i) text += (i ? "," : "") + columns[i];
  text += '\n';
  for (const Demonstration& d : set.demos) {
    const std::string id = std::to_string(d.id);
    for (Eigen::Index s = 0; s < d.time_s.size(); ++s) {
      text += id;
      text += ',';
      text += detail::format_double(d.time_s[s]);
      for (Eigen::Index j = 0; j < d.position.rows(); ++j) {
        text += ',';
        text += detail::format_double(d.position(j, s));
      }
      for (Eigen::Index j = 0; j < d.velocity.rows(); ++j) {
        text += ',';
        text += detail::format_double(d.velocity(j, s));
      }
      text += '\n';
    }
  }
  if (const std::string error = detail::write_file_atomically(path, text); !error.empty()) {
    fail(file, error);
  }
}

DemonstrationSet resample(const DemonstrationSet& set, std::size_t points) {
  if (points < 2) {
    throw std::invalid_argument("resample: need at least 2 points, got " + std::to_string(points));
  }
  const auto dim = static_cast<Eigen::Index>(set.state_names.size());
  const auto m = static_cast<Eigen::Index>(points);
  DemonstrationSet out;
  out.state_names = set.state_names;
  out.frame = set.frame;
  for (const Demonstration& d : set.demos) {
    if (const std::string problem = demo_problem(d, dim); !problem.empty()) {
      throw std::invalid_argument("resample: demo " + std::to_string(d.id) + ": " + problem);
    }
    const bool with_velocity = d.velocity.size() != 0;
    const Eigen::Index n = d.time_s.size();
    const double t0 = d.time_s[0];
    const double t1 = d.time_s[n - 1];
    Demonstration r;
    r.id = d.id;
    r.time_s.resize(m);
    r.position.resize(dim, m);
    if (with_velocity) r.velocity.resize(dim, m);
    Eigen::Index j = 0;  // segment [j, j+1] holding the current time; times only grow
    for (Eigen::Index i = 0; i < m; ++i) {
      const double t =
          i == m - 1 ? t1 : t0 + (t1 - t0) * (static_cast<double>(i) / static_cast<double>(m - 1));
      while (j < n - 2 && d.time_s[j + 1] <= t) ++j;
      const double w = std::clamp((t - d.time_s[j]) / (d.time_s[j + 1] - d.time_s[j]), 0.0, 1.0);
      r.time_s[i] = t;
      // Exact at the ends: w is 0 or 1 there, and the formulas reproduce the sample.
      if (w == 1.0) {
        r.position.col(i) = d.position.col(j + 1);
        if (with_velocity) r.velocity.col(i) = d.velocity.col(j + 1);
      } else {
        r.position.col(i) = d.position.col(j) + w * (d.position.col(j + 1) - d.position.col(j));
        if (with_velocity) {
          r.velocity.col(i) = d.velocity.col(j) + w * (d.velocity.col(j + 1) - d.velocity.col(j));
        }
      }
    }
    out.demos.push_back(std::move(r));
  }
  return out;
}

}  // namespace rhr::sdk
