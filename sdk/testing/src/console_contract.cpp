// The console contract (console.hpp): any incoming line is accepted, outgoing lines are
// single non-empty lines, and finished() never turns back to false.

#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "rhr/sdk/console.hpp"
#include "suite_support.hpp"

namespace rhr::testing {
namespace {

using sdk::Console;

constexpr double kDt = 0.02;  // the console's default 50 Hz

class ConsoleContract : public detail::ContractTest<Console> {};

// Checks one batch from outgoing(); returns false when a line is malformed.
bool well_formed(const std::vector<std::string>& lines, double t) {
  bool ok = true;
  for (const auto& line : lines) {
    if (line.empty() || line.find_first_of("\r\n") != std::string::npos) {
      ADD_FAILURE() << "outgoing(" << t << ") returned a line that is empty or holds a line "
                    << "break: \"" << line << "\"";
      ok = false;
    }
  }
  return ok;
}

TEST_P(ConsoleContract, AcceptsAnyIncomingLine) {
  Console& console = *subject_;
  const std::vector<std::string> lines = {
      "",
      " ",
      "garbage \x01\x02\x7f\xff",
      std::string(10 * 1024, 'x'),
      "OK",
      "ERROR",
      "OK COMMAND",
      "OK COMMAND -1 COMPLETED",
      "OK COMMAND 99999999999999999999 COMPLETED",
      "ERROR COMMAND 3 FAILED no such joint",
      "POSITION 1.0 2.0 0.5 0.9",
      "POSITION nan inf -inf",
      "POSITION 1e999",
      "NOTIFY SKILL spoon feed 3",
      "unicode \xc3\xa4\xc3\xb6\xc3\xbc",
      "trailing newline\n",
      std::string("embedded\0nul", 12),
  };
  double t = 0;
  bool was_finished = console.finished();
  for (const auto& line : lines) {
    EXPECT_NO_THROW(console.receive(line, t)) << "receive(\"" << line.substr(0, 40) << "\")";
    std::vector<std::string> out;
    EXPECT_NO_THROW(out = console.outgoing(t));
    well_formed(out, t);
    if (was_finished) {
      EXPECT_TRUE(console.finished()) << "finished() turned back to false";
    }
    was_finished = was_finished || console.finished();
    t += kDt;
  }
}

TEST_P(ConsoleContract, SessionRunsWithWellFormedLinesAndFinishesForGood) {
  Console& console = *subject_;
  bool was_finished = console.finished();
  double finished_at = was_finished ? 0 : -1;
  long sent = 0;
  std::vector<std::string> replies;
  int bad_batches = 0;
  for (double t = 0; t <= 60.0; t += kDt) {
    // Replies to the previous tick's lines arrive one tick later, as over a link.
    for (const auto& r : replies) console.receive(r, t);
    replies.clear();
    const auto out = console.outgoing(t);
    if (!well_formed(out, t) && ++bad_batches >= 5) break;
    for (std::size_t i = 0; i < out.size(); ++i) {
      replies.push_back("OK COMMAND " + std::to_string(++sent) + " COMPLETED");
    }
    if (was_finished) {
      ASSERT_TRUE(console.finished()) << "finished() turned back to false at t=" << t;
    } else if (console.finished()) {
      was_finished = true;
      finished_at = t;
    }
    // Two more seconds after finishing show it stays finished.
    if (was_finished && t > finished_at + 2.0) break;
  }
}

TEST_P(ConsoleContract, ShowsFramesWithoutComplaint) {
  Console& console = *subject_;
  cv::Mat image(240, 320, CV_8UC3, cv::Scalar(30, 90, 200));
  EXPECT_NO_THROW(console.show_frame("left", image));
  EXPECT_NO_THROW(console.show_frame("unknown_camera", image));
  EXPECT_NO_THROW(console.outgoing(0.0));
}

// Interface 1.1: frames, link state and the delay request take any value without
// throwing, and what the console asks back is well formed.
TEST_P(ConsoleContract, TakesFramesAndLinkStatesOfAnyKind_1_1) {
  const sdk::Version v = GetParam().interface_version;
  if (v.major == 1 && v.minor < 1 && !(v.major == 0 && v.minor == 0)) {
    GTEST_SKIP() << "built against console " << v.str() << ": no 1.1 calls";
  }
  Console& console = *subject_;
  sdk::VideoFrame good;
  good.camera = "left";
  good.encoding = "jpeg";
  good.data = std::string("\xff\xd8\xff\xd9", 4);
  good.width = 320;
  good.height = 240;
  good.capture_s = 1.5;
  good.received_s = 1.6;
  good.detections.push_back({"antenna", "blue", 10, 20, 30, 40, 1.6, -0.15, 0.9});
  sdk::VideoFrame bad = good;
  bad.camera = "\x01<script>";
  bad.encoding = "gif";
  bad.data.clear();
  bad.width = -1;
  bad.capture_s = std::numeric_limits<double>::quiet_NaN();
  bad.detections.push_back({std::string(5000, 'x'), "", -5, -5, 0, 0, -1, 99, 7});
  for (const auto& f : {good, bad}) EXPECT_NO_THROW(console.receive_frame(f));
  sdk::LinkState open;
  open.rcp_open = open.video_open = open.has_video = true;
  open.one_way_delay_s = 1.3;
  open.rcp_address = "tcp:127.0.0.1:7400";
  open.detail = "connected";
  sdk::LinkState closed;
  closed.one_way_delay_s = std::numeric_limits<double>::infinity();
  closed.detail = std::string("garbage \xff\x00", 10);
  EXPECT_NO_THROW(console.link_changed(open));
  EXPECT_NO_THROW(console.link_changed(closed));
  EXPECT_NO_THROW(console.link_changed(open));
  std::optional<sdk::VideoSettings> want;
  EXPECT_NO_THROW(want = console.video_settings());
  if (want) {
    EXPECT_TRUE(want->rate_hz > 0 && want->rate_hz <= 60) << want->rate_hz;
    EXPECT_TRUE(want->encoding == "jpeg" || want->encoding == "png") << want->encoding;
    EXPECT_TRUE(want->quality >= 1 && want->quality <= 100) << want->quality;
  }
  std::optional<double> delay;
  EXPECT_NO_THROW(delay = console.take_delay_request());
  EXPECT_NO_THROW(console.reconnects());
  std::vector<std::string> out;
  EXPECT_NO_THROW(out = console.outgoing(0.1));
  well_formed(out, 0.1);
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(ConsoleContract);
INSTANTIATE_TEST_SUITE_P(Contract, ConsoleContract,
                         ::testing::ValuesIn(subjects(sdk::Kind::Console)),
                         detail::subject_test_name);

}  // namespace rhr::testing
