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
