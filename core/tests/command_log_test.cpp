// The run report's record of an operator's commands: ids, final answers, no passwords.
#include "command_log.hpp"

#include <gtest/gtest.h>

namespace {

using rhr::core::CommandLog;

TEST(CommandLog, AnswersEndTheCommandTheyName) {
  CommandLog log("operator");
  log.sent("CONNECT operator", 0.0);
  log.sent("MOVE HEAD LEFT 30 DEGREES", 0.1);
  log.sent("GOTO 1 2", 0.2);
  log.received("OK COMMAND 1 COMPLETED", 0.05);
  log.received("OK COMMAND 2 QUEUED", 0.15);
  log.received("OK COMMAND 2 STARTED", 0.16);
  log.received("NOTIFY STATE head moving", 0.17);  // unsolicited: ends nothing
  log.received("KO COMMAND 3 502 GOTO needs a locomotion component", 0.25);
  log.received("OK COMMAND 9 COMPLETED", 0.3);  // not sent here: ignored
  const auto& r = log.records();
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].role, "operator");
  EXPECT_EQ(r[0].id, 1u);
  EXPECT_EQ(r[0].result, "COMPLETED");
  EXPECT_DOUBLE_EQ(r[0].done_s, 0.05);
  EXPECT_EQ(r[1].result, "") << "QUEUED and STARTED are not final";
  EXPECT_DOUBLE_EQ(r[1].done_s, -1);
  log.received("OK COMMAND 2 COMPLETED", 0.4);
  EXPECT_EQ(log.records()[1].result, "COMPLETED");
  EXPECT_EQ(r[2].result, "KO 502 GOTO needs a locomotion component");
  EXPECT_DOUBLE_EQ(r[2].sent_s, 0.2);
  // A second answer to an ended command changes nothing.
  log.received("KO COMMAND 1 450 stopped by command 4", 0.5);
  EXPECT_EQ(log.records()[0].result, "COMPLETED");
}

TEST(CommandLog, APasswordNeverReachesTheReport) {
  CommandLog log("operator");
  log.sent("CONNECT operator demo moon walk", 0);
  log.sent("connect observer alice", 0);  // no password: kept as it is
  log.sent("CONNECT operator", 0);
  EXPECT_EQ(log.records()[0].line, "CONNECT operator demo ***");
  EXPECT_EQ(log.records()[1].line, "connect observer alice");
  EXPECT_EQ(log.records()[2].line, "CONNECT operator");
}

}  // namespace
