#pragma once
/// @file
/// The Robot Command Protocol codec (seed §2.1.1.3, §3.3.2, Table 3.2): one line of RCP in
/// either direction as a typed value, and back. No I/O. The grammar, the reply codes and
/// an example exchange for every command are in docs/rcp.md.
///
/// Lexical rules, in short: a line is at most kMaxLine bytes without its terminator (LF,
/// or CR LF); keywords are case-insensitive and formatted in upper case; names (profiles,
/// labels, object ids, strategies) keep their case; words are separated by one or more
/// spaces or tabs; numbers are plain decimals (`-12.5`, no exponent, no `inf`); free text
/// (DIRECT, SET values, KO reasons) is the rest of the line, taken verbatim and never
/// escaped, because a line cannot hold a line break anyway.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <variant>
#include <vector>

namespace rhr::sdk::rcp {

/// Longest line, in bytes, without the LF or CR LF that ends it.
inline constexpr std::size_t kMaxLine = 4096;
/// Longest name (profile, label, object id, strategy, parameter), in bytes.
inline constexpr std::size_t kMaxName = 128;
/// Longest keyword (movement type, direction, unit), in bytes.
inline constexpr std::size_t kMaxKeyword = 32;
/// Longest number, in characters.
inline constexpr std::size_t kMaxNumber = 40;
/// Largest magnitude of a coordinate (POSITION, GOTO x y).
inline constexpr double kMaxCoordinate = 1e9;

/// KO codes. Three digits; the first says whether retrying can help, as in SMTP and FTP:
/// 4xx — the same command may succeed later; 5xx — it will fail again as sent.
namespace code {
inline constexpr int kServiceUnavailable = 421;  ///< the server is shutting down or full
inline constexpr int kBusy = 450;          ///< pre-empted (STOP) or a conflicting command runs
inline constexpr int kLinkLost = 451;      ///< the controlling link dropped mid-motion
inline constexpr int kControlHeld = 453;   ///< another session holds control (reason names it)
inline constexpr int kSyntax = 500;        ///< the line is not a command of this shape
inline constexpr int kBadArgument = 501;   ///< an argument is malformed or out of range
inline constexpr int kUnavailable = 502;   ///< known command; no component does it here
inline constexpr int kLineTooLong = 503;   ///< the line exceeds the receiver's limit
inline constexpr int kNotConnected = 530;  ///< CONNECT first
inline constexpr int kNoControl = 531;     ///< CONTROL BEGIN first (or observer profile)
inline constexpr int kRefused = 535;       ///< unknown profile or bad credentials
inline constexpr int kNoSuchItem = 550;    ///< no such object, parameter or command id
// A robot's command server (docs/rcp.md, "Reply codes"):
inline constexpr int kSkillRequired = 452;  ///< USE: no learned skill for the object yet
inline constexpr int kStoreFailed = 454;    ///< the store refused or failed a request
inline constexpr int kBackoff = 455;        ///< CONNECT refused for a while after failed logins
inline constexpr int kNoStore = 504;        ///< USE: this graph has no store
inline constexpr int kMotionFailed = 551;   ///< the component doing the motion failed it
inline constexpr int kBadSkill = 554;       ///< the stored skill document is malformed
}  // namespace code

/// True when a KO code says that retrying the same command later may succeed.
constexpr bool is_transient(int ko_code) { return ko_code >= 400 && ko_code < 500; }

/// A decimal number as a line writes it. Equality compares the value only: the number of
/// decimals is presentation (a robot may answer `POSITION 0.000 0.000 1.00`).
struct Number {
  double value = 0;
  /// Digits after the point: as many as written when parsed; -1 formats the shortest
  /// decimal that reads back as the same double; 0..30 rounds to that many.
  int decimals = -1;
  Number(double v = 0, int d = -1) : value(v), decimals(d) {}  // NOLINT: implicit on purpose
  friend bool operator==(const Number& a, const Number& b) { return a.value == b.value; }
  friend bool operator!=(const Number& a, const Number& b) { return !(a == b); }
};

/// The progress a successful reply reports.
enum class Progress { Queued, Started, Completed };

// ---- Table 3.2, operator to robot ------------------------------------------------------

/// `CONNECT <profile> [<user> <password>]` — opens a session with a profile (operator,
/// observer, ...). A robot with a user list needs the credentials (rhr, docs/rcp.md); the
/// password is the rest of the line, so it may hold blanks inside.
struct Connect {
  std::string profile;
  std::string user;      ///< empty: no credentials
  std::string password;  ///< non-empty exactly when user is
  friend bool operator==(const Connect& a, const Connect& b) {
    return std::tie(a.profile, a.user, a.password) == std::tie(b.profile, b.user, b.password);
  }
};
/// `DISCONNECT` — ends the session.
struct Disconnect {
  friend bool operator==(const Disconnect&, const Disconnect&) { return true; }
};
/// `CONTROL BEGIN` — asks for control of the robot.
struct ControlBegin {
  friend bool operator==(const ControlBegin&, const ControlBegin&) { return true; }
};
/// `CONTROL END` — gives control back.
struct ControlEnd {
  friend bool operator==(const ControlEnd&, const ControlEnd&) { return true; }
};
/// `MOVE <movement_type> <direction> <count> <unit>`. The seed's types are checked
/// (WALKING FORWARD|BACKWARD n STEPS, TURNING LEFT|RIGHT n DEGREES, HEAD
/// UP|DOWN|LEFT|RIGHT n DEGREES); any other type (e.g. BOWING) is open: keywords and a
/// count in [0, 1e6]. Keywords are upper case once parsed.
struct Move {
  std::string type;       ///< WALKING, TURNING, HEAD, or a plugin's keyword
  std::string direction;  ///< keyword
  Number count;           ///< >= 0; whole steps for WALKING, degrees in [0, 360] for the others
  std::string unit;       ///< STEPS, DEGREES, or a plugin's keyword
  friend bool operator==(const Move& a, const Move& b) {
    return std::tie(a.type, a.direction, a.count, a.unit) ==
           std::tie(b.type, b.direction, b.count, b.unit);
  }
};
/// `STOP` — pre-empts every running and queued motion.
struct Stop {
  friend bool operator==(const Stop&, const Stop&) { return true; }
};
/// `DIRECT <command>` — an escape to a named component; the text is the rest of the line
/// (rhr's command server reads its first word as the component's name).
struct Direct {
  std::string command;
  friend bool operator==(const Direct& a, const Direct& b) { return a.command == b.command; }
};
/// `QUERY PARAM <name>` — asks for a runtime parameter's value.
struct QueryParam {
  std::string name;
  friend bool operator==(const QueryParam& a, const QueryParam& b) { return a.name == b.name; }
};
/// `SET <name> <value>` — sets a runtime parameter; the value is the rest of the line.
struct Set {
  std::string name;
  std::string value;
  friend bool operator==(const Set& a, const Set& b) {
    return a.name == b.name && a.value == b.value;
  }
};
/// `QUERY SENSOR [<label>, ...]` — reads the named sensors; no labels: all of them.
struct QuerySensor {
  std::vector<std::string> labels;
  friend bool operator==(const QuerySensor& a, const QuerySensor& b) {
    return a.labels == b.labels;
  }
};
/// `QUERY POSITION` — asks for the robot's position estimate.
struct QueryPosition {
  friend bool operator==(const QueryPosition&, const QueryPosition&) { return true; }
};
/// `GOTO OBJECT(<id>)`.
struct GotoObject {
  std::string object;
  friend bool operator==(const GotoObject& a, const GotoObject& b) { return a.object == b.object; }
};
/// `GOTO <x> <y>` — metres in the robot's odometry frame.
struct GotoPoint {
  Number x;
  Number y;
  friend bool operator==(const GotoPoint& a, const GotoPoint& b) {
    return a.x == b.x && a.y == b.y;
  }
};
/// `GRAB OBJECT(<id>)`.
struct GrabObject {
  std::string object;
  friend bool operator==(const GrabObject& a, const GrabObject& b) { return a.object == b.object; }
};
/// `USE OBJECT(<id>) [<task>]` — the robot picks a learned skill for the object, or asks
/// for one. With a task (rhr), only that task's skill is offered, and it is the one a
/// teacher is asked for when the store has none.
struct UseObject {
  std::string object;
  std::string task;  ///< empty: any of the object's skills (and its catalogued task)
  friend bool operator==(const UseObject& a, const UseObject& b) {
    return a.object == b.object && a.task == b.task;
  }
};
/// `DROP OBJECT(<id>)`.
struct DropObject {
  std::string object;
  friend bool operator==(const DropObject& a, const DropObject& b) { return a.object == b.object; }
};
/// `RUN BEHAVIOUR <name>` — runs the store's behaviour of that name (its object and task
/// steps, in order) as one command; each step is reported as it starts and ends.
struct RunBehaviour {
  std::string name;
  friend bool operator==(const RunBehaviour& a, const RunBehaviour& b) { return a.name == b.name; }
};
/// `USE STRATEGY FOR <cmd_id> <strategy>` — the operator's answer to SELECT STRATEGY.
struct UseStrategy {
  std::uint64_t command_id = 0;
  std::string strategy;
  friend bool operator==(const UseStrategy& a, const UseStrategy& b) {
    return a.command_id == b.command_id && a.strategy == b.strategy;
  }
};

// ---- robot to operator -----------------------------------------------------------------

/// `POSITION <x> <y> <confidence>` — the answer to QUERY POSITION; confidence in [0, 1].
struct Position {
  Number x;
  Number y;
  Number confidence;
  friend bool operator==(const Position& a, const Position& b) {
    return a.x == b.x && a.y == b.y && a.confidence == b.confidence;
  }
};
/// `SELECT STRATEGY FOR <cmd_id> [<s1>, ..., <sn>]` — the robot offers the strategies it
/// knows for a USE OBJECT command (at least one).
struct SelectStrategy {
  std::uint64_t command_id = 0;
  std::vector<std::string> strategies;
  friend bool operator==(const SelectStrategy& a, const SelectStrategy& b) {
    return a.command_id == b.command_id && a.strategies == b.strategies;
  }
};
/// `OK COMMAND <id> QUEUED|STARTED|COMPLETED`.
struct Ok {
  std::uint64_t command_id = 0;
  Progress progress = Progress::Completed;
  friend bool operator==(const Ok& a, const Ok& b) {
    return a.command_id == b.command_id && a.progress == b.progress;
  }
};
/// `KO COMMAND <id> <code> <reason>`, or `KO <code> <reason>` for a refusal that belongs
/// to no command (e.g. the server is full). The reason may be empty.
struct Ko {
  std::optional<std::uint64_t> command_id;
  int code = code::kSyntax;  ///< 400..599, see rcp::code
  std::string reason;
  friend bool operator==(const Ko& a, const Ko& b) {
    return a.command_id == b.command_id && a.code == b.code && a.reason == b.reason;
  }
};
/// `SENSOR <label> [<value> ...]` — one data line of a QUERY SENSOR answer; values are
/// words (no spaces), e.g. `left_sole=12.5`.
struct SensorData {
  std::string label;
  std::vector<std::string> values;
  friend bool operator==(const SensorData& a, const SensorData& b) {
    return a.label == b.label && a.values == b.values;
  }
};
/// `PARAM <name> <value>` — the data line of a QUERY PARAM answer; the value is the rest
/// of the line.
struct ParamData {
  std::string name;
  std::string value;
  friend bool operator==(const ParamData& a, const ParamData& b) {
    return a.name == b.name && a.value == b.value;
  }
};

// ---- notifications (unsolicited; every line starts with NOTIFY) ------------------------

/// `NOTIFY SKILL REQUIRED FOR <cmd_id> OBJECT(<id>) [<task>]` — no learned skill serves a
/// USE OBJECT command; a teacher has to show one. The task (rhr) is the one the robot
/// asked the store's teachers for.
struct NotifySkillRequired {
  std::uint64_t command_id = 0;
  std::string object;
  std::string task;  ///< empty: no request filed (no task known)
  friend bool operator==(const NotifySkillRequired& a, const NotifySkillRequired& b) {
    return a.command_id == b.command_id && a.object == b.object && a.task == b.task;
  }
};
/// `NOTIFY SKILL READY <skill> OBJECT(<id>)` — a skill for the object is now in the store.
struct NotifySkillReady {
  std::string skill;
  std::string object;
  friend bool operator==(const NotifySkillReady& a, const NotifySkillReady& b) {
    return a.skill == b.skill && a.object == b.object;
  }
};
/// `NOTIFY STATE <name> <value>` — a state change, e.g. `NOTIFY STATE CONTROL alice`; the
/// value is the rest of the line.
struct NotifyState {
  std::string name;
  std::string value;
  friend bool operator==(const NotifyState& a, const NotifyState& b) {
    return a.name == b.name && a.value == b.value;
  }
};
/// `NOTIFY SENSOR <label> [<value> ...]` — a sensor event (same shape as SENSOR).
struct NotifySensor {
  std::string label;
  std::vector<std::string> values;
  friend bool operator==(const NotifySensor& a, const NotifySensor& b) {
    return a.label == b.label && a.values == b.values;
  }
};
/// `NOTIFY MESSAGE <text>` — text for the operator to read.
struct NotifyMessage {
  std::string text;
  friend bool operator==(const NotifyMessage& a, const NotifyMessage& b) {
    return a.text == b.text;
  }
};

/// `NOTIFY SKILL REFUSED <skill> OBJECT(<id>) <reason>` (rhr) — a new version of a skill
/// reached the robot from the store and failed the robot's own check (malformed, not
/// certified stable); the robot keeps what it had. The reason is the rest of the line.
struct NotifySkillRefused {
  std::string skill;
  std::string object;
  std::string reason;
  friend bool operator==(const NotifySkillRefused& a, const NotifySkillRefused& b) {
    return a.skill == b.skill && a.object == b.object && a.reason == b.reason;
  }
};

// ---- rhr's extensions, operator to robot -----------------------------------------------

/// `REJECT SKILL <skill> OBJECT(<id>) <reason>` (rhr) — the operator rejects the skill's
/// reproduction (seed §5.3, refinement by the operator): the robot asks the store's
/// teachers for a better version, with the reason. The reason is the rest of the line.
struct RejectSkill {
  std::string skill;
  std::string object;
  std::string reason;
  friend bool operator==(const RejectSkill& a, const RejectSkill& b) {
    return a.skill == b.skill && a.object == b.object && a.reason == b.reason;
  }
};

/// One RCP line, whichever end sends it.
using Command =
    std::variant<Connect, Disconnect, ControlBegin, ControlEnd, Move, Stop, Direct, QueryParam, Set,
                 QuerySensor, QueryPosition, Position, GotoObject, GotoPoint, GrabObject, UseObject,
                 DropObject, SelectStrategy, UseStrategy, Ok, Ko, SensorData, ParamData,
                 NotifySkillRequired, NotifySkillReady, NotifyState, NotifySensor, NotifyMessage,
                 NotifySkillRefused, RejectSkill,
                 RunBehaviour>;

/// The first keyword of a line.
enum class Verb {
  Connect,
  Disconnect,
  Control,
  Move,
  Stop,
  Direct,
  Query,
  Set,
  Position,
  Goto,
  Grab,
  Use,
  Drop,
  Select,
  Ok,
  Ko,
  Sensor,
  Param,
  Notify,
  Reject,  ///< rhr: REJECT SKILL
  Run,
};

/// Who sends a kind of line. Either end numbers the commands it receives.
enum class Origin { Operator, Robot };

/// Upper-case spelling of a verb, e.g. "GRAB".
std::string_view to_string(Verb verb);
/// QUEUED, STARTED or COMPLETED.
std::string_view to_string(Progress progress);
/// The verb a command line starts with.
Verb verb_of(const Command& command);
/// The verb the first word of `line` names (any letter case); nullopt for anything else.
/// Never fails on any bytes.
std::optional<Verb> verb_of(std::string_view line);
/// Which end sends this kind of line.
Origin origin_of(const Command& command);

/// Why a line is not RCP. `code` is the KO code to answer with (500 shape, 501 argument,
/// 503 too long); `column` is the 1-based byte where the problem is (one past the end for
/// a missing word); `message` is for people and holds only printable text.
struct ParseError {
  int code = code::kSyntax;
  std::size_t column = 1;
  std::string message;
};

/// A Command or the ParseError that prevented one.
class ParseResult {
 public:
  /// Success.
  ParseResult(Command command) : value_(std::move(command)) {}  // NOLINT: implicit on purpose
  /// Failure.
  ParseResult(ParseError error) : value_(std::move(error)) {}  // NOLINT: implicit on purpose

  bool ok() const { return value_.index() == 0; }
  explicit operator bool() const { return ok(); }
  /// The command; only when ok().
  const Command& value() const { return std::get<Command>(value_); }
  Command& value() { return std::get<Command>(value_); }
  /// The error; only when !ok().
  const ParseError& error() const { return std::get<ParseError>(value_); }

 private:
  std::variant<Command, ParseError> value_;
};

/// Parses one line. The LF or CR LF that ended it may be left on. Lines longer than
/// `max_line` bytes (terminator not counted) fail with code 503. Total: any bytes —
/// NUL, binary, huge — give a ParseError, never a crash; time is linear in the length.
ParseResult parse(std::string_view line, std::size_t max_line = kMaxLine);

/// The canonical line for a command, without terminator: keywords in upper case, one
/// space between words, numbers with their Number::decimals (by default the shortest
/// decimal that reads back as the same double, rounded only below ~1e-20).
/// parse(format(c)) == c for every valid c with default decimals, and format(parse(l)) == l
/// for every line l written this way. Throws
/// std::invalid_argument, naming the field, when a field could not be read back (a name
/// with a space, a keyword that is not one, a number out of range, text with a control
/// character or with spaces at either end, a line over kMaxLine).
std::string format(const Command& command);

/// Whether `text` is a name (profile, user, label, object id, strategy, parameter) by the
/// grammar's `name` rule: 1 to kMaxName bytes of letters, digits and `_-.:/@`, with nothing
/// around it (no blanks, no terminator). Exactly what parse() takes as the strategy of
/// `USE STRATEGY FOR <cmd_id> <strategy>`, so a name can be checked without building a
/// line. Never fails on any bytes.
bool is_name(std::string_view text);

/// The value of `text` read as one of the codec's numbers, as parse() reads each number of
/// a line: `["-"] 1*DIGIT ["." 1*DIGIT]`, at most kMaxNumber characters and 30 decimals,
/// and all of `text` (no blanks, `+`, exponent, `inf` or `nan`). nullopt for anything
/// else. Ranges are the caller's: parse() further keeps coordinates (POSITION, GOTO) within
/// kMaxCoordinate and MOVE counts within their movement's limits.
std::optional<double> parse_number(std::string_view text);

/// `text` made safe to embed in a line: control bytes and invalid UTF-8 become `?`,
/// at most `max_bytes` bytes (cut at a character boundary), spaces at the ends trimmed.
std::string sanitize(std::string_view text, std::size_t max_bytes = 256);

}  // namespace rhr::sdk::rcp
