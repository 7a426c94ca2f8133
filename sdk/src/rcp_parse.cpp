// The RCP parser: a hand-written single pass over one line (no regex, no allocation
// beyond the command's own strings), one sub-parser per verb.
#include "rhr/sdk/rcp.hpp"

#include <array>
#include <cmath>
#include <type_traits>
#include <variant>

#include "rcp_lexer.hpp"

namespace rhr::sdk::rcp {

namespace detail {
namespace {

template <class T>
bool failed(const std::variant<T, ParseError>& v) {
  return v.index() == 1;
}

// Parses `OBJECT(<id>)` (blanks allowed around the parentheses), then the end of line
// unless `more` (what follows is the caller's).
std::variant<std::string, ParseError> object_ref(Cursor& c, const char* usage, bool more = false) {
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
  if (!more && !c.at_end()) return error(code::kSyntax, c.column(), usage);
  return std::string(id);
}

// An optional task name after `OBJECT(<id>)`, then the end of line; empty when none.
std::variant<std::string, ParseError> optional_task(Cursor& c, const char* usage) {
  if (c.at_end()) return std::string();
  const std::size_t col = c.column();
  const std::string_view task = c.word();
  if (!c.at_end()) return error(code::kSyntax, c.column(), usage);
  if (!is_name(task)) {
    return error(code::kBadArgument, col, "task " + quoted(task) + " is not a name " + kNameRule);
  }
  return std::string(task);
}

// `<skill> OBJECT(<id>) <reason>`, as in NOTIFY SKILL REFUSED and REJECT SKILL.
template <class T>
ParseResult parse_skill_reason(Cursor& c, const char* usage) {
  const std::size_t scol = c.column();
  const std::string_view skill = c.word();
  if (skill.empty()) return error(code::kSyntax, scol, usage);
  if (!is_name(skill)) {
    return error(code::kBadArgument, scol,
                 "skill " + quoted(skill) + " is not a name " + kNameRule);
  }
  auto obj = object_ref(c, usage, true);
  if (failed(obj)) return std::get<ParseError>(obj);
  const std::string_view reason = c.rest();
  if (reason.empty()) return error(code::kSyntax, c.column(), usage);
  return Command{T{std::string(skill), std::move(std::get<0>(obj)), std::string(reason)}};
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

ParseResult parse_run(Cursor& c) {
  const char* usage = "usage: RUN BEHAVIOUR <name>";
  if (!iequals(c.word(), "BEHAVIOUR")) return error(code::kSyntax, c.column(), usage);
  const std::size_t col = c.column();
  const std::string_view name = c.word();
  if (name.empty() || !c.at_end()) return error(code::kSyntax, c.column(), usage);
  if (!is_name(name)) {
    return error(code::kBadArgument, col,
                 "behaviour " + quoted(name) + " is not a name " + kNameRule);
  }
  return Command{RunBehaviour{std::string(name)}};
}

ParseResult parse_use(Cursor& c) {
  if (!iequals(c.peek_word(), "STRATEGY")) {
    const char* u = "usage: USE OBJECT(<id>) [<task>] | USE STRATEGY FOR <cmd_id> <strategy>";
    auto obj = object_ref(c, u, true);
    if (failed(obj)) return std::get<ParseError>(obj);
    auto task = optional_task(c, u);
    if (failed(task)) return std::get<ParseError>(task);
    return Command{UseObject{std::move(std::get<0>(obj)), std::move(std::get<0>(task))}};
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
      "usage: NOTIFY SKILL REQUIRED FOR <cmd_id> OBJECT(<id>) [<task>] | NOTIFY SKILL READY "
      "<skill> OBJECT(<id>) | NOTIFY SKILL REFUSED <skill> OBJECT(<id>) <reason> | NOTIFY STATE "
      "<name> <value> | NOTIFY SENSOR <label> [<value> ...] | "
      "NOTIFY MESSAGE <text>";
  const std::size_t col = c.column();
  const std::string_view what = c.word();
  if (iequals(what, "SKILL")) {
    const std::size_t kcol = c.column();
    const std::string_view k = c.word();
    if (iequals(k, "REQUIRED")) {
      const char* u = "usage: NOTIFY SKILL REQUIRED FOR <cmd_id> OBJECT(<id>) [<task>]";
      if (!iequals(c.word(), "FOR")) return error(code::kSyntax, kcol, u);
      auto id = command_id(c, u);
      if (failed(id)) return std::get<ParseError>(id);
      auto obj = object_ref(c, u, true);
      if (failed(obj)) return std::get<ParseError>(obj);
      auto task = optional_task(c, u);
      if (failed(task)) return std::get<ParseError>(task);
      return Command{NotifySkillRequired{std::get<0>(id), std::move(std::get<0>(obj)),
                                         std::move(std::get<0>(task))}};
    }
    if (iequals(k, "REFUSED")) {
      return parse_skill_reason<NotifySkillRefused>(
          c, "usage: NOTIFY SKILL REFUSED <skill> OBJECT(<id>) <reason>");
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
    case Verb::Reject: {
      const char* u = "usage: REJECT SKILL <skill> OBJECT(<id>) <reason>";
      if (!iequals(c.word(), "SKILL")) return error(code::kSyntax, c.column(), u);
      return parse_skill_reason<RejectSkill>(c, u);
    }
    case Verb::Run:
      return parse_run(c);
  }
  return error(code::kSyntax, col, "unknown command " + quoted(first));
}

}  // namespace
}  // namespace detail

std::string_view to_string(Verb verb) {
  for (const auto& [name, v] : detail::kVerbs) {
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
        if constexpr (std::is_same_v<T, RejectSkill>) return Verb::Reject;
        if constexpr (std::is_same_v<T, RunBehaviour>) return Verb::Run;
        return Verb::Notify;
      },
      command);
}

std::optional<Verb> verb_of(std::string_view line) {
  detail::Cursor c(line);
  return detail::verb_from_word(c.word());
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

ParseResult parse(std::string_view line, std::size_t max_line) {
  if (!line.empty() && line.back() == '\n') line.remove_suffix(1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.size() > max_line) {
    return detail::error(code::kLineTooLong, max_line + 1,
                         "line is " + std::to_string(line.size()) + " bytes; the limit is " +
                             std::to_string(max_line));
  }
  if (const std::size_t bad = detail::first_bad_byte(line); bad != std::string_view::npos) {
    const bool control = detail::is_control(line[bad]);
    return detail::error(code::kSyntax, bad + 1,
                         (control ? "control byte " : "byte ") + detail::hex_byte(line[bad]) +
                             " at column " + std::to_string(bad + 1) +
                             (control ? " is not allowed in a line" : " is not valid UTF-8"));
  }
  ParseResult result = detail::parse_command(line);
  // Lists are written back with ", " between items, so a long line of bare commas can
  // grow past the limit when formatted; refuse it here, since a command the robot
  // accepted must be one it can echo, log and forward.
  if (result && line.size() > kMaxLine / 2) {
    const std::size_t canonical = detail::format_unchecked(result.value()).size();
    if (canonical > kMaxLine) {
      return detail::error(code::kLineTooLong, 1,
                           "the command written canonically (lists separated by \", \") would be " +
                               std::to_string(canonical) + " bytes; the limit is " +
                               std::to_string(kMaxLine));
    }
  }
  return result;
}

}  // namespace rhr::sdk::rcp
