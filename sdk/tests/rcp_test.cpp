// The RCP codec: every line of Table 3.2 and of rhr's additions parsed and formatted,
// generated round trips of every kind, and bad input, each refused with a code and a
// column.
#include "rhr/sdk/rcp.hpp"

#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace rhr::sdk::rcp {
// Lets GoogleTest print commands as their lines.
void PrintTo(const Command& c, std::ostream* os) {
  try {
    *os << "`" << format(c) << "`";
  } catch (const std::invalid_argument& e) {
    *os << "<unformattable: " << e.what() << ">";
  }
}
}  // namespace rhr::sdk::rcp

namespace {

using namespace rhr::sdk::rcp;

Command parsed(const std::string& line) {
  const ParseResult r = parse(line);
  if (!r) {
    ADD_FAILURE() << "'" << line << "': " << r.error().code << " at column " << r.error().column
                  << ": " << r.error().message;
    return Command{Stop{}};
  }
  return r.value();
}

ParseError failure(const std::string& line, std::size_t max_line = kMaxLine) {
  const ParseResult r = parse(line, max_line);
  if (r) {
    ADD_FAILURE() << "'" << line << "' parsed as `" << format(r.value()) << "`";
    return {};
  }
  return r.error();
}

// ---- every command, as docs/rcp.md writes it ------------------------------------------

struct Example {
  const char* line;
  Command command;
};

const std::vector<Example>& examples() {
  static const std::vector<Example> all = {
      {"CONNECT operator", Connect{"operator", {}, {}}},
      {"CONNECT operator alice s3cret", Connect{"operator", "alice", "s3cret"}},
      {"CONNECT observer bob pass with blanks", Connect{"observer", "bob", "pass with blanks"}},
      {"DISCONNECT", Disconnect{}},
      {"CONTROL BEGIN", ControlBegin{}},
      {"CONTROL END", ControlEnd{}},
      {"MOVE WALKING FORWARD 3 STEPS", Move{"WALKING", "FORWARD", 3, "STEPS"}},
      {"MOVE WALKING BACKWARD 1 STEPS", Move{"WALKING", "BACKWARD", 1, "STEPS"}},
      {"MOVE TURNING LEFT 90 DEGREES", Move{"TURNING", "LEFT", 90, "DEGREES"}},
      {"MOVE TURNING RIGHT 12.5 DEGREES", Move{"TURNING", "RIGHT", 12.5, "DEGREES"}},
      {"MOVE HEAD UP 10 DEGREES", Move{"HEAD", "UP", 10, "DEGREES"}},
      {"MOVE HEAD DOWN 4 DEGREES", Move{"HEAD", "DOWN", 4, "DEGREES"}},
      {"MOVE HEAD LEFT 30 DEGREES", Move{"HEAD", "LEFT", 30, "DEGREES"}},
      {"MOVE HEAD RIGHT 0.25 DEGREES", Move{"HEAD", "RIGHT", 0.25, "DEGREES"}},
      {"MOVE BOWING DOWN 20 DEGREES", Move{"BOWING", "DOWN", 20, "DEGREES"}},
      {"STOP", Stop{}},
      {"DIRECT locomotion gait slow", Direct{"locomotion gait slow"}},
      {"QUERY PARAM walk.step_length", QueryParam{"walk.step_length"}},
      {"SET walk.step_length 0.04", Set{"walk.step_length", "0.04"}},
      {"QUERY SENSOR", QuerySensor{}},
      {"QUERY SENSOR [encoders]", QuerySensor{{"encoders"}}},
      {"QUERY SENSOR [contacts, grips, imu]", QuerySensor{{"contacts", "grips", "imu"}}},
      {"QUERY POSITION", QueryPosition{}},
      {"POSITION 1.25 -0.5 0.9", Position{1.25, -0.5, 0.9}},
      {"GOTO OBJECT(cup)", GotoObject{"cup"}},
      {"GOTO 2 -1.5", GotoPoint{2, -1.5}},
      {"GRAB OBJECT(cup)", GrabObject{"cup"}},
      {"USE OBJECT(door_handle)", UseObject{"door_handle", ""}},
      {"USE OBJECT(spoon) reach-grasp-spoon", UseObject{"spoon", "reach-grasp-spoon"}},
      {"DROP OBJECT(cup)", DropObject{"cup"}},
      {"SELECT STRATEGY FOR 7 [pour_left, pour_right]",
       SelectStrategy{7, {"pour_left", "pour_right"}}},
      {"USE STRATEGY FOR 7 pour_left", UseStrategy{7, "pour_left"}},
      {"OK COMMAND 3 QUEUED", Ok{3, Progress::Queued}},
      {"OK COMMAND 3 STARTED", Ok{3, Progress::Started}},
      {"OK COMMAND 3 COMPLETED", Ok{3, Progress::Completed}},
      {"KO COMMAND 4 502 GRAB is not available in this graph",
       Ko{4, 502, "GRAB is not available in this graph"}},
      {"KO 421 the server is full", Ko{std::nullopt, 421, "the server is full"}},
      {"KO COMMAND 9 450", Ko{9, 450, ""}},
      {"SENSOR encoders 0.523599 0.000000", SensorData{"encoders", {"0.523599", "0.000000"}}},
      {"SENSOR imu", SensorData{"imu", {}}},
      {"PARAM walk.step_length 0.04", ParamData{"walk.step_length", "0.04"}},
      {"NOTIFY SKILL REQUIRED FOR 12 OBJECT(door_handle)",
       NotifySkillRequired{12, "door_handle", ""}},
      {"NOTIFY SKILL REQUIRED FOR 12 OBJECT(spoon) reach-grasp-spoon",
       NotifySkillRequired{12, "spoon", "reach-grasp-spoon"}},
      {"NOTIFY SKILL REFUSED pour OBJECT(cup) not certified stable: component 1",
       NotifySkillRefused{"pour", "cup", "not certified stable: component 1"}},
      {"REJECT SKILL pour OBJECT(cup) spilled over the rim",
       RejectSkill{"pour", "cup", "spilled over the rim"}},
      {"NOTIFY SKILL READY open_door OBJECT(door_handle)",
       NotifySkillReady{"open_door", "door_handle"}},
      {"NOTIFY STATE CONTROL alice", NotifyState{"CONTROL", "alice"}},
      {"NOTIFY SENSOR contacts left_sole=0", NotifySensor{"contacts", {"left_sole=0"}}},
      {"NOTIFY MESSAGE battery at 20 %", NotifyMessage{"battery at 20 %"}},
      {"RUN BEHAVIOUR fetch_antenna", RunBehaviour{"fetch_antenna"}},
  };
  return all;
}

TEST(Rcp, EveryExampleParsesAndFormats) {
  for (const auto& e : examples()) {
    SCOPED_TRACE(e.line);
    EXPECT_EQ(parsed(e.line), e.command);
    EXPECT_EQ(format(e.command), e.line);
  }
}

TEST(Rcp, EveryAlternativeHasAnExample) {
  std::vector<bool> seen(std::variant_size_v<Command>, false);
  for (const auto& e : examples()) seen[e.command.index()] = true;
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_TRUE(seen[i]) << "alternative " << i;
}

TEST(Rcp, VerbsAndOrigins) {
  EXPECT_EQ(verb_of(Command{UseStrategy{1, "s"}}), Verb::Use);
  EXPECT_EQ(verb_of(Command{QuerySensor{}}), Verb::Query);
  EXPECT_EQ(verb_of(Command{RunBehaviour{"b"}}), Verb::Run);
  EXPECT_EQ(origin_of(Command{RunBehaviour{"b"}}), Origin::Operator);
  EXPECT_EQ(verb_of("run behaviour x"), Verb::Run);
  EXPECT_EQ(to_string(Verb::Grab), "GRAB");
  EXPECT_EQ(verb_of("  grab whatever"), Verb::Grab);
  EXPECT_EQ(verb_of("xyzzy"), std::nullopt);
  EXPECT_EQ(verb_of(std::string("\0\xff", 2)), std::nullopt);
  EXPECT_EQ(verb_of(""), std::nullopt);
  EXPECT_EQ(origin_of(Command{Move{"HEAD", "UP", 1, "DEGREES"}}), Origin::Operator);
  EXPECT_EQ(origin_of(Command{SelectStrategy{1, {"a"}}}), Origin::Robot);
  EXPECT_EQ(origin_of(Command{NotifyMessage{"x"}}), Origin::Robot);
  EXPECT_TRUE(is_transient(code::kBusy));
  EXPECT_FALSE(is_transient(code::kUnavailable));
}

TEST(Rcp, KeywordsAreCaseInsensitiveAndBlanksFlexible) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"connect Operator", "CONNECT Operator"},
      {"  Control\tBegin  ", "CONTROL BEGIN"},
      {"move head left 30 degrees", "MOVE HEAD LEFT 30 DEGREES"},
      {"MOVE bowing Down 020.50 degrees", "MOVE BOWING DOWN 20.50 DEGREES"},
      {"query sensor [ encoders ,grips ]", "QUERY SENSOR [encoders, grips]"},
      {"query sensor encoders, grips", "QUERY SENSOR [encoders, grips]"},
      {"QUERY SENSOR []", "QUERY SENSOR"},
      {"grab object ( Cup-1 )", "GRAB OBJECT(Cup-1)"},
      {"GRAB OBJECT (cup)", "GRAB OBJECT(cup)"},
      {"goto object(cup)", "GOTO OBJECT(cup)"},
      {"GOTO -0.0 1.50", "GOTO -0.0 1.50"},
      {"select strategy for 007 [a,b]", "SELECT STRATEGY FOR 7 [a, b]"},
      {"DIRECT   two  spaces\tkept   ", "DIRECT two  spaces\tkept"},
      {"ok command 5 completed\r\n", "OK COMMAND 5 COMPLETED"},
      {"STOP\r", "STOP"},
      {"ko command 1 450   stopped by command 6  ", "KO COMMAND 1 450 stopped by command 6"},
      {"notify skill ready s1 object(o1)", "NOTIFY SKILL READY s1 OBJECT(o1)"},
      {"DIRECT caf\xc3\xa9 \xe2\x82\xac", "DIRECT caf\xc3\xa9 \xe2\x82\xac"},
  };
  for (const auto& [in, canonical] : cases) {
    SCOPED_TRACE(in);
    EXPECT_EQ(format(parsed(in)), canonical);
  }
}

// ---- bad input: each a ParseError with its code and column ---------------------------

struct Bad {
  std::string line;
  int code;
  std::size_t column;
  const char* message_part;
};

TEST(Rcp, BadInputIsRefusedWithCodeAndColumn) {
  const std::vector<Bad> cases = {
      {"", 500, 1, "empty command"},
      {" \t ", 500, 1, "empty command"},
      {"xyzzy 42", 500, 1, "unknown command 'xyzzy'"},
      {"  FLY AWAY", 500, 3, "unknown command 'FLY'"},
      {"CONNECT", 500, 8, "usage: CONNECT <profile> [<user> <password>]"},
      {"CONNECT a b", 500, 12, "usage: CONNECT <profile> [<user> <password>]"},
      {"CONNECT a b!c pw", 501, 11, "user 'b!c' is not a name"},
      {"CONNECT bad!name", 501, 9, "is not a name"},
      {"DISCONNECT now", 500, 12, "usage: DISCONNECT"},
      {"CONTROL", 500, 8, "usage: CONTROL BEGIN | CONTROL END"},
      {"CONTROL SOMETIMES", 500, 9, "usage: CONTROL"},
      {"MOVE HEAD LEFT 30", 500, 18, "usage: MOVE HEAD UP|DOWN|LEFT|RIGHT <count> DEGREES"},
      {"MOVE HEAD LEFT 30 DEGREES NOW", 500, 27, "usage: MOVE HEAD"},
      {"MOVE HEAD SIDEWAYS 30 DEGREES", 500, 11, "direction must be UP, DOWN, LEFT or RIGHT"},
      {"MOVE HEAD LEFT -5 DEGREES", 501, 16, "count must be a number of degrees in [0, 360]"},
      {"MOVE HEAD LEFT 361 DEGREES", 501, 16, "[0, 360]"},
      {"MOVE HEAD LEFT inf DEGREES", 501, 16, "[0, 360]"},
      {"MOVE HEAD LEFT nan DEGREES", 501, 16, "[0, 360]"},
      {"MOVE HEAD LEFT 1e3 DEGREES", 501, 16, "[0, 360]"},
      {"MOVE HEAD LEFT .5 DEGREES", 501, 16, "[0, 360]"},
      {"MOVE HEAD LEFT 5. DEGREES", 501, 16, "[0, 360]"},
      {"MOVE HEAD LEFT 30 STEPS", 500, 19, "usage: MOVE HEAD"},
      {"MOVE WALKING FORWARD 2.5 STEPS", 501, 22, "whole number of steps"},
      {"MOVE WALKING FORWARD 1001 STEPS", 501, 22, "[0, 1000]"},
      {"MOVE WALKING LEFT 2 STEPS", 500, 14, "FORWARD or BACKWARD"},
      {"MOVE TURNING UP 2 DEGREES", 500, 14, "LEFT or RIGHT"},
      {"MOVE BOWING DOWN 2000000 DEGREES", 501, 18, "[0, 1000000]"},
      {"MOVE 12 DOWN 2 DEGREES", 500, 6, "not a keyword"},
      {"MOVE BOWING D-OWN 2 DEGREES", 500, 13, "not a keyword"},
      {"MOVE HEAD LEFT " + std::string(41, '1') + " DEGREES", 501, 16, "[0, 360]"},
      {"DIRECT", 500, 7, "usage: DIRECT"},
      {"QUERY", 500, 6, "usage: QUERY POSITION"},
      {"QUERY POSITION NOW", 500, 16, "usage: QUERY"},
      {"QUERY PARAM", 500, 12, "usage: QUERY"},
      {"QUERY PARAM a=b", 501, 13, "is not a name"},
      {"QUERY SENSOR [encoders", 500, 23, "expected ',' or ']'"},
      {"QUERY SENSOR [encoders,]", 500, 24, "expected a sensor label"},
      {"QUERY SENSOR [enc!oders]", 500, 18, "expected ',' or ']'"},
      {"QUERY SENSOR [encoders] extra", 500, 25, "usage: QUERY"},
      {"QUERY SENSOR [" + std::string(129, 'a') + "]", 501, 15, "longer than 128"},
      {"SET name", 500, 9, "usage: SET"},
      {"SET", 500, 4, "usage: SET"},
      {"POSITION 1 2", 500, 13, "usage: POSITION"},
      {"POSITION 1 2 3 4", 500, 16, "usage: POSITION"},
      {"POSITION 1 2 1.5", 501, 14, "confidence must be in [0, 1]"},
      {"POSITION 1e10 2 1", 501, 10, "x must be a decimal number"},
      {"POSITION 2000000000 2 1", 501, 10, "[-1e9, 1e9]"},
      {"GOTO 1", 500, 7, "usage: GOTO"},
      {"GOTO one two", 501, 6, "x must be"},
      {"GOTO OBJECT cup", 500, 13, "expected '(' after OBJECT"},
      {"GRAB OBJECT cup", 500, 13, "expected '(' after OBJECT"},
      {"GRAB OBJECT(cup", 500, 16, "expected ')'"},
      {"GRAB OBJECT()", 500, 13, "expected an object id"},
      {"GRAB OBJECT(c u p)", 500, 15, "expected ')'"},
      {"GRAB OBJECT(cup) now", 500, 18, "usage: GRAB"},
      {"GRAB", 500, 5, "usage: GRAB OBJECT(<id>)"},
      {"GRAB cup", 500, 6, "usage: GRAB"},
      {"DROP OBJECT[cup]", 500, 12, "expected '('"},
      {"RUN BEHAVIOUR", 500, 14, "usage: RUN BEHAVIOUR <name>"},
      {"RUN fetch", 500, 10, "usage: RUN BEHAVIOUR"},
      {"RUN BEHAVIOUR a b", 500, 17, "usage: RUN BEHAVIOUR"},
      {"RUN BEHAVIOUR a*b", 501, 15, "behaviour 'a*b' is not a name"},
      {"USE OBJECT", 500, 11, "expected '('"},
      {"USE STRATEGY FOR x s", 501, 18, "command id 'x'"},
      {"USE STRATEGY FOR 99999999999999999999 s", 501, 18, "below 2^64"},
      {"USE STRATEGY FOR 1", 500, 19, "usage: USE STRATEGY"},
      {"USE STRATEGY 1 s", 500, 14, "usage: USE STRATEGY"},
      {"SELECT STRATEGY FOR 1", 500, 22, "usage: SELECT"},
      {"SELECT STRATEGY FOR 1 []", 500, 24, "expected at least one strategy"},
      {"SELECT STRATEGY FOR 1 a, b", 500, 23, "usage: SELECT"},
      {"OK COMMAND 1 DONE", 500, 14, "usage: OK"},
      {"OK 1 COMPLETED", 500, 4, "usage: OK"},
      {"KO COMMAND 1 42 short code", 501, 14, "three digits"},
      {"KO COMMAND 1 200 not an error", 501, 14, "three digits"},
      {"KO", 500, 3, "usage: KO"},
      {"SENSOR", 500, 7, "usage: SENSOR"},
      {"PARAM x", 500, 8, "usage: PARAM"},
      {"NOTIFY", 500, 7, "usage: NOTIFY"},
      {"NOTIFY SKILL LOST", 500, 14, "usage: NOTIFY"},
      {"NOTIFY SKILL REQUIRED FOR 3", 500, 28, "usage: NOTIFY SKILL REQUIRED"},
      {"NOTIFY MESSAGE", 500, 15, "usage: NOTIFY MESSAGE"},
      {std::string("CONNECT op\0erator", 17), 500, 11, "control byte 0x00 at column 11"},
      {std::string("\x01\x02\xff", 3), 500, 1, "control byte 0x01"},
      {"CONNECT \xff\xfe", 500, 9, "byte 0xFF at column 9 is not valid UTF-8"},
      {"DIRECT \xc0\xaf", 500, 8, "not valid UTF-8"},      // overlong '/'
      {"DIRECT \xed\xa0\x80", 500, 8, "not valid UTF-8"},  // a surrogate
      {"DIRECT caf\xc3", 500, 11, "not valid UTF-8"},      // truncated sequence
      {"STOP\nSTOP", 500, 5, "control byte 0x0A"},         // no second line inside one
      {"STOP\r\r", 500, 5, "control byte 0x0D"},
      {"DIRECT a\x7f", 500, 9, "control byte 0x7F"},
  };
  for (const auto& b : cases) {
    SCOPED_TRACE(b.line);
    const ParseError e = failure(b.line);
    EXPECT_EQ(e.code, b.code) << e.message;
    EXPECT_EQ(e.column, b.column) << e.message;
    EXPECT_NE(e.message.find(b.message_part), std::string::npos) << e.message;
  }
}

TEST(Rcp, OverlongLines) {
  const std::string at_limit = "DIRECT " + std::string(kMaxLine - 7, 'x');
  ASSERT_EQ(at_limit.size(), kMaxLine);
  EXPECT_TRUE(parse(at_limit));
  EXPECT_TRUE(parse(at_limit + "\r\n")) << "the terminator does not count";
  const ParseError e = failure(at_limit + "x");
  EXPECT_EQ(e.code, code::kLineTooLong);
  EXPECT_EQ(e.column, kMaxLine + 1);
  EXPECT_EQ(e.message, "line is 4097 bytes; the limit is 4096");

  const ParseError mb = failure(std::string(1 << 20, 'A'));
  EXPECT_EQ(mb.code, code::kLineTooLong);
  const ParseError small = failure("QUERY POSITION", 10);
  EXPECT_EQ(small.message, "line is 14 bytes; the limit is 10");
}

TEST(Rcp, ListsThatWouldGrowPastTheLimitAreRefused) {
  // Found by the fuzzer: "a,a,...": 3,600 bytes read, but written back with ", " between
  // items the line is 5,400 bytes, which format could not produce.
  std::string labels = "a";
  while (labels.size() < 3590) labels += ",a";
  const std::string line = "QUERY SENSOR " + labels;
  ASSERT_LE(line.size(), kMaxLine);
  const ParseError e = failure(line);
  EXPECT_EQ(e.code, code::kLineTooLong);
  EXPECT_NE(e.message.find("would be 5"), std::string::npos) << e.message;

  // The same list with room to grow still parses, and formats to the canonical form.
  std::string fits = "a";
  while (fits.size() < 2000) fits += ",a";
  const ParseResult r = parse("QUERY SENSOR " + fits);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_LE(format(r.value()).size(), kMaxLine);
}

TEST(Rcp, NumbersWithMoreDecimalsThanFormatWritesAreRefused) {
  // Found by the fuzzer: a count with 34 decimals parsed, and format refused to write it.
  const std::string tiny = "0." + std::string(33, '0') + "5";
  const ParseError e = failure("MOVE BOWING DOWN " + tiny + " DEGREES");
  EXPECT_EQ(e.code, code::kBadArgument) << e.message;
  EXPECT_EQ(e.column, 18u);
  const ParseResult thirty = parse("MOVE BOWING DOWN 0." + std::string(29, '0') + "5 DEGREES");
  ASSERT_TRUE(thirty) << thirty.error().message;
  EXPECT_EQ(format(thirty.value()), "MOVE BOWING DOWN 0." + std::string(29, '0') + "5 DEGREES");
}

TEST(Rcp, MessagesAreAlwaysPrintable) {
  // An unknown word made of odd bytes is quoted with the odd bytes replaced.
  const std::string line = "\xe2\x82\xac\xe2\x82\xac" + std::string(100, 'z');
  const ParseError e = failure(line);
  EXPECT_EQ(e.code, code::kSyntax);
  EXPECT_LE(e.message.size(), 80u) << "the echoed word is cut";
  EXPECT_EQ(sanitize("a\tb\x01\xff c  "), "a?b?? c");
  EXPECT_EQ(sanitize("\xe2\x82\xac\xe2\x82\xac", 4), "\xe2\x82\xac") << "cut at a character";
}

TEST(Rcp, FormatRefusesWhatCouldNotBeReadBack) {
  const std::vector<Command> bad = {
      Connect{"", {}, {}},
      Connect{"two words", {}, {}},
      Connect{"operator", "alice", ""},
      Connect{"operator", "", "pw"},
      Connect{std::string(129, 'a'), {}, {}},
      Move{"HEAD", "SIDEWAYS", 1, "DEGREES"},
      Move{"HEAD", "UP", 400, "DEGREES"},
      Move{"HEAD", "UP", -1, "DEGREES"},
      Move{"HEAD", "UP", std::nan(""), "DEGREES"},
      Move{"WALKING", "FORWARD", 1.5, "STEPS"},
      Move{"HEAD", "UP", 1, "STEPS"},
      Move{"BOW ING", "DOWN", 1, "DEGREES"},
      Direct{""},
      Direct{" padded"},
      Direct{"two\nlines"},
      Set{"x", ""},
      QuerySensor{{"a,b"}},
      Position{1, 2, 1.5},
      Position{std::numeric_limits<double>::infinity(), 0, 0},
      GotoPoint{2e9, 0},
      GrabObject{"cup)"},
      SelectStrategy{1, {}},
      Ko{1, 200, "x"},
      Ko{1, 500, "line\r"},
      SensorData{"imu", {"two words"}},
      SensorData{"imu", {""}},
      NotifyMessage{std::string(kMaxLine, 'x')},
  };
  for (const auto& c : bad) {
    EXPECT_THROW(format(c), std::invalid_argument) << c.index();
  }
  EXPECT_EQ(format(Command{Move{"head", "left", 3, "degrees"}}), "MOVE HEAD LEFT 3 DEGREES")
      << "keywords are written in upper case";
}

TEST(Rcp, NumbersKeepTheirWrittenDecimals) {
  EXPECT_EQ(format(parsed("POSITION 0.000 -0.500 1.00")), "POSITION 0.000 -0.500 1.00");
  EXPECT_EQ(format(Command{Position{{0, 3}, {0.12345, 3}, {1, 2}}}), "POSITION 0.000 0.123 1.00");
  EXPECT_EQ(format(Command{GotoPoint{{2.5, 0}, {-0.25, -1}}}), "GOTO 2 -0.25") << "rounded";
  EXPECT_EQ(parsed("GOTO 1.50 2"), (Command{GotoPoint{1.5, 2}})) << "equal by value";
  EXPECT_THROW(format(Command{GotoPoint{{1, 31}, 0}}), std::invalid_argument);
}

TEST(Rcp, NumbersReadBackExactly) {
  for (double v : {0.1, 1.0 / 3, -123456.789, 1e-7, 999999999.5, -0.0, 5e-324, 1e-20}) {
    const std::string line = format(Command{GotoPoint{v, 0}});
    const ParseResult r = parse(line);
    ASSERT_TRUE(r) << line;
    const double back = std::get<GotoPoint>(r.value()).x.value;
    if (std::abs(v) >= 1e-15) {
      EXPECT_EQ(back, v) << line;
    } else {
      EXPECT_NEAR(back, v, 1e-30) << line << ": tiny values are rounded";
    }
    EXPECT_LE(line.size(), 5 + kMaxNumber + 2);
  }
}

// ---- generated round trips ------------------------------------------------------------

class Generator {
 public:
  explicit Generator(std::uint32_t seed) : rng_(seed) {}

  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  std::string name() {
    static const std::string chars =
        "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.:/@";
    std::string s(static_cast<std::size_t>(1 + pick(pick(10) == 0 ? 128 : 12)), 'a');
    for (char& c : s) c = chars[static_cast<std::size_t>(pick(static_cast<int>(chars.size())))];
    return s;
  }
  std::string keyword() {
    static const std::string first = "ABCDEFGHIJKLMNOPQRSTUVWXYZ";
    static const std::string rest = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_";
    std::string s(1, first[static_cast<std::size_t>(pick(26))]);
    const int n = pick(12);
    for (int i = 0; i < n; ++i) s += rest[static_cast<std::size_t>(pick(37))];
    return s;
  }
  std::string word() {
    std::string s;
    const int n = 1 + pick(12);
    for (int i = 0; i < n; ++i) s += static_cast<char>(0x21 + pick(0x7e - 0x20));
    return s;
  }
  // Printable text with inner blanks and some multi-byte characters.
  std::string text() {
    static const std::vector<std::string> pieces = {"\xc3\xa9", "\xe2\x82\xac", "\xf0\x9f\x9a\x80",
                                                    " ",        "\t",           "  "};
    std::string s = word();
    const int n = pick(6);
    for (int i = 0; i < n; ++i) {
      s += pick(3) == 0 ? pieces[static_cast<std::size_t>(pick(6))] : word();
    }
    return s + word();
  }
  std::vector<std::string> names(int min) {
    std::vector<std::string> v;
    const int n = min + pick(5);
    for (int i = 0; i < n; ++i) v.push_back(name());
    return v;
  }
  std::vector<std::string> words() {
    std::vector<std::string> v;
    const int n = pick(6);
    for (int i = 0; i < n; ++i) v.push_back(word());
    return v;
  }
  std::uint64_t id() {
    return pick(4) == 0 ? std::uniform_int_distribution<std::uint64_t>()(rng_)
                        : static_cast<std::uint64_t>(pick(100000));
  }
  double real(double lo, double hi) {
    switch (pick(3)) {
      case 0:
        return std::uniform_real_distribution<double>(lo, hi)(rng_);  // 17 digits
      case 1:
        return std::round(std::uniform_real_distribution<double>(lo, hi)(rng_) * 1000) / 1000;
      default:
        return std::floor(std::uniform_real_distribution<double>(lo, hi)(rng_));
    }
  }
  double coordinate() { return real(-kMaxCoordinate, kMaxCoordinate); }
  Move move() {
    switch (pick(4)) {
      case 0:
        return {"WALKING", pick(2) ? "FORWARD" : "BACKWARD", std::floor(real(0, 1000.9)), "STEPS"};
      case 1:
        return {"TURNING", pick(2) ? "LEFT" : "RIGHT", real(0, 360), "DEGREES"};
      case 2: {
        static const char* const d[] = {"UP", "DOWN", "LEFT", "RIGHT"};
        return {"HEAD", d[pick(4)], real(0, 360), "DEGREES"};
      }
      default: {
        std::string type = keyword();
        while (type == "WALKING" || type == "TURNING" || type == "HEAD") type = keyword();
        return {type, keyword(), real(0, 1e6), keyword()};
      }
    }
  }
  Progress progress() { return static_cast<Progress>(pick(3)); }

  Command command(std::size_t kind) {
    switch (kind) {
      case 0:
        if (pick(2)) return Connect{name(), {}, {}};
        return Connect{name(), name(), name()};
      case 1:
        return Disconnect{};
      case 2:
        return ControlBegin{};
      case 3:
        return ControlEnd{};
      case 4:
        return move();
      case 5:
        return Stop{};
      case 6:
        return Direct{text()};
      case 7:
        return QueryParam{name()};
      case 8:
        return Set{name(), text()};
      case 9:
        return QuerySensor{names(0)};
      case 10:
        return QueryPosition{};
      case 11:
        return Position{coordinate(), coordinate(), real(0, 1)};
      case 12:
        return GotoObject{name()};
      case 13:
        return GotoPoint{coordinate(), coordinate()};
      case 14:
        return GrabObject{name()};
      case 15:
        return UseObject{name(), pick(2) ? std::string() : name()};
      case 16:
        return DropObject{name()};
      case 17:
        return SelectStrategy{id(), names(1)};
      case 18:
        return UseStrategy{id(), name()};
      case 19:
        return Ok{id(), progress()};
      case 20: {
        Ko ko{std::nullopt, 400 + pick(200), pick(4) == 0 ? std::string() : text()};
        if (pick(4) != 0) ko.command_id = id();
        return ko;
      }
      case 21:
        return SensorData{name(), words()};
      case 22:
        return ParamData{name(), text()};
      case 23:
        return NotifySkillRequired{id(), name(), pick(2) ? std::string() : name()};
      case 24:
        return NotifySkillReady{name(), name()};
      case 25:
        return NotifyState{name(), text()};
      case 26:
        return NotifySensor{name(), words()};
      case 27:
        return NotifyMessage{text()};
      case 28:
        return NotifySkillRefused{name(), name(), text()};
      case 29:
        return RejectSkill{name(), name(), text()};
      default:
        return RunBehaviour{name()};
    }
  }

  std::mt19937& rng() { return rng_; }

 private:
  std::mt19937 rng_;
};

TEST(RcpProperty, ParseOfFormatIsIdentityForEveryKind) {
  Generator g(20240611);
  constexpr int kPerKind = 2000;
  for (std::size_t kind = 0; kind < std::variant_size_v<Command>; ++kind) {
    for (int i = 0; i < kPerKind; ++i) {
      const Command c = g.command(kind);
      ASSERT_EQ(c.index(), kind);
      std::string line;
      try {
        line = format(c);
      } catch (const std::invalid_argument& e) {
        FAIL() << "kind " << kind << ": " << e.what();
      }
      const ParseResult r = parse(line);
      ASSERT_TRUE(r) << "`" << line << "`: " << r.error().message << " at " << r.error().column;
      ASSERT_EQ(r.value(), c) << "`" << line << "`";
      // And the line is canonical: formatting what was parsed gives it back.
      ASSERT_EQ(format(r.value()), line);
    }
  }
}

TEST(RcpProperty, ParseToleratesCaseBlanksAndTerminators) {
  // Commands without free text, written with random letter case, blanks and terminators,
  // read back as the same command.
  Generator g(7);
  const std::vector<std::size_t> kinds = {0,  1,  2,  3,  4,  5,  7,  9,  10, 11, 12,
                                          13, 14, 15, 16, 17, 18, 19, 21, 23, 24, 26};
  for (int i = 0; i < 5000; ++i) {
    const Command c = g.command(kinds[static_cast<std::size_t>(g.pick(int(kinds.size())))]);
    const std::string line = format(c);
    std::string noisy = g.pick(2) ? " " : "";
    const std::size_t first_space = std::min(line.find(' '), line.size());
    for (std::size_t k = 0; k < line.size(); ++k) {
      const char ch = line[k];
      if (ch == ' ') {
        noisy += g.pick(2) ? "\t " : "   ";
      } else if (k < first_space && g.pick(2)) {
        noisy += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));  // the verb
      } else {
        noisy += ch;
      }
    }
    noisy += g.pick(2) ? "\r\n" : (g.pick(2) ? "\n" : "");
    const ParseResult r = parse(noisy);
    ASSERT_TRUE(r) << "`" << noisy << "`: " << r.error().message;
    ASSERT_EQ(r.value(), c) << "`" << noisy << "`";
  }
}

TEST(RcpProperty, MangledLinesNeverCrashAndNormaliseToAFixpoint) {
  // Valid lines with bytes flipped, cut, repeated or inserted: whatever parses formats to
  // a line that parses to the same command; whatever does not carries a code and a column
  // inside the line.
  Generator g(99);
  int accepted = 0;
  for (int i = 0; i < 30000; ++i) {
    const Command c =
        g.command(static_cast<std::size_t>(g.pick(int(std::variant_size_v<Command>))));
    std::string line = format(c);
    const int edits = 1 + g.pick(3);
    for (int e = 0; e < edits && !line.empty(); ++e) {
      const auto at = static_cast<std::size_t>(g.pick(static_cast<int>(line.size())));
      switch (g.pick(5)) {
        case 0:
          line[at] = static_cast<char>(g.pick(256));
          break;
        case 1:
          line.resize(at);
          break;
        case 2:
          line.insert(at, 1, "[](), \t\0\xff"[g.pick(9)]);
          break;
        case 3:
          line.insert(at, line.substr(0, at));
          break;
        default:
          line.erase(at, 1);
          break;
      }
    }
    const ParseResult r = parse(line);
    if (r) {
      ++accepted;
      const std::string canonical = format(r.value());
      const ParseResult again = parse(canonical);
      ASSERT_TRUE(again) << "`" << canonical << "`";
      ASSERT_EQ(again.value(), r.value()) << "`" << line << "` -> `" << canonical << "`";
    } else {
      const ParseError& e = r.error();
      ASSERT_TRUE(e.code == 500 || e.code == 501 || e.code == 503) << e.code;
      ASSERT_GE(e.column, 1u);
      ASSERT_LE(e.column, line.size() + 1) << "`" << line << "`: " << e.message;
      ASSERT_FALSE(e.message.empty());
      for (char ch : e.message) {
        ASSERT_FALSE(static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) << e.message;
      }
    }
  }
  EXPECT_GT(accepted, 1000) << "the mangling left some lines valid";
}

TEST(RcpProperty, RandomBytesAreRefusedCleanly) {
  std::mt19937 rng(3);
  for (int i = 0; i < 20000; ++i) {
    std::string bytes(static_cast<std::size_t>(rng() % 64), '\0');
    for (char& b : bytes) b = static_cast<char>(rng() % 256);
    const ParseResult r = parse(bytes);
    if (!r) {
      EXPECT_LE(r.error().column, bytes.size() + 1);
    } else {
      EXPECT_NO_THROW(format(r.value()));
    }
  }
}

// ---- the exported readers: the grammar's name and number, without a line --------------

// What parse() takes as the strategy of USE STRATEGY: a name, if it comes back unchanged.
bool parsed_as_strategy(const std::string& text) {
  const ParseResult r = parse("USE STRATEGY FOR 1 " + text);
  return r && std::get<UseStrategy>(r.value()).strategy == text;
}

// What parse() reads as POSITION's x, whose range is ±kMaxCoordinate.
std::optional<double> parsed_as_coordinate(const std::string& text) {
  const ParseResult r = parse("POSITION " + text + " 0 0");
  if (!r) return std::nullopt;
  return std::get<Position>(r.value()).x.value;
}

TEST(Rcp, IsNameIsTheGrammarsNameRule) {
  const std::vector<std::pair<std::string, bool>> cases = {
      {"pour_left", true},
      {"a", true},
      {"Z9", true},
      {"arm-1.grip:left/2@lab", true},
      {"...", true},
      {"-", true},
      {std::string(kMaxName, 'x'), true},
      {std::string(kMaxName + 1, 'x'), false},
      {"", false},
      {" a", false},
      {"a ", false},
      {"a b", false},
      {"a\tb", false},
      {"a\n", false},
      {"a\r\n", false},
      {std::string("a\0b", 3), false},
      {"a,b", false},
      {"a(b)", false},
      {"[a]", false},
      {"a=b", false},
      {"a#b", false},
      {"caf\xc3\xa9", false},
      {"\xff", false},
  };
  for (const auto& [text, expected] : cases) {
    EXPECT_EQ(is_name(text), expected) << "'" << sanitize(text) << "'";
    EXPECT_EQ(parsed_as_strategy(text), expected) << "'" << sanitize(text) << "'";
  }
}

TEST(Rcp, ParseNumberReadsTheCodecsDecimals) {
  const std::string thirty_decimals = "0." + std::string(29, '0') + "1";
  const std::string forty_digits = "1" + std::string(kMaxNumber - 1, '0');
  const std::vector<std::pair<std::string, std::optional<double>>> cases = {
      {"0", 0.0},
      {"-12.5", -12.5},
      {"007", 7.0},
      {"1.000", 1.0},
      {"0.1", 0.1},
      {"123456789.125", 123456789.125},
      {"-1000000000", -1e9},
      {thirty_decimals, 1e-30},
      {forty_digits, 1e39},
      {"0." + std::string(30, '0') + "1", std::nullopt},
      {forty_digits + "0", std::nullopt},
      {"", std::nullopt},
      {"-", std::nullopt},
      {"+1", std::nullopt},
      {"--1", std::nullopt},
      {"1e3", std::nullopt},
      {"1E3", std::nullopt},
      {"inf", std::nullopt},
      {"-inf", std::nullopt},
      {"nan", std::nullopt},
      {"NaN", std::nullopt},
      {".5", std::nullopt},
      {"5.", std::nullopt},
      {"1.2.3", std::nullopt},
      {"0x10", std::nullopt},
      {"1,5", std::nullopt},
      {" 1", std::nullopt},
      {"1 ", std::nullopt},
      {"1\n", std::nullopt},
      {"\xd9\xa1", std::nullopt},
  };
  for (const auto& [text, expected] : cases) {
    EXPECT_EQ(parse_number(text), expected) << "'" << sanitize(text) << "'";
    const bool blank_around = !text.empty() && (text.front() == ' ' || text.back() == ' ');
    if (!blank_around && !(expected && std::abs(*expected) > kMaxCoordinate)) {
      EXPECT_EQ(parsed_as_coordinate(text), expected) << "'" << sanitize(text) << "'";
    }
  }
  const std::optional<double> negative_zero = parse_number("-0.0");
  ASSERT_TRUE(negative_zero);
  EXPECT_TRUE(std::signbit(*negative_zero));
  EXPECT_FALSE(parsed_as_coordinate(forty_digits)) << "coordinates have a range; numbers not";
}

TEST(RcpProperty, IsNameAndParseNumberAgreeWithParse) {
  // Random short tokens over the bytes that matter to either rule.
  const std::string alphabet = "az09_-.:/@+eE,()[] \t\x01\xc3\xa9";
  std::mt19937 rng(11);
  int names = 0;
  int numbers = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string token(1 + rng() % 8, ' ');
    for (char& ch : token) ch = alphabet[rng() % alphabet.size()];
    if (i % 2 == 0) {
      // Mostly digits, so that numbers come up often.
      for (char& ch : token) {
        if (rng() % 3 != 0) ch = static_cast<char>('0' + rng() % 10);
      }
    }
    const bool name = is_name(token);
    ASSERT_EQ(name, parsed_as_strategy(token)) << "'" << sanitize(token) << "'";
    names += name ? 1 : 0;
    const bool blank = token.find_first_of(" \t") != std::string::npos;
    if (!blank) {
      const std::optional<double> number = parse_number(token);
      ASSERT_EQ(number, parsed_as_coordinate(token)) << "'" << sanitize(token) << "'";
      numbers += number ? 1 : 0;
    }
  }
  EXPECT_GT(names, 1000);
  EXPECT_GT(numbers, 1000);
}

}  // namespace
