// The RCP formatter: the canonical line for a command, with every field checked so that
// parse() reads the line back as the same command.
#include "rhr/sdk/rcp.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <variant>

#include "rcp_lexer.hpp"

namespace rhr::sdk::rcp {

namespace detail {
namespace {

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
  void operator()(const UseObject& m) {
    lit("USE ").object(m.object, "USE object");
    if (!m.task.empty()) lit(" ").name(m.task, "USE task");
  }
  void operator()(const DropObject& m) { lit("DROP ").object(m.object, "DROP object"); }
  void operator()(const RunBehaviour& m) {
    lit("RUN BEHAVIOUR ").name(m.name, "RUN BEHAVIOUR name");
  }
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
    if (!m.task.empty()) lit(" ").name(m.task, "NOTIFY task");
  }
  void operator()(const NotifySkillRefused& m) {
    lit("NOTIFY SKILL REFUSED ").name(m.skill, "NOTIFY skill").lit(" ");
    object(m.object, "NOTIFY object").lit(" ").text(m.reason, "NOTIFY reason");
  }
  void operator()(const RejectSkill& m) {
    lit("REJECT SKILL ").name(m.skill, "REJECT skill").lit(" ");
    object(m.object, "REJECT object").lit(" ").text(m.reason, "REJECT reason");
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

std::string format_unchecked(const Command& command) {
  std::string out;
  out.reserve(48);
  std::visit(Formatter(out), command);
  return out;
}

}  // namespace detail

std::string format(const Command& command) {
  std::string out = detail::format_unchecked(command);
  if (out.size() > kMaxLine) {
    detail::invalid("the line would be " + std::to_string(out.size()) + " bytes; the limit is " +
                    std::to_string(kMaxLine));
  }
  return out;
}

}  // namespace rhr::sdk::rcp
