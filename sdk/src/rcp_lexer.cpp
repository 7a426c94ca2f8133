// The RCP codec's words: names, keywords, numbers, verbs and the MOVE rules, shared by
// the parser and the formatter, and the readers rcp.hpp exports.
#include "rcp_lexer.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace rhr::sdk::rcp {

namespace detail {

std::string upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = to_upper(c);
  return out;
}

bool is_keyword(std::string_view s) {
  if (s.empty() || s.size() > kMaxKeyword || !is_alpha(s[0])) return false;
  for (char c : s) {
    if (!is_alpha(c) && !is_digit(c) && c != '_') return false;
  }
  return true;
}

std::size_t first_bad_byte(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    if (is_control(s[i])) return i;
    const std::size_t n = utf8_length(s, i);
    if (n == 0) return i;
    i += n;
  }
  return std::string_view::npos;
}

std::string hex_byte(char c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(c)));
  return buf;
}

std::string quoted(std::string_view token) { return "'" + sanitize(token, 40) + "'"; }

std::optional<Number> parse_decimal(std::string_view t) {
  if (t.empty() || t.size() > kMaxNumber) return std::nullopt;
  std::size_t i = t[0] == '-' ? 1 : 0;
  const std::size_t int_begin = i;
  while (i < t.size() && is_digit(t[i])) ++i;
  if (i == int_begin) return std::nullopt;
  int decimals = 0;
  if (i < t.size() && t[i] == '.') {
    const std::size_t frac_begin = ++i;
    while (i < t.size() && is_digit(t[i])) ++i;
    if (i == frac_begin) return std::nullopt;
    decimals = static_cast<int>(i - frac_begin);
    if (decimals > kMaxDecimals) return std::nullopt;
  }
  if (i != t.size()) return std::nullopt;
  double v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v, std::chars_format::fixed);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)) {
    return std::nullopt;
  }
  return Number{v, decimals};
}

std::optional<std::uint64_t> parse_id(std::string_view t) {
  if (t.empty() || t.size() > 20) return std::nullopt;
  for (char c : t) {
    if (!is_digit(c)) return std::nullopt;
  }
  std::uint64_t v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size()) return std::nullopt;
  return v;
}

std::optional<Verb> verb_from_word(std::string_view w) {
  for (const auto& [name, verb] : kVerbs) {
    if (iequals(name, w)) return verb;
  }
  return std::nullopt;
}

namespace {

const std::array<MoveRule, 3> kMoveRules = {{
    {"WALKING",
     {"FORWARD", "BACKWARD", "", ""},
     "STEPS",
     1000,
     true,
     "usage: MOVE WALKING FORWARD|BACKWARD <count> STEPS",
     "direction must be FORWARD or BACKWARD",
     "count must be a whole number of steps in [0, 1000]"},
    {"TURNING",
     {"LEFT", "RIGHT", "", ""},
     "DEGREES",
     360,
     false,
     "usage: MOVE TURNING LEFT|RIGHT <count> DEGREES",
     "direction must be LEFT or RIGHT",
     "count must be a number of degrees in [0, 360]"},
    {"HEAD",
     {"UP", "DOWN", "LEFT", "RIGHT"},
     "DEGREES",
     360,
     false,
     "usage: MOVE HEAD UP|DOWN|LEFT|RIGHT <count> DEGREES",
     "direction must be UP, DOWN, LEFT or RIGHT",
     "count must be a number of degrees in [0, 360]"},
}};

}  // namespace

const MoveRule* move_rule(std::string_view type) {
  for (const auto& r : kMoveRules) {
    if (iequals(r.type, type)) return &r;
  }
  return nullptr;
}

bool direction_allowed(const MoveRule& r, std::string_view d) {
  for (auto a : r.directions) {
    if (!a.empty() && iequals(a, d)) return true;
  }
  return false;
}

bool count_allowed(const MoveRule* r, double count) {
  if (!(count >= 0)) return false;
  if (!r) return count <= kMaxOpenCount;
  return count <= r->max_count && (!r->whole || std::floor(count) == count);
}

}  // namespace detail

bool is_name(std::string_view text) { return detail::is_name(text); }

std::optional<double> parse_number(std::string_view text) {
  const std::optional<Number> number = detail::parse_decimal(text);
  if (!number) return std::nullopt;
  return number->value;
}

std::string sanitize(std::string_view text, std::size_t max_bytes) {
  std::string out;
  out.reserve(std::min(text.size(), max_bytes));
  for (std::size_t i = 0; i < text.size();) {
    std::size_t n = detail::is_control(text[i]) ? 0 : detail::utf8_length(text, i);
    if (text[i] == '\t') n = 0;  // a tab inside quotes would read as a separator
    const std::size_t take = n == 0 ? 1 : n;
    if (out.size() + take > max_bytes) break;
    if (n == 0) {
      out += '?';
    } else {
      out.append(text.substr(i, n));
    }
    i += take;
  }
  std::size_t b = 0;
  while (b < out.size() && out[b] == ' ') ++b;
  std::size_t e = out.size();
  while (e > b && out[e - 1] == ' ') --e;
  return out.substr(b, e - b);
}

}  // namespace rhr::sdk::rcp
