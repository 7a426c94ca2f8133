#pragma once
// The RCP codec's lexical layer, shared by its parser (rcp_parse.cpp) and formatter
// (rcp_format.cpp): byte classes, the word cursor, names, keywords, numbers, the verb
// table and the MOVE rules. Internal to librhr_sdk; only the standard library, so the
// fuzz target can build the codec's sources alone. What is used per byte is inline here;
// the rest lives in rcp_lexer.cpp.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "rhr/sdk/rcp.hpp"
#include "utf8.hpp"

// Hidden, so that the codec's files call one another directly rather than through the
// shared library's symbol table, as when they were one file.
#pragma GCC visibility push(hidden)

namespace rhr::sdk::rcp::detail {

inline bool is_wsp(char c) { return c == ' ' || c == '\t'; }
inline bool is_digit(char c) { return c >= '0' && c <= '9'; }
inline bool is_alpha(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
inline char to_upper(char c) { return c >= 'a' && c <= 'z' ? static_cast<char>(c - 'a' + 'A') : c; }

inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (to_upper(a[i]) != to_upper(b[i])) return false;
  }
  return true;
}

/// `s` in upper case (ASCII letters only).
std::string upper(std::string_view s);

inline bool is_name_char(char c) {
  return is_alpha(c) || is_digit(c) || c == '_' || c == '-' || c == '.' || c == ':' || c == '/' ||
         c == '@';
}

/// The grammar's `name`: 1..kMaxName name characters.
inline bool is_name(std::string_view s) {
  if (s.empty() || s.size() > kMaxName) return false;
  for (char c : s) {
    if (!is_name_char(c)) return false;
  }
  return true;
}

/// The grammar's `keyword`: a letter, then letters, digits or _, at most kMaxKeyword.
bool is_keyword(std::string_view s);

using sdk::detail::utf8_length;

inline bool is_control(char c) {
  const auto u = static_cast<unsigned char>(c);
  return (u < 0x20 && c != '\t') || u == 0x7F;
}

// Index of the first byte that no RCP line may hold (controls other than tab, invalid
// UTF-8), or npos.
std::size_t first_bad_byte(std::string_view s);

/// `c` as `0xNN`, for messages.
std::string hex_byte(char c);

/// A token as a message quotes it: sanitized, at most 40 bytes, in single quotes.
std::string quoted(std::string_view token);

inline ParseError error(int code, std::size_t column, std::string message) {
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

inline constexpr const char* kNameRule = "(letters, digits and _-.:/@, at most 128 bytes)";

// ---- numbers ---------------------------------------------------------------------------

inline constexpr int kMaxDecimals = 30;

// `["-"] 1*DIGIT ["." 1*DIGIT]`, at most kMaxNumber characters and kMaxDecimals decimals
// (what format writes back).
std::optional<Number> parse_decimal(std::string_view t);

// 1*20DIGIT that fits 64 bits.
std::optional<std::uint64_t> parse_id(std::string_view t);

// ---- verbs -----------------------------------------------------------------------------

inline constexpr std::array<std::pair<std::string_view, Verb>, 21> kVerbs = {{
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
    {"REJECT", Verb::Reject},
    {"RUN", Verb::Run},
}};

/// The verb a word names, in any letter case.
std::optional<Verb> verb_from_word(std::string_view w);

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

inline constexpr double kMaxOpenCount = 1e6;
inline constexpr const char* kMoveUsage = "usage: MOVE <movement_type> <direction> <count> <unit>";
inline constexpr const char* kOpenCountMessage = "count must be a number in [0, 1000000]";

/// The checked rule for a movement type (any letter case); nullptr for an open type.
const MoveRule* move_rule(std::string_view type);
/// Whether `d` is one of the rule's directions (any letter case).
bool direction_allowed(const MoveRule& r, std::string_view d);
/// Whether a MOVE count is in range for the rule (nullptr: an open type).
bool count_allowed(const MoveRule* r, double count);

// ---- formatting, as parse() needs it ---------------------------------------------------

/// The canonical line for a command, whatever its length; throws std::invalid_argument
/// as format() does for a field that could not be read back.
std::string format_unchecked(const Command& command);

}  // namespace rhr::sdk::rcp::detail

#pragma GCC visibility pop
