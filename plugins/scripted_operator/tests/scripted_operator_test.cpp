// The scripted operator: one line at a time, waits for the final reply, writes its
// transcript. Its source is linked in statically (RHR_STATIC_COMPONENTS).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/console.hpp"

namespace {

struct Fixture {
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  rhr::core::ComponentHandle handle;
  rhr::sdk::Console* console = nullptr;

  explicit Fixture(rhr::sdk::Params p) {
    handle = loader.create("scripted_operator", rhr::sdk::Kind::Console);
    console = handle.as<rhr::sdk::Console>();
    p.apply_defaults(handle.info().parameters);
    console->configure({}, p);
  }
};

rhr::sdk::Params script(std::vector<std::string> lines) {
  rhr::sdk::Params p;
  p.set("script", std::move(lines));
  return p;
}

}  // namespace

TEST(ScriptedOperator, WaitsForEachCommandsFinalReply) {
  Fixture f(script({"CONNECT operator", "MOVE HEAD LEFT 10 DEGREES", "DISCONNECT"}));
  EXPECT_EQ(f.console->outgoing(0), std::vector<std::string>{"CONNECT operator"});
  EXPECT_TRUE(f.console->outgoing(0.1).empty());
  f.console->receive("OK COMMAND 1 COMPLETED", 0.2);
  EXPECT_EQ(f.console->outgoing(0.3), std::vector<std::string>{"MOVE HEAD LEFT 10 DEGREES"});
  f.console->receive("OK COMMAND 2 QUEUED", 0.4);
  f.console->receive("OK COMMAND 2 STARTED", 0.5);
  EXPECT_TRUE(f.console->outgoing(0.6).empty()) << "QUEUED and STARTED are not final";
  f.console->receive("KO COMMAND 2 450 stopped", 0.7);
  EXPECT_EQ(f.console->outgoing(0.8), std::vector<std::string>{"DISCONNECT"});
  EXPECT_FALSE(f.console->finished());
  f.console->receive("OK COMMAND 3 COMPLETED", 0.9);
  EXPECT_TRUE(f.console->finished());
}

TEST(ScriptedOperator, WithoutWaitingSendsEverythingAtOnce) {
  auto p = script({"A", "B", "C"});
  p.set("wait_for_reply", false);
  Fixture f(p);
  EXPECT_EQ(f.console->outgoing(0), (std::vector<std::string>{"A", "B", "C"}));
  EXPECT_TRUE(f.console->finished());
}

TEST(ScriptedOperator, GivesUpAfterTheReplyTimeout) {
  auto p = script({"CONNECT x", "DISCONNECT"});
  p.set("reply_timeout_s", 2.0);
  Fixture f(p);
  f.console->outgoing(0);
  EXPECT_TRUE(f.console->outgoing(1.5).empty());
  EXPECT_EQ(f.console->outgoing(2.5), std::vector<std::string>{"DISCONNECT"});
}

TEST(ScriptedOperator, WritesTheTranscriptAtStop) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("rhr_transcript_" + std::to_string(::getpid()) + ".txt");
  auto p = script({"CONNECT operator"});
  p.set("transcript", path.string());
  {
    Fixture f(p);
    f.console->outgoing(0.25);
    f.console->receive("OK COMMAND 1 COMPLETED", 0.5);
    f.console->stop();
  }
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), "     0.250 > CONNECT operator\n     0.500 < OK COMMAND 1 COMPLETED\n");
  std::filesystem::remove(path);
}

TEST(ScriptedOperator, RefusesMultiLineScriptEntries) {
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  auto h = loader.create("scripted_operator");
  auto p = script({"CONNECT a\nDISCONNECT"});
  p.apply_defaults(h.info().parameters);
  EXPECT_THROW(h->configure({}, p), std::invalid_argument);
}

TEST(ScriptedOperator, AnswersAStrategyOfferAndWaitsForTheUseItself) {
  auto p = script({"USE OBJECT(spoon)", "DISCONNECT"});
  p.set("strategies", std::vector<std::string>{"place"});
  Fixture f(p);
  EXPECT_EQ(f.console->outgoing(0), std::vector<std::string>{"USE OBJECT(spoon)"});
  f.console->receive("OK COMMAND 3 QUEUED", 0.1);
  f.console->receive("SELECT STRATEGY FOR 3 [grasp, place]", 0.1);
  EXPECT_EQ(f.console->outgoing(0.2), std::vector<std::string>{"USE STRATEGY FOR 3 place"});
  f.console->receive("OK COMMAND 4 COMPLETED", 0.3);
  EXPECT_TRUE(f.console->outgoing(0.4).empty())
      << "the strategy's COMPLETED is not the end of the USE command";
  f.console->receive("OK COMMAND 3 STARTED", 0.5);
  EXPECT_TRUE(f.console->outgoing(0.6).empty());
  f.console->receive("OK COMMAND 3 COMPLETED", 0.7);
  EXPECT_EQ(f.console->outgoing(0.8), std::vector<std::string>{"DISCONNECT"});
}

TEST(ScriptedOperator, TakesTheFirstOfferedStrategyUnlessToldNone) {
  {
    Fixture f(script({"USE OBJECT(door)"}));
    f.console->outgoing(0);
    f.console->receive("OK COMMAND 7 QUEUED", 0.1);
    f.console->receive("SELECT STRATEGY FOR 7 [pull_down, push_left]", 0.1);
    EXPECT_EQ(f.console->outgoing(0.2), std::vector<std::string>{"USE STRATEGY FOR 7 pull_down"});
  }
  {
    auto p = script({"USE OBJECT(door)"});
    p.set("strategies", std::vector<std::string>{"twist", "push_left"});
    Fixture f(p);
    f.console->outgoing(0);
    f.console->receive("SELECT STRATEGY FOR 7 [pull_down, push_left]", 0.1);
    EXPECT_EQ(f.console->outgoing(0.2), std::vector<std::string>{"USE STRATEGY FOR 7 push_left"});
  }
  {
    auto p = script({"USE OBJECT(door)"});
    p.set("strategies", std::vector<std::string>{"none"});
    Fixture f(p);
    f.console->outgoing(0);
    f.console->receive("SELECT STRATEGY FOR 7 [pull_down, push_left]", 0.1);
    EXPECT_TRUE(f.console->outgoing(0.2).empty());
    f.console->receive("SELECT STRATEGY FOR 7 [a, b", 0.3);  // malformed offers are not answered
    EXPECT_TRUE(f.console->outgoing(0.4).empty());
  }
}

TEST(ScriptedOperator, WaitsForANotificationHeardSinceTheLastLine) {
  auto p = script({"USE OBJECT(spoon)", "@within 100 @wait NOTIFY SKILL READY", "USE OBJECT(spoon)",
                   "@wait NOTIFY SKILL READY", "DISCONNECT"});
  Fixture f(p);
  EXPECT_EQ(f.console->outgoing(0), std::vector<std::string>{"USE OBJECT(spoon)"});
  f.console->receive("OK COMMAND 3 QUEUED", 0.1);
  f.console->receive("NOTIFY SKILL REQUIRED FOR 3 OBJECT(spoon)", 0.1);
  f.console->receive("KO COMMAND 3 452 no skill for OBJECT(spoon) in the store", 0.1);
  EXPECT_TRUE(f.console->outgoing(0.2).empty()) << "the teacher has not taught yet";
  f.console->receive("NOTIFY STATE CONTROL alice", 30);
  EXPECT_TRUE(f.console->outgoing(31).empty());
  f.console->receive("NOTIFY SKILL READY place OBJECT(spoon)", 40);
  EXPECT_EQ(f.console->outgoing(40.1), std::vector<std::string>{"USE OBJECT(spoon)"});
  // A notification that arrives with the final reply, before the wait begins, still counts.
  f.console->receive("NOTIFY SKILL READY place OBJECT(spoon)", 40.2);
  f.console->receive("KO COMMAND 4 450 stopped", 40.2);
  EXPECT_EQ(f.console->outgoing(40.3), std::vector<std::string>{"DISCONNECT"});
}

TEST(ScriptedOperator, AWaitTimesOutAndSleepPauses) {
  auto p = script({"@within 5 @wait NOTIFY SKILL READY", "@sleep 2", "STOP"});
  Fixture f(p);
  EXPECT_TRUE(f.console->outgoing(0).empty());
  EXPECT_TRUE(f.console->outgoing(4.9).empty());
  EXPECT_TRUE(f.console->outgoing(5.5).empty()) << "the wait ended; the sleep began";
  EXPECT_TRUE(f.console->outgoing(7.0).empty());
  EXPECT_EQ(f.console->outgoing(7.6), std::vector<std::string>{"STOP"});
}

TEST(ScriptedOperator, StopOnFailureEndsTheScriptAtTheFirstRefusalOrTimeOut) {
  {
    auto p = script({"GOTO OBJECT(antenna)", "GRAB OBJECT(antenna)"});
    p.set("stop_on_failure", true);
    Fixture f(p);
    f.console->outgoing(0);
    f.console->receive("OK COMMAND 3 QUEUED", 0.1);
    f.console->receive("KO COMMAND 3 551 fell", 0.2);
    EXPECT_TRUE(f.console->outgoing(0.3).empty());
    EXPECT_TRUE(f.console->finished());
  }
  {
    auto p = script({"@within 1 GOTO OBJECT(antenna)", "GRAB OBJECT(antenna)"});
    p.set("stop_on_failure", true);
    Fixture f(p);
    f.console->outgoing(0);
    EXPECT_TRUE(f.console->outgoing(1.5).empty());
    EXPECT_TRUE(f.console->finished());
  }
  {
    auto p = script({"@within 1 GOTO OBJECT(antenna)", "GRAB OBJECT(antenna)"});
    Fixture f(p);
    f.console->outgoing(0);
    EXPECT_EQ(f.console->outgoing(1.5), std::vector<std::string>{"GRAB OBJECT(antenna)"})
        << "without stop_on_failure a time-out goes on";
  }
}

TEST(ScriptedOperator, MalformedStepsAreRefusedNamingTheEntry) {
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  auto h = loader.create("scripted_operator");
  struct Case {
    const char* entry;
    const char* says;
  };
  for (const Case& c : {Case{"@wiat NOTIFY SKILL READY", "unknown step '@wiat'"},
                        Case{"@within -1 STOP", "@within needs a time in seconds"},
                        Case{"@within nan STOP", "@within needs a time in seconds"},
                        Case{"@within 5", "@within needs a step after its time"},
                        Case{"@sleep soon", "@sleep needs a time in seconds"},
                        Case{"@within 3 @sleep 1", "@sleep takes no time-out"},
                        Case{"@wait", "@wait needs the line to wait for"}}) {
    SCOPED_TRACE(c.entry);
    auto p = script({"CONNECT a", c.entry});
    p.apply_defaults(h.info().parameters);
    try {
      h->configure({}, p);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(std::string("script[1] '") + c.entry + "'"), std::string::npos) << what;
      EXPECT_NE(what.find(c.says), std::string::npos) << what;
    }
  }
}
