// The RCP codec: a hand-written single-pass parser (no regex, no allocation beyond the
// command's own strings) and its inverse. Only the standard library, so the fuzz target
// can build this file alone.
#include "rhr/sdk/rcp.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <type_traits>

namespace rhr::sdk::rcp {

namespace {

bool is_wsp(char c) { return c == ' ' || c == '\t'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_alpha(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
char to_upper(char c) { return c >= 'a' && c <= 'z' ? static_cast<char>(c - 'a' + 'A') : c; }

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (to_upper(a[i]) != to_upper(b[i])) return false;
  }
  return true;
}

std::string upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = to_upper(c);
  return out;
}

bool is_name_char(char c) {
  return is_alpha(c) || is_digit(c) || c == '_' || c == '-' || c == '.' || c == ':' || c == '/' ||
         c == '@';
}

bool is_name(std::string_view s) {
  if (s.empty() || s.size() > kMaxName) return false;
  for (char c : s) {
    if (!is_name_char(c)) return false;
  }
  return true;
}

bool is_keyword(std::string_view s) {
  if (s.empty() || s.size() > kMaxKeyword || !is_alpha(s[0])) return false;
  for (char c : s) {
    if (!is_alpha(c) && !is_digit(c) && c != '_') return false;
  }
  return true;
}

// Length of the well-formed UTF-8 sequence at s[i], 0 when it is not one (overlong forms
// and surrogates included).
std::size_t utf8_length(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[i + k]); };
  const auto cont = [&](std::size_t k) { return i + k < s.size() && (b(k) & 0xC0) == 0x80; };
  const unsigned char c = b(0);
  if (c < 0x80) return 1;
  if (c >= 0xC2 && c <= 0xDF) return cont(1) ? 2 : 0;
  if (c >= 0xE0 && c <= 0xEF) {
    if (!cont(1) || !cont(2)) return 0;
    if (c == 0xE0 && b(1) < 0xA0) return 0;   // overlong
    if (c == 0xED && b(1) >= 0xA0) return 0;  // surrogate
    return 3;
  }
  if (c >= 0xF0 && c <= 0xF4) {
    if (!cont(1) || !cont(2) || !cont(3)) return 0;
    if (c == 0xF0 && b(1) < 0x90) return 0;   // overlong
    if (c == 0xF4 && b(1) >= 0x90) return 0;  // beyond U+10FFFF
    return 4;
  }
  return 0;
}

bool is_control(char c) {
  const auto u = static_cast<unsigned char>(c);
  return (u < 0x20 && c != '\t') || u == 0x7F;
}

// Index of the first byte that no RCP line may hold (controls other than tab, invalid
// UTF-8), or npos.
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

ParseError error(int code, std::size_t column, std::string message) {
  return ParseError{code, column, std::move(message)};
}

// Walks one line: words separated by blanks, plus the few punctuation marks of the
// grammar ( ) [ ] , which also end a name.
class Cursor {
 public:
  explicit Cursor(std::string_view s) : s_(s) {}

  void skip_ws() {
    while (i_ < s_.size() && is_wsp(s_[i_])) ++i_;
  }
  bool at_end() {
    skip_ws();
    return i_ >= s_.size();
  }
  /// 1-based column of the next unread byte (after blanks).
  std::size_t column() {
    skip_ws();
    return i_ + 1;
  }
  char peek() {
    skip_ws();
    return i_ < s_.size() ? s_[i_] : '\0';
  }
  /// The next run of non-blank bytes; empty at the end.
  std::string_view word() {
    skip_ws();
    const std::size_t b = i_;
    while (i_ < s_.size() && !is_wsp(s_[i_])) ++i_;
    return s_.substr(b, i_ - b);
  }
  std::string_view peek_word() {
    const std::size_t saved = i_;
    const std::string_view w = word();
    i_ = saved;
    return w;
  }
  /// Everything left, without the blanks around it.
  std::string_view rest() {
    skip_ws();
    std::size_t e = s_.size();
    while (e > i_ && is_wsp(s_[e - 1])) --e;
    const std::string_view r = s_.substr(i_, e - i_);
    i_ = s_.size();
    return r;
  }
  bool eat(char c) {
    skip_ws();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  /// The longest run of name characters here (blanks skipped first).
  std::string_view name_run() {
    skip_ws();
    const std::size_t b = i_;
    while (i_ < s_.size() && is_name_char(s_[i_])) ++i_;
    return s_.substr(b, i_ - b);
  }
  /// Case-insensitive keyword `k` here, ended by anything but a name character.
  bool eat_keyword_prefix(std::string_view k) {
    skip_ws();
    if (s_.size() - i_ < k.size() || !iequals(s_.substr(i_, k.size()), k)) return false;
    const std::size_t after = i_ + k.size();
    if (after < s_.size() && is_name_char(s_[after])) return false;
    i_ = after;
    return true;
  }

 private:
  std::string_view s_;
  std::size_t i_ = 0;
};

const char* const kNameRule = "(letters, digits and _-.:/@, at most 128 bytes)";

// ---- numbers ---------------------------------------------------------------------------

constexpr int kMaxDecimals = 30;

// `["-"] 1*DIGIT ["." 1*DIGIT]`, at most kMaxNumber characters and kMaxDecimals decimals
// (what format writes back).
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

// 1*20DIGIT that fits 64 bits.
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

void append_number(std::string& out, const Number& number) {
  const double v = number.value;
  char buf[400];
  if (number.decimals >= 0) {
    const auto r =
        std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, number.decimals);
    out.append(buf, static_cast<std::size_t>(r.ptr - buf));
    return;
  }
  auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed);
  std::size_t n = r.ec == std::errc() ? static_cast<std::size_t>(r.ptr - buf) : sizeof buf;
  if (n > kMaxNumber) {
    // Only magnitudes far below a micrometre get here: keep what fits.
    const int int_digits = v == 0 ? 1 : std::max(1, static_cast<int>(std::log10(std::abs(v))) + 1);
    const int precision =
        std::max(0, static_cast<int>(kMaxNumber) - int_digits - 2 - (std::signbit(v) ? 1 : 0));
    r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, precision);
    n = static_cast<std::size_t>(r.ptr - buf);
    const std::string_view s(buf, n);
    if (s.find('.') != std::string_view::npos) {
      while (n > 0 && buf[n - 1] == '0') --n;
      if (n > 0 && buf[n - 1] == '.') --n;
    }
  }
  out.append(buf, n);
}

// ---- MOVE: the seed's three movement types, checked; any other keyword open ------------

struct MoveRule {
  std::string_view type;
  std::array<std::string_view, 4> directions;  // empty entries unused
  std::string_view unit;
  double max_count;
  bool whole;
  const char* usage;
  const char* direction_message;
  const char* count_message;
};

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
constexpr double kMaxOpenCount = 1e6;
const char* const kMoveUsage = "usage: MOVE <movement_type> <direction> <count> <unit>";
const char* const kOpenCountMessage = "count must be a number in [0, 1000000]";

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

// ---- the sub-parsers -------------------------------------------------------------------

// Parses `OBJECT(<id>)` (blanks allowed around the parentheses), then the end of line.
std::variant<std::string, ParseError> object_ref(Cursor& c, const char* usage) {
  if (!c.eat_keyword_prefix("OBJECT")) return error(code::kSyntax, c.column(), usage);
  if (!c.eat('(')) {
    return error(code::kSyntax, c.column(), "expected '(' after OBJECT; " + std::string(usage));
  }
  const std::size_t col = c.column();
  const std::string_view id = c.name_run();
  if (id.empty()) return error(code::kSyntax, col, "expected an object id; " + std::string(usage));
  if (id.size() > kMaxName) {
    return error(code::kBadArgument, col, "object id is longer than 128 bytes");
  }
  if (!c.eat(')')) {
    return error(code::kSyntax, c.column(),
                 "expected ')' after the object id; " + std::string(usage));
  }
  if (!c.at_end()) return error(code::kSyntax, c.column(), usage);
  return std::string(id);
}

// `[a, b, ...]` (brackets required when `brackets`, else optional); an empty list only
// when `allow_empty`.
std::variant<std::vector<std::string>, ParseError> name_list(Cursor& c, bool brackets,
                                                             bool allow_empty, const char* what,
                                                             const char* usage) {
  std::vector<std::string> out;
  const bool open = c.eat('[');
  if (brackets && !open) return error(code::kSyntax, c.column(), usage);
  if (open && c.eat(']')) {
    if (!allow_empty) {
      return error(code::kSyntax, c.column() - 1, std::string("expected at least one ") + what);
    }
    if (!c.at_end()) return error(code::kSyntax, c.column(), usage);
    return out;
  }
  for (;;) {
    const std::size_t col = c.column();
    const std::string_view n = c.name_run();
    if (n.empty()) {
      if (c.at_end()) return error(code::kSyntax, col, std::string("expected a ") + what);
      return error(
          code::kSyntax, col,
          std::string("expected a ") + what + ", found '" + sanitize(c.peek_word(), 20) + "'");
    }
    if (n.size() > kMaxName) {
      return error(code::kBadArgument, col, std::string(what) + " is longer than 128 bytes");
    }
    out.emplace_back(n);
    if (c.eat(',')) continue;
    if (open) {
      if (!c.eat(']')) return error(code::kSyntax, c.column(), "expected ',' or ']'");
    }
    break;
  }
  if (!c.at_end()) return error(code::kSyntax, c.column(), usage);
  return out;
}

template <class T>
bool failed(const std::variant<T, ParseError>& v) {
  return v.index() == 1;
}

ParseResult parse_connect(Cursor& c) {
  const char* usage = "usage: CONNECT <profile> [<user> <password>]";
  const std::size_t col = c.column();
  const std::string_view profile = c.word();
  if (profile.empty()) return error(code::kSyntax, c.column(), usage);
  if (!is_name(profile)) {
    return error(code::kBadArgument, col,
                 "profile " + quoted(profile) + " is not a name " + kNameRule);
  }
  if (c.at_end()) return Command{Connect{std::string(profile), {}, {}}};
  const std::size_t user_col = c.column();
  const std::string_view user = c.word();
  // The password is free text, so a password is never echoed in an error.
  const std::string_view password = c.rest();
  if (password.empty()) return error(code::kSyntax, c.column(), usage);
  if (!is_name(user)) {
    return error(code::kBadArgument, user_col,
                 "user " + quoted(user) + " is not a name " + kNameRule);
  }
  return Command{Connect{std::string(profile), std::string(user), std::string(password)}};
}

template <class T>
ParseResult parse_bare(Cursor& c, const char* usage) {
  if (!c.at_end()) return error(code::kSyntax, c.column(), usage);
  return Command{T{}};
}

ParseResult parse_control(Cursor& c) {
  const char* usage = "usage: CONTROL BEGIN | CONTROL END";
  const std::size_t col = c.column();
  const std::string_view w = c.word();
  if (!c.at_end()) return error(code::kSyntax, c.column(), usage);
  if (iequals(w, "BEGIN")) return Command{ControlBegin{}};
  if (iequals(w, "END")) return Command{ControlEnd{}};
  return error(code::kSyntax, col, usage);
}

ParseResult parse_move(Cursor& c) {
  std::array<std::string_view, 4> w;
  std::array<std::size_t, 4> col{};
  for (std::size_t k = 0; k < 4; ++k) {
    col[k] = c.column();
    w[k] = c.word();
  }
  const MoveRule* rule = move_rule(w[0]);
  const char* usage = rule ? rule->usage : kMoveUsage;
  if (w[3].empty() || !c.at_end()) return error(code::kSyntax, c.column(), usage);
  if (!is_keyword(w[0])) {
    return error(code::kSyntax, col[0], "movement type " + quoted(w[0]) + " is not a keyword");
  }
  if (rule ? !direction_allowed(*rule, w[1]) : !is_keyword(w[1])) {
    return error(
        code::kSyntax, col[1],
        rule ? rule->direction_message : "direction " + quoted(w[1]) + " is not a keyword");
  }
  const auto count = parse_decimal(w[2]);
  if (!count || !count_allowed(rule, count->value)) {
    return error(code::kBadArgument, col[2], rule ? rule->count_message : kOpenCountMessage);
  }
  if (rule ? !iequals(w[3], rule->unit) : !is_keyword(w[3])) {
    return error(code::kSyntax, col[3], usage);
  }
  return Command{Move{upper(w[0]), upper(w[1]), *count, upper(w[3])}};
}

ParseResult parse_direct(Cursor& c) {
  const std::string_view text = c.rest();
  if (text.empty()) return error(code::kSyntax, c.column(), "usage: DIRECT <command>");
  return Command{Direct{std::string(text)}};
}

ParseResult parse_query(Cursor& c) {
  const char* usage = "usage: QUERY POSITION | QUERY SENSOR [labels] | QUERY PARAM <name>";
  const std::size_t col = c.column();
  const std::string_view what = c.word();
  if (iequals(what, "POSITION")) {
    if (!c.at_end()) return error(code::kSyntax, c.column(), usage);
    return Command{QueryPosition{}};
  }
  if (iequals(what, "PARAM")) {
    const std::size_t ncol = c.column();
    const std::string_view name = c.word();
    if (name.empty() || !c.at_end()) return error(code::kSyntax, c.column(), usage);
    if (!is_name(name)) {
      return error(code::kBadArgument, ncol,
                   "parameter " + quoted(name) + " is not a name " + kNameRule);
    }
    return Command{QueryParam{std::string(name)}};
  }
  if (iequals(what, "SENSOR")) {
    QuerySensor q;
    if (c.at_end()) return Command{q};
    auto labels = name_list(c, false, true, "sensor label", usage);
    if (failed(labels)) return std::get<ParseError>(labels);
    q.labels = std::move(std::get<0>(labels));
    return Command{std::move(q)};
  }
  return error(code::kSyntax, col, usage);
}

// `<name> <text>` as in SET, PARAM and NOTIFY STATE.
template <class T>
ParseResult parse_name_text(Cursor& c, const char* usage, const char* what) {
  const std::size_t col = c.column();
  const std::string_view name = c.word();
  const std::string_view value = c.rest();
  if (name.empty() || value.empty()) return error(code::kSyntax, c.column(), usage);
  if (!is_name(name)) {
    return error(code::kBadArgument, col,
                 std::string(what) + " " + quoted(name) + " is not a name " + kNameRule);
  }
  return Command{T{std::string(name), std::string(value)}};
}

// `<label> *(SP word)` as in SENSOR and NOTIFY SENSOR.
template <class T>
ParseResult parse_label_words(Cursor& c, const char* usage) {
  const std::size_t col = c.column();
  const std::string_view label = c.word();
  if (label.empty()) return error(code::kSyntax, col, usage);
  if (!is_name(label)) {
    return error(code::kBadArgument, col, "sensor label " + quoted(label) + " is not a name");
  }
  T out{std::string(label), {}};
  while (!c.at_end()) out.values.emplace_back(c.word());
  return Command{std::move(out)};
}

// Reads `n` coordinates, each within ±kMaxCoordinate.
bool coordinates(Cursor& c, std::size_t n, Number* out, ParseError* err, const char* usage,
                 const char* const* names, std::size_t* last_column = nullptr) {
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t col = c.column();
    if (last_column) *last_column = col;
    const std::string_view w = c.word();
    if (w.empty()) {
      *err = error(code::kSyntax, col, usage);
      return false;
    }
    const auto v = parse_decimal(w);
    if (!v || std::abs(v->value) > kMaxCoordinate) {
      *err = error(code::kBadArgument, col,
                   std::string(names[k]) + " must be a decimal number in [-1e9, 1e9]");
      return false;
    }
    out[k] = *v;
  }
  if (!c.at_end()) {
    *err = error(code::kSyntax, c.column(), usage);
    return false;
  }
  return true;
}

ParseResult parse_position(Cursor& c) {
  const char* usage = "usage: POSITION <x> <y> <confidence>";
  static const char* const names[] = {"x", "y", "confidence"};
  Number v[3];
  ParseError err;
  std::size_t col = 1;
  if (!coordinates(c, 3, v, &err, usage, names, &col)) return err;
  if (!(v[2].value >= 0 && v[2].value <= 1)) {
    return error(code::kBadArgument, col, "confidence must be in [0, 1]");
  }
  return Command{Position{v[0], v[1], v[2]}};
}

ParseResult parse_goto(Cursor& c) {
  const char* usage = "usage: GOTO OBJECT(<id>) | GOTO <x> <y>";
  const std::string_view next = c.peek_word();
  if (next.size() >= 6 && iequals(next.substr(0, 6), "OBJECT")) {
    auto id = object_ref(c, usage);
    if (failed(id)) return std::get<ParseError>(id);
    return Command{GotoObject{std::move(std::get<0>(id))}};
  }
  static const char* const names[] = {"x", "y"};
  Number v[2];
  ParseError err;
  if (!coordinates(c, 2, v, &err, usage, names)) return err;
  return Command{GotoPoint{v[0], v[1]}};
}

template <class T>
ParseResult parse_object_command(Cursor& c, const char* usage) {
  auto id = object_ref(c, usage);
  if (failed(id)) return std::get<ParseError>(id);
  return Command{T{std::move(std::get<0>(id))}};
}

std::variant<std::uint64_t, ParseError> command_id(Cursor& c, const char* usage) {
  const std::size_t col = c.column();
  const std::string_view w = c.word();
  if (w.empty()) return error(code::kSyntax, col, usage);
  const auto id = parse_id(w);
  if (!id) {
    return error(code::kBadArgument, col,
                 "command id " + quoted(w) + " is not a whole number below 2^64");
  }
  return *id;
}

// `STRATEGY FOR <cmd_id>`, shared by SELECT and USE.
std::variant<std::uint64_t, ParseError> strategy_for(Cursor& c, const char* usage) {
  if (!iequals(c.word(), "STRATEGY")) return error(code::kSyntax, c.column(), usage);
  const std::size_t col = c.column();
  if (!iequals(c.word(), "FOR")) return error(code::kSyntax, col, usage);
  return command_id(c, usage);
}

ParseResult parse_use(Cursor& c) {
  if (!iequals(c.peek_word(), "STRATEGY")) {
    return parse_object_command<UseObject>(
        c, "usage: USE OBJECT(<id>) | USE STRATEGY FOR <cmd_id> <strategy>");
  }
  const char* usage = "usage: USE STRATEGY FOR <cmd_id> <strategy>";
  auto id = strategy_for(c, usage);
  if (failed(id)) return std::get<ParseError>(id);
  const std::size_t col = c.column();
  const std::string_view s = c.word();
  if (s.empty() || !c.at_end()) return error(code::kSyntax, c.column(), usage);
  if (!is_name(s)) {
    return error(code::kBadArgument, col, "strategy " + quoted(s) + " is not a name " + kNameRule);
  }
  return Command{UseStrategy{std::get<0>(id), std::string(s)}};
}

ParseResult parse_select(Cursor& c) {
  const char* usage = "usage: SELECT STRATEGY FOR <cmd_id> [<strategy>, ...]";
  auto id = strategy_for(c, usage);
  if (failed(id)) return std::get<ParseError>(id);
  auto list = name_list(c, true, false, "strategy", usage);
  if (failed(list)) return std::get<ParseError>(list);
  return Command{SelectStrategy{std::get<0>(id), std::move(std::get<0>(list))}};
}

ParseResult parse_ok(Cursor& c) {
  const char* usage = "usage: OK COMMAND <id> QUEUED|STARTED|COMPLETED";
  const std::size_t kcol = c.column();
  if (!iequals(c.word(), "COMMAND")) return error(code::kSyntax, kcol, usage);
  auto id = command_id(c, usage);
  if (failed(id)) return std::get<ParseError>(id);
  const std::size_t col = c.column();
  const std::string_view p = c.word();
  if (!c.at_end()) return error(code::kSyntax, c.column(), usage);
  Ok ok{std::get<0>(id), Progress::Completed};
  if (iequals(p, "QUEUED")) {
    ok.progress = Progress::Queued;
  } else if (iequals(p, "STARTED")) {
    ok.progress = Progress::Started;
  } else if (!iequals(p, "COMPLETED")) {
    return error(code::kSyntax, col, usage);
  }
  return Command{ok};
}

ParseResult parse_ko(Cursor& c) {
  const char* usage = "usage: KO [COMMAND <id>] <code> <reason>";
  Ko ko;
  if (iequals(c.peek_word(), "COMMAND")) {
    c.word();
    auto id = command_id(c, usage);
    if (failed(id)) return std::get<ParseError>(id);
    ko.command_id = std::get<0>(id);
  }
  const std::size_t col = c.column();
  const std::string_view w = c.word();
  if (w.empty()) return error(code::kSyntax, col, usage);
  if (w.size() != 3 || !is_digit(w[0]) || !is_digit(w[1]) || !is_digit(w[2]) ||
      (w[0] != '4' && w[0] != '5')) {
    return error(code::kBadArgument, col, "KO code " + quoted(w) + " is not three digits 400-599");
  }
  ko.code = (w[0] - '0') * 100 + (w[1] - '0') * 10 + (w[2] - '0');
  ko.reason = std::string(c.rest());
  return Command{std::move(ko)};
}

ParseResult parse_notify(Cursor& c) {
  const char* usage =
      "usage: NOTIFY SKILL REQUIRED FOR <cmd_id> OBJECT(<id>) | NOTIFY SKILL READY <skill> "
      "OBJECT(<id>) | NOTIFY STATE <name> <value> | NOTIFY SENSOR <label> [<value> ...] | "
      "NOTIFY MESSAGE <text>";
  const std::size_t col = c.column();
  const std::string_view what = c.word();
  if (iequals(what, "SKILL")) {
    const std::size_t kcol = c.column();
    const std::string_view k = c.word();
    if (iequals(k, "REQUIRED")) {
      const char* u = "usage: NOTIFY SKILL REQUIRED FOR <cmd_id> OBJECT(<id>)";
      if (!iequals(c.word(), "FOR")) return error(code::kSyntax, kcol, u);
      auto id = command_id(c, u);
      if (failed(id)) return std::get<ParseError>(id);
      auto obj = object_ref(c, u);
      if (failed(obj)) return std::get<ParseError>(obj);
      return Command{NotifySkillRequired{std::get<0>(id), std::move(std::get<0>(obj))}};
    }
    if (iequals(k, "READY")) {
      const char* u = "usage: NOTIFY SKILL READY <skill> OBJECT(<id>)";
      const std::size_t scol = c.column();
      const std::string_view skill = c.word();
      if (skill.empty()) return error(code::kSyntax, scol, u);
      if (!is_name(skill)) {
        return error(code::kBadArgument, scol,
                     "skill " + quoted(skill) + " is not a name " + kNameRule);
      }
      auto obj = object_ref(c, u);
      if (failed(obj)) return std::get<ParseError>(obj);
      return Command{NotifySkillReady{std::string(skill), std::move(std::get<0>(obj))}};
    }
    return error(code::kSyntax, kcol, usage);
  }
  if (iequals(what, "STATE")) {
    return parse_name_text<NotifyState>(c, "usage: NOTIFY STATE <name> <value>", "state");
  }
  if (iequals(what, "SENSOR")) {
    return parse_label_words<NotifySensor>(c, "usage: NOTIFY SENSOR <label> [<value> ...]");
  }
  if (iequals(what, "MESSAGE")) {
    const std::string_view text = c.rest();
    if (text.empty()) return error(code::kSyntax, c.column(), "usage: NOTIFY MESSAGE <text>");
    return Command{NotifyMessage{std::string(text)}};
  }
  return error(code::kSyntax, col, usage);
}

constexpr std::array<std::pair<std::string_view, Verb>, 19> kVerbs = {{
    {"CONNECT", Verb::Connect},
    {"DISCONNECT", Verb::Disconnect},
    {"CONTROL", Verb::Control},
    {"MOVE", Verb::Move},
    {"STOP", Verb::Stop},
    {"DIRECT", Verb::Direct},
    {"QUERY", Verb::Query},
    {"SET", Verb::Set},
    {"POSITION", Verb::Position},
    {"GOTO", Verb::Goto},
    {"GRAB", Verb::Grab},
    {"USE", Verb::Use},
    {"DROP", Verb::Drop},
    {"SELECT", Verb::Select},
    {"OK", Verb::Ok},
    {"KO", Verb::Ko},
    {"SENSOR", Verb::Sensor},
    {"PARAM", Verb::Param},
    {"NOTIFY", Verb::Notify},
}};

std::optional<Verb> verb_from_word(std::string_view w) {
  for (const auto& [name, verb] : kVerbs) {
    if (iequals(name, w)) return verb;
  }
  return std::nullopt;
}

// ---- formatting ------------------------------------------------------------------------

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument("rcp::format: " + what);
}

bool is_text(std::string_view s) {
  return !s.empty() && !is_wsp(s.front()) && !is_wsp(s.back()) &&
         first_bad_byte(s) == std::string_view::npos;
}

bool is_word(std::string_view s) {
  if (s.empty() || first_bad_byte(s) != std::string_view::npos) return false;
  for (char ch : s) {
    if (is_wsp(ch)) return false;
  }
  return true;
}

// A number format would write as something parse reads back (finite, short enough).
bool formattable(const Number& n) {
  return std::isfinite(n.value) && n.decimals >= -1 && n.decimals <= kMaxDecimals &&
         std::abs(n.value) <= kMaxCoordinate * 10;
}

class Formatter {
 public:
  explicit Formatter(std::string& out) : out_(out) {}

  void operator()(const Connect& m) {
    lit("CONNECT ").name(m.profile, "CONNECT profile");
    if (m.user.empty() && m.password.empty()) return;
    lit(" ").name(m.user, "CONNECT user").lit(" ").text(m.password, "CONNECT password");
  }
  void operator()(const Disconnect&) { lit("DISCONNECT"); }
  void operator()(const ControlBegin&) { lit("CONTROL BEGIN"); }
  void operator()(const ControlEnd&) { lit("CONTROL END"); }
  void operator()(const Move& m) {
    const std::string type = upper(m.type);
    const std::string dir = upper(m.direction);
    const std::string unit = upper(m.unit);
    const MoveRule* rule = move_rule(type);
    if (!is_keyword(type)) invalid("MOVE type " + quoted(m.type) + " is not a keyword");
    if (rule ? !direction_allowed(*rule, dir) : !is_keyword(dir)) {
      invalid("MOVE " + type + " direction " + quoted(m.direction) + " is not allowed");
    }
    if (!formattable(m.count) || !count_allowed(rule, m.count.value)) {
      invalid("MOVE " + type + " " + (rule ? rule->count_message : kOpenCountMessage));
    }
    if (rule ? unit != rule->unit : !is_keyword(unit)) {
      invalid("MOVE " + type + " unit " + quoted(m.unit) + " is not allowed");
    }
    lit("MOVE ").lit(type).lit(" ").lit(dir).lit(" ");
    append_number(out_, m.count);
    lit(" ").lit(unit);
  }
  void operator()(const Stop&) { lit("STOP"); }
  void operator()(const Direct& m) { lit("DIRECT ").text(m.command, "DIRECT command"); }
  void operator()(const QueryParam& m) { lit("QUERY PARAM ").name(m.name, "QUERY PARAM name"); }
  void operator()(const Set& m) {
    lit("SET ").name(m.name, "SET name").lit(" ").text(m.value, "SET value");
  }
  void operator()(const QuerySensor& m) {
    lit("QUERY SENSOR");
    if (!m.labels.empty()) lit(" ").list(m.labels, "QUERY SENSOR label");
  }
  void operator()(const QueryPosition&) { lit("QUERY POSITION"); }
  void operator()(const Position& m) {
    if (!formattable(m.confidence) || !(m.confidence.value >= 0 && m.confidence.value <= 1)) {
      invalid("POSITION confidence not in [0, 1]");
    }
    lit("POSITION ").coordinate(m.x, "POSITION x").lit(" ").coordinate(m.y, "POSITION y");
    lit(" ");
    append_number(out_, m.confidence);
  }
  void operator()(const GotoObject& m) { lit("GOTO ").object(m.object, "GOTO object"); }
  void operator()(const GotoPoint& m) {
    lit("GOTO ").coordinate(m.x, "GOTO x").lit(" ").coordinate(m.y, "GOTO y");
  }
  void operator()(const GrabObject& m) { lit("GRAB ").object(m.object, "GRAB object"); }
  void operator()(const UseObject& m) { lit("USE ").object(m.object, "USE object"); }
  void operator()(const DropObject& m) { lit("DROP ").object(m.object, "DROP object"); }
  void operator()(const SelectStrategy& m) {
    if (m.strategies.empty()) invalid("SELECT STRATEGY needs at least one strategy");
    lit("SELECT STRATEGY FOR ").id(m.command_id).lit(" ").list(m.strategies, "strategy");
  }
  void operator()(const UseStrategy& m) {
    lit("USE STRATEGY FOR ").id(m.command_id).lit(" ").name(m.strategy, "USE STRATEGY strategy");
  }
  void operator()(const Ok& m) {
    lit("OK COMMAND ").id(m.command_id).lit(" ").lit(to_string(m.progress));
  }
  void operator()(const Ko& m) {
    if (m.code < 400 || m.code > 599) invalid("KO code " + std::to_string(m.code) + " not 400-599");
    lit("KO ");
    if (m.command_id) lit("COMMAND ").id(*m.command_id).lit(" ");
    out_ += std::to_string(m.code);
    if (!m.reason.empty()) lit(" ").text(m.reason, "KO reason");
  }
  void operator()(const SensorData& m) { lit("SENSOR ").words(m.label, m.values, "SENSOR"); }
  void operator()(const ParamData& m) {
    lit("PARAM ").name(m.name, "PARAM name").lit(" ").text(m.value, "PARAM value");
  }
  void operator()(const NotifySkillRequired& m) {
    lit("NOTIFY SKILL REQUIRED FOR ").id(m.command_id).lit(" ").object(m.object, "NOTIFY object");
  }
  void operator()(const NotifySkillReady& m) {
    lit("NOTIFY SKILL READY ").name(m.skill, "NOTIFY skill").lit(" ");
    object(m.object, "NOTIFY object");
  }
  void operator()(const NotifyState& m) {
    lit("NOTIFY STATE ").name(m.name, "NOTIFY STATE name").lit(" ");
    text(m.value, "NOTIFY STATE value");
  }
  void operator()(const NotifySensor& m) {
    lit("NOTIFY SENSOR ").words(m.label, m.values, "NOTIFY SENSOR");
  }
  void operator()(const NotifyMessage& m) { lit("NOTIFY MESSAGE ").text(m.text, "NOTIFY text"); }

 private:
  Formatter& lit(std::string_view s) {
    out_ += s;
    return *this;
  }
  Formatter& name(const std::string& s, const char* what) {
    if (!is_name(s)) invalid(std::string(what) + " " + quoted(s) + " is not a name " + kNameRule);
    out_ += s;
    return *this;
  }
  Formatter& text(const std::string& s, const char* what) {
    if (!is_text(s)) {
      invalid(std::string(what) + " must be non-empty printable text without blanks at either end");
    }
    out_ += s;
    return *this;
  }
  Formatter& object(const std::string& s, const char* what) {
    lit("OBJECT(").name(s, what);
    out_ += ')';
    return *this;
  }
  Formatter& id(std::uint64_t v) {
    out_ += std::to_string(v);
    return *this;
  }
  Formatter& coordinate(const Number& v, const char* what) {
    if (!formattable(v) || !(std::abs(v.value) <= kMaxCoordinate)) {
      invalid(std::string(what) + " not in [-1e9, 1e9] or not finite");
    }
    append_number(out_, v);
    return *this;
  }
  Formatter& list(const std::vector<std::string>& items, const char* what) {
    out_ += '[';
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (i) out_ += ", ";
      name(items[i], what);
    }
    out_ += ']';
    return *this;
  }
  Formatter& words(const std::string& label, const std::vector<std::string>& values,
                   const char* what) {
    name(label, what);
    for (const auto& v : values) {
      if (!is_word(v)) invalid(std::string(what) + " value " + quoted(v) + " is not one word");
      out_ += ' ';
      out_ += v;
    }
    return *this;
  }

  std::string& out_;
};

}  // namespace

std::string_view to_string(Verb verb) {
  for (const auto& [name, v] : kVerbs) {
    if (v == verb) return name;
  }
  return "?";
}

std::string_view to_string(Progress progress) {
  switch (progress) {
    case Progress::Queued:
      return "QUEUED";
    case Progress::Started:
      return "STARTED";
    case Progress::Completed:
      return "COMPLETED";
  }
  return "?";
}

Verb verb_of(const Command& command) {
  return std::visit(
      [](const auto& m) -> Verb {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, Connect>) return Verb::Connect;
        if constexpr (std::is_same_v<T, Disconnect>) return Verb::Disconnect;
        if constexpr (std::is_same_v<T, ControlBegin> || std::is_same_v<T, ControlEnd>) {
          return Verb::Control;
        }
        if constexpr (std::is_same_v<T, Move>) return Verb::Move;
        if constexpr (std::is_same_v<T, Stop>) return Verb::Stop;
        if constexpr (std::is_same_v<T, Direct>) return Verb::Direct;
        if constexpr (std::is_same_v<T, QueryParam> || std::is_same_v<T, QuerySensor> ||
                      std::is_same_v<T, QueryPosition>) {
          return Verb::Query;
        }
        if constexpr (std::is_same_v<T, Set>) return Verb::Set;
        if constexpr (std::is_same_v<T, Position>) return Verb::Position;
        if constexpr (std::is_same_v<T, GotoObject> || std::is_same_v<T, GotoPoint>) {
          return Verb::Goto;
        }
        if constexpr (std::is_same_v<T, GrabObject>) return Verb::Grab;
        if constexpr (std::is_same_v<T, UseObject> || std::is_same_v<T, UseStrategy>) {
          return Verb::Use;
        }
        if constexpr (std::is_same_v<T, DropObject>) return Verb::Drop;
        if constexpr (std::is_same_v<T, SelectStrategy>) return Verb::Select;
        if constexpr (std::is_same_v<T, Ok>) return Verb::Ok;
        if constexpr (std::is_same_v<T, Ko>) return Verb::Ko;
        if constexpr (std::is_same_v<T, SensorData>) return Verb::Sensor;
        if constexpr (std::is_same_v<T, ParamData>) return Verb::Param;
        return Verb::Notify;
      },
      command);
}

std::optional<Verb> verb_of(std::string_view line) {
  Cursor c(line);
  return verb_from_word(c.word());
}

Origin origin_of(const Command& command) {
  switch (verb_of(command)) {
    case Verb::Position:
    case Verb::Select:
    case Verb::Ok:
    case Verb::Ko:
    case Verb::Sensor:
    case Verb::Param:
    case Verb::Notify:
      return Origin::Robot;
    default:
      return Origin::Operator;
  }
}

namespace {

std::string format_unchecked(const Command& command) {
  std::string out;
  out.reserve(48);
  std::visit(Formatter(out), command);
  return out;
}

ParseResult parse_command(std::string_view line) {
  Cursor c(line);
  if (c.at_end()) return error(code::kSyntax, 1, "empty command");
  const std::size_t col = c.column();
  const std::string_view first = c.word();
  const auto verb = verb_from_word(first);
  if (!verb) return error(code::kSyntax, col, "unknown command " + quoted(first));
  switch (*verb) {
    case Verb::Connect:
      return parse_connect(c);
    case Verb::Disconnect:
      return parse_bare<Disconnect>(c, "usage: DISCONNECT");
    case Verb::Control:
      return parse_control(c);
    case Verb::Move:
      return parse_move(c);
    case Verb::Stop:
      return parse_bare<Stop>(c, "usage: STOP");
    case Verb::Direct:
      return parse_direct(c);
    case Verb::Query:
      return parse_query(c);
    case Verb::Set:
      return parse_name_text<Set>(c, "usage: SET <name> <value>", "parameter");
    case Verb::Position:
      return parse_position(c);
    case Verb::Goto:
      return parse_goto(c);
    case Verb::Grab:
      return parse_object_command<GrabObject>(c, "usage: GRAB OBJECT(<id>)");
    case Verb::Use:
      return parse_use(c);
    case Verb::Drop:
      return parse_object_command<DropObject>(c, "usage: DROP OBJECT(<id>)");
    case Verb::Select:
      return parse_select(c);
    case Verb::Ok:
      return parse_ok(c);
    case Verb::Ko:
      return parse_ko(c);
    case Verb::Sensor:
      return parse_label_words<SensorData>(c, "usage: SENSOR <label> [<value> ...]");
    case Verb::Param:
      return parse_name_text<ParamData>(c, "usage: PARAM <name> <value>", "parameter");
    case Verb::Notify:
      return parse_notify(c);
  }
  return error(code::kSyntax, col, "unknown command " + quoted(first));
}

}  // namespace

ParseResult parse(std::string_view line, std::size_t max_line) {
  if (!line.empty() && line.back() == '\n') line.remove_suffix(1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.size() > max_line) {
    return error(code::kLineTooLong, max_line + 1,
                 "line is " + std::to_string(line.size()) + " bytes; the limit is " +
                     std::to_string(max_line));
  }
  if (const std::size_t bad = first_bad_byte(line); bad != std::string_view::npos) {
    const bool control = is_control(line[bad]);
    return error(code::kSyntax, bad + 1,
                 (control ? "control byte " : "byte ") + hex_byte(line[bad]) + " at column " +
                     std::to_string(bad + 1) +
                     (control ? " is not allowed in a line" : " is not valid UTF-8"));
  }
  ParseResult result = parse_command(line);
  // Lists are written back with ", " between items, so a long line of bare commas can
  // grow past the limit when formatted; refuse it here, since a command the robot
  // accepted must be one it can echo, log and forward.
  if (result && line.size() > kMaxLine / 2) {
    const std::size_t canonical = format_unchecked(result.value()).size();
    if (canonical > kMaxLine) {
      return error(code::kLineTooLong, 1,
                   "the command written canonically (lists separated by \", \") would be " +
                       std::to_string(canonical) + " bytes; the limit is " +
                       std::to_string(kMaxLine));
    }
  }
  return result;
}

std::string format(const Command& command) {
  std::string out = format_unchecked(command);
  if (out.size() > kMaxLine) {
    invalid("the line would be " + std::to_string(out.size()) + " bytes; the limit is " +
            std::to_string(kMaxLine));
  }
  return out;
}

std::string sanitize(std::string_view text, std::size_t max_bytes) {
  std::string out;
  out.reserve(std::min(text.size(), max_bytes));
  for (std::size_t i = 0; i < text.size();) {
    std::size_t n = is_control(text[i]) ? 0 : utf8_length(text, i);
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
