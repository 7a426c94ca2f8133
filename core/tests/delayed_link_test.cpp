// The delay stage of a link on a fake clock: one-way delay, jitter without reordering,
// bandwidth, delay changes while running, a Mars delay, closing with messages in flight.
#include "rhr/core/runtime/delayed_link.hpp"

#include <gtest/gtest.h>

#include <deque>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using rhr::core::DelayedChannel;
using rhr::core::DelaySpec;
using rhr::sdk::Received;
using rhr::sdk::SendStatus;

// Both directions of a queue-based pair of channels; no threads, receive only polls.
struct PipeState {
  std::mutex mutex;
  std::deque<std::string> to[2];  // to[i]: waiting for end i
  bool closed = false;
  bool gone = false;  // the peer vanished: sends are refused before is_open() says so
  std::size_t sends[2] = {0, 0};
};

class QueueChannel : public rhr::sdk::Channel {
 public:
  QueueChannel(std::shared_ptr<PipeState> state, int side)
      : state_(std::move(state)), side_(side) {}

  SendStatus send(const std::string& message) override {
    // As a line-framed transport does.
    if (message.find('\n') != std::string::npos) throw std::invalid_argument("a line break");
    std::lock_guard<std::mutex> lock(state_->mutex);
    if (state_->closed || state_->gone) return SendStatus::Closed;
    state_->to[1 - side_].push_back(message);
    ++state_->sends[side_];
    return SendStatus::Sent;
  }
  // Checks every message before sending any, as the tcp transport does.
  rhr::sdk::BatchSent send_batch(const std::vector<std::string>& messages) override {
    for (const auto& m : messages) {
      if (m.find('\n') != std::string::npos) throw std::invalid_argument("a line break");
    }
    rhr::sdk::BatchSent r;
    for (const auto& m : messages) {
      r.status = send(m);
      if (r.status != SendStatus::Sent) return r;
      ++r.sent;
    }
    return r;
  }
  Received receive(std::chrono::milliseconds) override {
    std::lock_guard<std::mutex> lock(state_->mutex);
    Received r;
    auto& q = state_->to[side_];
    if (!q.empty()) {
      r.status = Received::Message;
      r.message = q.front();
      q.pop_front();
    } else {
      r.status = state_->closed ? Received::Closed : Received::Timeout;
    }
    return r;
  }
  void close() override {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->closed = true;
  }
  bool is_open() const override {
    std::lock_guard<std::mutex> lock(state_->mutex);
    return !state_->closed;
  }
  std::string peer() const override { return side_ == 0 ? "queue:b" : "queue:a"; }

 private:
  std::shared_ptr<PipeState> state_;
  int side_;
};

// A delayed end `a` and a plain end `b`, on a clock the test moves by hand.
struct Link {
  explicit Link(DelaySpec delay, std::uint64_t seed = 1) : state(std::make_shared<PipeState>()) {
    a = std::make_unique<DelayedChannel>(
        std::make_unique<QueueChannel>(state, 0), delay, [this] { return now; }, seed);
    b = std::make_unique<QueueChannel>(state, 1);
  }
  // Everything b can read now.
  std::vector<std::string> drain() {
    std::vector<std::string> out;
    for (Received r = b->receive(std::chrono::milliseconds(0)); r.status == Received::Message;
         r = b->receive(std::chrono::milliseconds(0))) {
      out.push_back(r.message);
    }
    return out;
  }
  // Moves the clock to t and lets the delay stage release what is due.
  std::vector<std::string> at(double t) {
    now = t;
    a->pump();
    return drain();
  }

  double now = 0;
  std::shared_ptr<PipeState> state;
  std::unique_ptr<DelayedChannel> a;
  std::unique_ptr<QueueChannel> b;
};

DelaySpec one_way(double s) {
  DelaySpec d;
  d.one_way_s = s;
  return d;
}

TEST(DelayedLink, NoDelayPassesStraightThrough) {
  Link l(DelaySpec{});
  EXPECT_FALSE(l.a->delay().active());
  ASSERT_EQ(l.a->send("hello"), SendStatus::Sent);
  EXPECT_EQ(l.a->in_flight(), 0u);
  EXPECT_EQ(l.drain(), (std::vector<std::string>{"hello"}));
}

TEST(DelayedLink, OneWayDelay) {
  Link l(one_way(1.3));
  l.now = 0;
  ASSERT_EQ(l.a->send("MOVE HEAD LEFT 30 DEGREES"), SendStatus::Sent);
  EXPECT_EQ(l.a->in_flight(), 1u);
  EXPECT_TRUE(l.drain().empty());
  EXPECT_TRUE(l.at(0.5).empty());
  EXPECT_TRUE(l.at(1.2999).empty());
  EXPECT_EQ(l.a->in_flight(), 1u);
  EXPECT_EQ(l.at(1.3), (std::vector<std::string>{"MOVE HEAD LEFT 30 DEGREES"}));
  EXPECT_EQ(l.a->in_flight(), 0u);
  EXPECT_TRUE(l.at(5).empty()) << "delivered once";
}

TEST(DelayedLink, DelayCountsFromTheSendTime) {
  Link l(one_way(1.3));
  l.now = 10;
  l.a->send("late");
  EXPECT_TRUE(l.at(11.29).empty());
  EXPECT_EQ(l.at(11.31), (std::vector<std::string>{"late"}));
}

TEST(DelayedLink, ReceiveAndSendPump) {
  Link l(one_way(1.0));
  l.a->send("one");
  l.now = 1.5;
  // Neither pump() nor a tick: a receive on the delayed end releases its outgoing messages.
  EXPECT_EQ(l.a->receive(std::chrono::milliseconds(0)).status, Received::Timeout);
  EXPECT_EQ(l.drain(), (std::vector<std::string>{"one"}));
  l.a->send("two");
  l.now = 2.6;
  l.a->send("three");  // sending releases "two" first
  EXPECT_EQ(l.drain(), (std::vector<std::string>{"two"}));
  EXPECT_EQ(l.a->in_flight(), 1u);
}

TEST(DelayedLink, IncomingMessagesAreNotDelayedAgain) {
  // Each direction is delayed by its own sender's stage; b -> a passes through.
  Link l(one_way(100));
  ASSERT_EQ(l.b->send("reply"), SendStatus::Sent);
  const Received r = l.a->receive(std::chrono::milliseconds(0));
  ASSERT_EQ(r.status, Received::Message);
  EXPECT_EQ(r.message, "reply");
}

TEST(DelayedLink, OrderPreservedUnderJitter) {
  DelaySpec d;
  d.one_way_s = 0.1;
  d.jitter_s = 0.5;
  Link l(d, 42);
  std::vector<double> sent_at(1000);
  std::vector<std::string> got;
  std::vector<double> got_at;
  const double step = 0.001;
  for (int i = 0; i < 1000; ++i) {
    l.now = i * step;
    sent_at[static_cast<std::size_t>(i)] = l.now;
    ASSERT_EQ(l.a->send(std::to_string(i)), SendStatus::Sent);
    for (auto& m : l.drain()) {
      got.push_back(m);
      got_at.push_back(l.now);
    }
  }
  EXPECT_GT(l.a->in_flight(), 0u);
  for (int k = 1000; got.size() < 1000 && k < 3000; ++k) {
    for (auto& m : l.at(k * step)) {
      got.push_back(m);
      got_at.push_back(l.now);
    }
  }
  ASSERT_EQ(got.size(), 1000u);
  EXPECT_EQ(l.a->in_flight(), 0u);
  double longest = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i], std::to_string(i)) << "message " << i << " overtaken";
    const double delay = got_at[i] - sent_at[i];
    EXPECT_GE(delay, 0.1 - 1e-9) << "message " << i << " arrived before the one-way delay";
    EXPECT_LE(delay, 0.6 + step + 1e-9) << "message " << i << " held longer than delay + jitter";
    longest = std::max(longest, delay);
  }
  EXPECT_GT(longest, 0.3) << "the jitter had no visible effect";
}

TEST(DelayedLink, JitterRepeatsWithTheSameSeed) {
  auto arrival_times = [](std::uint64_t seed) {
    DelaySpec d;
    d.jitter_s = 1.0;
    Link l(d, seed);
    for (int i = 0; i < 50; ++i) l.a->send("m" + std::to_string(i));
    std::vector<double> times;
    for (int k = 0; k <= 1100 && times.size() < 50; ++k) {
      for (std::size_t n = l.at(k * 0.001).size(); n > 0; --n) times.push_back(l.now);
    }
    return times;
  };
  const auto first = arrival_times(7);
  EXPECT_EQ(first.size(), 50u);
  EXPECT_EQ(first, arrival_times(7));
  EXPECT_NE(first, arrival_times(8));
}

TEST(DelayedLink, BandwidthSerialisesMessages) {
  DelaySpec d;
  d.bandwidth_bps = 8000;  // 1000 bytes per second
  Link l(d);
  const std::string kilobyte(1000, 'x');
  for (int i = 0; i < 3; ++i) ASSERT_EQ(l.a->send(kilobyte), SendStatus::Sent);
  EXPECT_EQ(l.a->in_flight(), 3u);
  std::vector<double> released;
  for (int k = 0; k <= 4000 && released.size() < 3; ++k) {
    for (std::size_t n = l.at(k * 0.001).size(); n > 0; --n) released.push_back(l.now);
  }
  ASSERT_EQ(released.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(released[i], static_cast<double>(i + 1), 0.01)
        << "message " << i << " should take about one second of the link each";
  }
}

TEST(DelayedLink, BandwidthAddsToTheDelay) {
  DelaySpec d;
  d.one_way_s = 2;
  d.bandwidth_bps = 8000;
  Link l(d);
  l.a->send(std::string(1000, 'x'));
  EXPECT_TRUE(l.at(2.9).empty());
  EXPECT_EQ(l.at(3.1).size(), 1u);
}

TEST(DelayedLink, IdleLinkDoesNotBankBandwidth) {
  DelaySpec d;
  d.bandwidth_bps = 8000;
  Link l(d);
  l.a->send(std::string(1000, 'x'));
  EXPECT_EQ(l.at(1.1).size(), 1u);
  l.now = 100;  // long idle
  l.a->send(std::string(1000, 'y'));
  EXPECT_TRUE(l.at(100.9).empty()) << "a message after an idle spell still takes its second";
  EXPECT_EQ(l.at(101.1).size(), 1u);
}

TEST(DelayedLink, SetDelayAffectsOnlyLaterMessages) {
  Link l(one_way(1.0));
  l.a->send("old");
  l.now = 0.1;
  DelaySpec longer = one_way(5.0);
  l.a->set_delay(longer);
  EXPECT_DOUBLE_EQ(l.a->delay().one_way_s, 5.0);
  l.a->send("new");
  EXPECT_EQ(l.at(1.0), (std::vector<std::string>{"old"})) << "keeps its release time";
  EXPECT_TRUE(l.at(5.0).empty());
  EXPECT_EQ(l.at(5.11), (std::vector<std::string>{"new"}));

  // Shortening the delay does not let a later message overtake an earlier one.
  l.now = 10;
  l.a->send("slow");  // due at 15
  l.a->set_delay(one_way(0.5));
  l.now = 10.1;
  l.a->send("fast");  // would be due at 10.6
  EXPECT_TRUE(l.at(11).empty());
  EXPECT_EQ(l.at(15), (std::vector<std::string>{"slow", "fast"}));
}

TEST(DelayedLink, MarsDelayOnSimulatedTime) {
  Link l(one_way(1200));  // 20 minutes, Earth to Mars at conjunction-ish distance
  const auto wall_start = std::chrono::steady_clock::now();
  l.a->send("CONNECT operator");
  l.now = 60;
  l.a->send("CONTROL BEGIN");
  for (double t = 60; t < 1199.99; t += 1.0) ASSERT_TRUE(l.at(t).empty()) << "at t=" << t;
  EXPECT_EQ(l.at(1200), (std::vector<std::string>{"CONNECT operator"}));
  EXPECT_TRUE(l.at(1259.9).empty());
  EXPECT_EQ(l.at(1260), (std::vector<std::string>{"CONTROL BEGIN"}));
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  EXPECT_LT(wall, 2.0) << "simulated delays cost no wall time";
}

TEST(DelayedLink, CloseDeliversInFlightMessagesFirst) {
  Link l(one_way(1.0));
  l.a->send("a");
  l.a->send("b");
  l.a->close();
  EXPECT_FALSE(l.a->is_open());
  EXPECT_EQ(l.a->send("c"), SendStatus::Closed) << "nothing is accepted after close";
  EXPECT_TRUE(l.b->is_open()) << "the inner channel stays open while messages are in flight";
  EXPECT_EQ(l.a->in_flight(), 2u);
  EXPECT_TRUE(l.at(0.5).empty());
  EXPECT_TRUE(l.b->is_open());

  l.now = 1.0;
  l.a->pump();
  EXPECT_EQ(l.a->in_flight(), 0u);
  EXPECT_FALSE(l.b->is_open()) << "the inner channel closes once everything is out";
  // The peer still reads what was delivered, then sees the close.
  Received r = l.b->receive(std::chrono::milliseconds(0));
  ASSERT_EQ(r.status, Received::Message);
  EXPECT_EQ(r.message, "a");
  r = l.b->receive(std::chrono::milliseconds(0));
  ASSERT_EQ(r.status, Received::Message);
  EXPECT_EQ(r.message, "b");
  EXPECT_EQ(l.b->receive(std::chrono::milliseconds(0)).status, Received::Closed);
}

TEST(DelayedLink, CloseWithNothingInFlightClosesAtOnce) {
  Link l(one_way(1.0));
  l.a->close();
  EXPECT_FALSE(l.a->is_open());
  EXPECT_FALSE(l.b->is_open());
  l.a->close();  // idempotent
  EXPECT_FALSE(l.a->is_open());
}

TEST(DelayedLink, SendToAClosedPeerIsRefused) {
  Link l(one_way(1.0));
  l.b->close();
  EXPECT_FALSE(l.a->is_open());
  EXPECT_EQ(l.a->send("x"), SendStatus::Closed);
  EXPECT_EQ(l.a->in_flight(), 0u);
}

TEST(DelayedLink, InFlightCounts) {
  Link l(one_way(1.0));
  EXPECT_EQ(l.a->in_flight(), 0u);
  for (int i = 0; i < 5; ++i) {
    l.now = 0.1 * i;
    l.a->send("m" + std::to_string(i));
    EXPECT_EQ(l.a->in_flight(), static_cast<std::size_t>(i + 1));
  }
  EXPECT_EQ(l.at(1.05).size(), 1u);
  EXPECT_EQ(l.a->in_flight(), 4u);
  EXPECT_EQ(l.at(1.25).size(), 2u);
  EXPECT_EQ(l.a->in_flight(), 2u);
  EXPECT_EQ(l.at(2).size(), 2u);
  EXPECT_EQ(l.a->in_flight(), 0u);
  EXPECT_EQ(l.state->sends[0], 5u) << "each message reached the inner channel once";
}

TEST(DelayedLink, PeerNamesTheDelay) {
  Link l(one_way(1.0));
  EXPECT_EQ(l.a->peer(), "queue:b (delayed)");
}

TEST(DelayedLink, EmptyMessagesAreCarried) {
  Link l(one_way(0.5));
  l.a->send("");
  l.a->send("x");
  EXPECT_EQ(l.at(0.5), (std::vector<std::string>{"", "x"}));
}

TEST(DelayedLink, InFlightBytesAreBounded) {
  DelaySpec d = one_way(10.0);
  d.queue_bytes = 1000;
  Link l(d);
  const std::string block(400, 'x');
  EXPECT_EQ(l.a->send(block), SendStatus::Sent);
  EXPECT_EQ(l.a->send(block), SendStatus::Sent);
  EXPECT_EQ(l.a->in_flight_bytes(), 800u);
  EXPECT_EQ(l.a->send(block), SendStatus::Full) << "1,200 bytes would exceed the 1,000 held";
  EXPECT_EQ(l.a->send("small"), SendStatus::Sent) << "what fits is still taken";
  EXPECT_EQ(l.a->in_flight(), 3u);

  // A batch stops at the first message that does not fit.
  const auto r = l.a->send_batch({std::string(100, 'a'), std::string(200, 'b'), "c"});
  EXPECT_EQ(r.status, SendStatus::Full);
  EXPECT_EQ(r.sent, 1u);

  // Once the held messages leave, there is room again, and nothing was lost or reordered.
  const auto out = l.at(10.0);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[2], "small");
  EXPECT_EQ(l.a->in_flight_bytes(), 0u);
  EXPECT_EQ(l.a->send(block), SendStatus::Sent);
}

TEST(DelayedLink, OneMessageLargerThanTheQueueIsTakenAlone) {
  DelaySpec d = one_way(1.0);
  d.queue_bytes = 10;
  Link l(d);
  EXPECT_EQ(l.a->send(std::string(50, 'x')), SendStatus::Sent) << "nothing else in flight";
  EXPECT_EQ(l.a->send("y"), SendStatus::Full);
  EXPECT_EQ(l.at(1.0).size(), 1u);
  EXPECT_EQ(l.a->send("y"), SendStatus::Sent);
}

TEST(DelayedLink, AMessageTheInnerChannelRefusesIsDroppedAloneWithTheError) {
  Link l(one_way(1.0));
  l.a->send("a");
  l.a->send("two\nlines");
  l.a->send("c");
  l.now = 1.0;
  EXPECT_THROW(l.a->pump(), std::invalid_argument);
  l.a->pump();
  EXPECT_EQ(l.drain(), (std::vector<std::string>{"a", "c"}));
  EXPECT_EQ(l.a->in_flight(), 0u);
  EXPECT_EQ(l.a->in_flight_bytes(), 0u) << "the dropped message no longer counts";
}

TEST(DelayedLink, ASendThatFindsThePeerGoneIsRefused) {
  Link l(one_way(1.0));
  l.a->send("in flight");
  l.state->gone = true;
  l.now = 1.0;
  EXPECT_EQ(l.a->send("late"), SendStatus::Closed) << "the due message found the peer gone";
  EXPECT_EQ(l.a->in_flight(), 0u);
}

TEST(DelayedLink, QueueBytesMustBePositive) {
  Link l(one_way(1.0));
  DelaySpec d = one_way(1.0);
  d.queue_bytes = 0;
  EXPECT_THROW(l.a->set_delay(d), std::invalid_argument);
}

}  // namespace
