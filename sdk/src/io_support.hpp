#pragma once
// Helpers shared by the SDK's file formats (skill documents, demonstration CSV): exact
// number text, bounded reads and crash-safe writes. Internal to librhr_sdk.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <string_view>
#include <system_error>

#include "rhr/sdk/paths.hpp"

namespace rhr::sdk::detail {

/// The shortest text that reads back as exactly `v` (std::to_chars round-trip form);
/// locale independent, unlike printf.
inline std::string format_double(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// Outcome of parse_double().
enum class NumberParse { Ok, NotANumber, NotFinite, OutOfRange };

/// Parses all of `text` (surrounding blanks allowed, a leading '+' allowed) as a double,
/// rounding correctly. Infinities and NaNs (also YAML's .inf / .nan) are NotFinite,
/// numbers too large or too small for a double OutOfRange, anything else NotANumber.
inline NumberParse parse_double(std::string_view text, double& out) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  if (text.empty()) return NumberParse::NotANumber;
  std::string_view body = text;
  if (body.front() == '+' || body.front() == '-') body.remove_prefix(1);
  if (body.size() == 4 && body[0] == '.') {
    // YAML's spellings: .inf .Inf .INF .nan .NaN .NAN
    std::string lower(body.substr(1));
    for (char& c : lower) c = static_cast<char>(c | 0x20);
    if (lower == "inf" || lower == "nan") return NumberParse::NotFinite;
  }
  // std::from_chars takes no '+'; drop it only before a digit or point, so "+-1" stays
  // invalid.
  if (text.size() > 1 && text.front() == '+' &&
      (text[1] == '.' || (text[1] >= '0' && text[1] <= '9'))) {
    text.remove_prefix(1);
  }
  double v = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (r.ec == std::errc::result_out_of_range && r.ptr == end) return NumberParse::OutOfRange;
  if (r.ec != std::errc() || r.ptr != end) return NumberParse::NotANumber;
  if (!std::isfinite(v)) return NumberParse::NotFinite;
  out = v;
  return NumberParse::Ok;
}

/// Parses all of `text` (surrounding blanks allowed) as a whole number of type Int.
template <class Int>
bool parse_integer(std::string_view text, Int& out) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  if (text.size() > 1 && text.front() == '+' && text[1] >= '0' && text[1] <= '9') {
    text.remove_prefix(1);
  }
  if (text.empty()) return false;
  Int v{};
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (r.ec != std::errc() || r.ptr != end) return false;
  out = v;
  return true;
}

/// `text` made safe and short for an error message: control bytes become '?', and it is
/// cut to `max` characters.
inline std::string printable(std::string_view text, std::size_t max = 40) {
  std::string out;
  for (char c : text.substr(0, max)) {
    const auto u = static_cast<unsigned char>(c);
    out += (u < 0x20 || u == 0x7f) ? '?' : c;
  }
  if (text.size() > max) out += "...";
  return out;
}

/// Checks that `path` is a regular file of at most `limit` bytes, without opening it
/// (sdk::data_file_problem; `limit_text` is what the message calls the limit, which
/// byte_size_text() also gives). Returns an empty string if so, otherwise the reason.
inline std::string check_input_file(const std::filesystem::path& path, std::size_t limit,
                                    const char* limit_text) {
  (void)limit_text;
  return data_file_problem(path, limit);
}

/// Reads the whole file at `path` into `out` (sdk::read_data_file: a FIFO or a device is
/// refused without blocking). Returns an empty string on success, otherwise the reason.
inline std::string read_file_limited(const std::filesystem::path& path, std::size_t limit,
                                     const char* limit_text, std::string& out) {
  (void)limit_text;
  try {
    out = read_data_file(path, limit);
  } catch (const DataFileError& e) {
    // The callers put the path in front themselves.
    const std::string what = e.what(), prefix = path.string() + ": ";
    return what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what;
  }
  return {};
}

/// Replaces the file at `path` with `content` so that a crash at any moment leaves the
/// old file or the new one: the text goes to a temporary file in the same directory,
/// which is flushed to disk and renamed over `path`. Returns an empty string on success,
/// otherwise the reason.
inline std::string write_file_atomically(const std::filesystem::path& path,
                                         const std::string& content) {
  namespace fs = std::filesystem;
  if (path.filename().empty()) return "not a file name";
  const fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  static std::atomic<unsigned> counter{0};
  std::random_device rd;
  const fs::path tmp =
      dir / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
             std::to_string(counter++) + "-" + std::to_string(rd()));
  const auto sys_error = [](const char* what) {
    return std::string(what) + ": " + std::strerror(errno);
  };

  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) return sys_error("cannot create a temporary file");
  std::string error;
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0 && error.empty()) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno != EINTR) error = sys_error("cannot write");
      continue;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (error.empty() && ::fsync(fd) != 0) error = sys_error("cannot flush to disk");
  if (::close(fd) != 0 && error.empty()) error = sys_error("cannot write");
  if (error.empty() && ::rename(tmp.c_str(), path.c_str()) != 0) {
    error = sys_error("cannot replace the file");
  }
  if (!error.empty()) {
    ::unlink(tmp.c_str());
    return error;
  }
  // Make the rename itself durable; a failure here loses nothing already written.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return {};
}

}  // namespace rhr::sdk::detail
