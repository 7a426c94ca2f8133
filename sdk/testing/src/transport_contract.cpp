// The transport contract (transport.hpp): whole, ordered messages both ways; orderly
// close; bounded queues; clean errors for links that cannot be set up.

#include <chrono>
#include <cstdlib>
#include <future>
#include <stdexcept>
#include <thread>

#include "rhr/sdk/transport.hpp"
#include "suite_support.hpp"

namespace rhr::testing {
namespace {

using namespace std::chrono_literals;
using sdk::Channel;
using sdk::Received;
using sdk::SendStatus;
using sdk::Transport;
using sdk::TransportError;
using Clock = std::chrono::steady_clock;

// Addresses are the backend's own format, so the suite tries a few common spellings; the
// first one the backend accepts is used. RHR_CONTRACT_TRANSPORT_ADDRESS, when set, is
// tried first, with every "{}" replaced by a token unique to the test.
std::vector<std::string> candidate_addresses(const std::string& token) {
  std::vector<std::string> out;
  if (const char* custom = std::getenv("RHR_CONTRACT_TRANSPORT_ADDRESS")) {
    std::string a = custom;
    for (auto at = a.find("{}"); at != std::string::npos; at = a.find("{}")) {
      a.replace(at, 2, token);
    }
    out.push_back(a);
  }
  out.push_back(token);                // named in-process / local endpoints
  out.push_back("127.0.0.1:0");        // host:port, system-chosen port
  out.push_back("tcp://127.0.0.1:0");  // URL style
  out.push_back("localhost:0");
  return out;
}

double elapsed_ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

// Prints a message without flooding the log with 64 KiB of text.
std::string preview(const std::string& m) {
  if (m.size() <= 40) return "\"" + m + "\"";
  return "\"" + m.substr(0, 40) + "...\" (" + std::to_string(m.size()) + " bytes)";
}

void expect_same_messages(const std::vector<std::string>& got, const std::vector<std::string>& want,
                          const char* direction) {
  EXPECT_EQ(got.size(), want.size()) << direction << ": message count";
  for (std::size_t i = 0; i < std::min(got.size(), want.size()); ++i) {
    if (got[i] != want[i]) {
      ADD_FAILURE() << direction << ": message " << i << " is " << preview(got[i]) << ", sent "
                    << preview(want[i]);
      return;
    }
  }
}

// Sends every message from `from` while reading at `to`, reading early whenever the
// sender reports Full, and returns what arrived.
std::vector<std::string> transfer(Channel& from, Channel& to,
                                  const std::vector<std::string>& messages) {
  std::vector<std::string> got;
  auto read_one = [&](std::chrono::milliseconds timeout) {
    const Received r = to.receive(timeout);
    if (r.status == Received::Message) got.push_back(r.message);
    if (r.status == Received::Closed) ADD_FAILURE() << "receive reported Closed on an open link";
    return r.status;
  };
  for (const std::string& m : messages) {
    const auto deadline = Clock::now() + 10s;
    for (;;) {
      const SendStatus s = from.send(m);
      if (s == SendStatus::Sent) break;
      if (s == SendStatus::Closed) {
        ADD_FAILURE() << "send reported Closed on an open link";
        return got;
      }
      if (Clock::now() > deadline) {
        ADD_FAILURE() << "send stayed Full for 10 s although the peer reads";
        return got;
      }
      if (read_one(10ms) == Received::Closed) return got;
    }
  }
  const auto deadline = Clock::now() + 10s;
  while (got.size() < messages.size() && Clock::now() < deadline) {
    if (read_one(100ms) == Received::Closed) break;
  }
  return got;
}

// Messages of the shapes a link carries: RCP lines, empty ones, large documents.
std::vector<std::string> assorted_messages(const std::string& tag) {
  std::string large(64 * 1024, ' ');
  for (std::size_t i = 0; i < large.size(); ++i) large[i] = static_cast<char>('a' + i % 26);
  return {tag + " first",
          "",
          "MOVE WALKING 4",
          "  leading and trailing spaces  ",
          "tab\tseparated\tfields",
          large,
          "",
          "unicode: \xc3\xa4\xc3\xb6\xc3\xbc \xe2\x82\xac",
          tag + " last"};
}

struct Link {
  std::unique_ptr<sdk::Listener> listener;
  std::unique_ptr<Channel> client;
  std::unique_ptr<Channel> server;
};

class TransportContract : public detail::ContractTest<Transport> {
 protected:
  // Listens on a fresh address; fails the test when the backend takes none of them.
  void listen_fresh(std::unique_ptr<sdk::Listener>* out) {
    const std::string token =
        detail::unique_token("contract_" + GetParam().name + "_" + detail::current_test_name());
    std::string refusals;
    for (const std::string& address : candidate_addresses(token)) {
      try {
        *out = subject_->listen(address);
        if (*out) {
          EXPECT_FALSE((*out)->address().empty()) << "listener on '" << address << "'";
          return;
        }
        refusals += "\n  '" + address + "': listen returned null";
      } catch (const TransportError& e) {
        refusals += "\n  '" + address + "': " + e.what();
      }
    }
    FAIL() << "the transport refused every candidate address (set "
              "RHR_CONTRACT_TRANSPORT_ADDRESS, with {} for a unique token):"
           << refusals;
  }

  // An established link: connect runs on another thread in case the backend needs
  // accept() and connect() to meet.
  void open_link(Link* link) {
    ASSERT_NO_FATAL_FAILURE(listen_fresh(&link->listener));
    const std::string address = link->listener->address();
    Transport* transport = subject_.get();
    auto pending = std::async(std::launch::async,
                              [transport, address] { return transport->connect(address, 5000ms); });
    link->server = link->listener->accept(10000ms);
    link->client = pending.get();
    ASSERT_NE(link->client, nullptr) << "connect('" << address << "') returned null";
    ASSERT_NE(link->server, nullptr) << "accept on '" << address << "' saw no peer";
    EXPECT_TRUE(link->client->is_open());
    EXPECT_TRUE(link->server->is_open());
  }
};

TEST_P(TransportContract, MessagesArriveWholeAndInOrderBothWays) {
  Link link;
  ASSERT_NO_FATAL_FAILURE(open_link(&link));
  const auto up = assorted_messages("client");
  expect_same_messages(transfer(*link.client, *link.server, up), up, "client -> server");
  const auto down = assorted_messages("server");
  expect_same_messages(transfer(*link.server, *link.client, down), down, "server -> client");
}

TEST_P(TransportContract, ManyMessagesKeepTheirOrder) {
  Link link;
  ASSERT_NO_FATAL_FAILURE(open_link(&link));
  std::vector<std::string> up, down;
  for (int i = 0; i < 2000; ++i) {
    up.push_back("OK COMMAND " + std::to_string(i) + " COMPLETED");
    down.push_back(std::string(static_cast<std::size_t>(i % 97), 'x') + std::to_string(i));
  }
  expect_same_messages(transfer(*link.client, *link.server, up), up, "client -> server");
  expect_same_messages(transfer(*link.server, *link.client, down), down, "server -> client");
}

TEST_P(TransportContract, CloseDeliversPendingMessagesThenReportsClosed) {
  for (const bool client_closes : {true, false}) {
    SCOPED_TRACE(client_closes ? "client closes" : "server closes");
    Link link;
    ASSERT_NO_FATAL_FAILURE(open_link(&link));
    Channel& closer = client_closes ? *link.client : *link.server;
    Channel& reader = client_closes ? *link.server : *link.client;
    const std::vector<std::string> sent = {"one", "", "three"};
    for (const auto& m : sent) ASSERT_EQ(closer.send(m), SendStatus::Sent);
    closer.close();
    EXPECT_NO_THROW(closer.close()) << "close() is idempotent";
    EXPECT_FALSE(closer.is_open());
    EXPECT_EQ(closer.send("after close"), SendStatus::Closed);

    std::vector<std::string> got;
    Received r;
    const auto deadline = Clock::now() + 10s;
    while (Clock::now() < deadline) {
      r = reader.receive(1000ms);
      if (r.status != Received::Message) break;
      got.push_back(r.message);
    }
    expect_same_messages(got, sent, "before the close");
    EXPECT_EQ(r.status, Received::Closed) << "after the pending messages, receive reports Closed";
    const auto t0 = Clock::now();
    EXPECT_EQ(reader.receive(1000ms).status, Received::Closed) << "and keeps reporting it";
    EXPECT_LT(elapsed_ms(t0), 900) << "a closed link does not wait for the timeout";
    EXPECT_EQ(reader.send("to a closed peer"), SendStatus::Closed);
    EXPECT_FALSE(reader.is_open());
    EXPECT_NO_THROW(reader.close());
  }
}

TEST_P(TransportContract, ConnectWithoutListenerFailsWithinTheTimeout) {
  std::unique_ptr<sdk::Listener> listener;
  ASSERT_NO_FATAL_FAILURE(listen_fresh(&listener));
  const std::string address = listener->address();
  listener->close();
  listener.reset();
  const auto t0 = Clock::now();
  EXPECT_THROW(subject_->connect(address, 300ms), TransportError)
      << "nobody listens on '" << address << "' any more";
  EXPECT_LT(elapsed_ms(t0), 300 + 5000) << "connect overran its timeout";
}

TEST_P(TransportContract, AnAddressInUseIsRefused) {
  std::unique_ptr<sdk::Listener> first;
  ASSERT_NO_FATAL_FAILURE(listen_fresh(&first));
  EXPECT_THROW(subject_->listen(first->address()), TransportError)
      << "'" << first->address() << "' is already listened on";
}

TEST_P(TransportContract, AcceptWithoutPeerTimesOut) {
  std::unique_ptr<sdk::Listener> listener;
  ASSERT_NO_FATAL_FAILURE(listen_fresh(&listener));
  auto t0 = Clock::now();
  EXPECT_EQ(listener->accept(0ms), nullptr);
  EXPECT_LT(elapsed_ms(t0), 500);
  t0 = Clock::now();
  EXPECT_EQ(listener->accept(50ms), nullptr);
  EXPECT_LT(elapsed_ms(t0), 50 + 2000);
  listener->close();
}

TEST_P(TransportContract, ReceiveTimesOutOnAnEmptyLink) {
  Link link;
  ASSERT_NO_FATAL_FAILURE(open_link(&link));
  auto t0 = Clock::now();
  EXPECT_EQ(link.server->receive(0ms).status, Received::Timeout);
  EXPECT_LT(elapsed_ms(t0), 100) << "a zero timeout just polls";
  t0 = Clock::now();
  EXPECT_EQ(link.client->receive(100ms).status, Received::Timeout);
  EXPECT_LT(elapsed_ms(t0), 100 + 2000);
  ASSERT_EQ(link.client->send("ping"), SendStatus::Sent);
  const Received r = link.server->receive(5000ms);
  ASSERT_EQ(r.status, Received::Message);
  EXPECT_EQ(r.message, "ping");
  EXPECT_EQ(link.server->receive(0ms).status, Received::Timeout);
  EXPECT_TRUE(link.server->is_open());
}

TEST_P(TransportContract, SendBatchIsLikeSendsInOrder) {
  const sdk::Version v = GetParam().interface_version;
  if (v.major == 1 && v.minor < 1) {
    RHR_NOT_RUN("built against rhr.transport " << v.str()
                                               << ": no send_batch; rebuilt against an SDK "
                                                  "with rhr.transport 1.1 it runs");
  }
  Link link;
  ASSERT_NO_FATAL_FAILURE(open_link(&link));
  std::vector<std::string> batch = {"POSITION 0.000 0.000 1.00", "OK COMMAND 1 COMPLETED", ""};
  const sdk::BatchSent r = link.server->send_batch(batch);
  EXPECT_EQ(r.status, SendStatus::Sent);
  EXPECT_EQ(r.sent, batch.size());
  EXPECT_EQ(link.server->send_batch({}).sent, 0u) << "an empty batch sends nothing";
  ASSERT_EQ(link.server->send("after"), SendStatus::Sent);
  batch.push_back("after");
  std::vector<std::string> got;
  for (std::size_t i = 0; i < batch.size(); ++i) {
    const Received m = link.client->receive(5000ms);
    ASSERT_EQ(m.status, Received::Message) << "message " << i;
    got.push_back(m.message);
  }
  expect_same_messages(got, batch, "server -> client (batch, then send)");
  // Many at once, more than one system write takes.
  std::vector<std::string> many;
  for (int i = 0; i < 3000; ++i) many.push_back("OK COMMAND " + std::to_string(i) + " COMPLETED");
  std::size_t done = 0;
  got.clear();
  const auto deadline = Clock::now() + 20s;
  while (got.size() < many.size() && Clock::now() < deadline) {
    if (done < many.size()) {
      const std::vector<std::string> rest(many.begin() + static_cast<std::ptrdiff_t>(done),
                                          many.end());
      const sdk::BatchSent b = link.client->send_batch(rest);
      ASSERT_NE(b.status, SendStatus::Closed);
      done += b.sent;
    }
    const Received m = link.server->receive(10ms);
    if (m.status == Received::Message) got.push_back(m.message);
  }
  expect_same_messages(got, many, "client -> server (batches)");
  link.client->close();
  const auto t0 = Clock::now();
  while (link.server->receive(1000ms).status == Received::Message && elapsed_ms(t0) < 5000) {
  }
  EXPECT_EQ(link.server->send_batch({"x", "y"}).status, SendStatus::Closed);
}

TEST_P(TransportContract, EndsDescribeTheirPeers) {
  Link link;
  ASSERT_NO_FATAL_FAILURE(open_link(&link));
  EXPECT_FALSE(link.client->peer().empty());
  EXPECT_FALSE(link.server->peer().empty());
}

TEST_P(TransportContract, NonReadingPeerMakesSendReportFull) {
  Link link;
  ASSERT_NO_FATAL_FAILURE(open_link(&link));
  // A queue that takes 256 MiB without pushing back is taken as unbounded.
  constexpr std::size_t kPayload = 4096;
  constexpr std::size_t kMaxBytes = std::size_t{256} << 20;
  constexpr std::size_t kMaxSends = 10'000'000;
  auto message = [](std::size_t seq) {
    std::string m = std::to_string(seq) + ":";
    m.resize(kPayload, static_cast<char>('A' + seq % 26));
    return m;
  };
  std::size_t sent = 0;
  SendStatus status = SendStatus::Sent;
  const auto give_up = Clock::now() + 120s;
  while (sent < kMaxSends && sent * kPayload < kMaxBytes && Clock::now() < give_up) {
    status = link.client->send(message(sent));
    if (status != SendStatus::Sent) break;
    ++sent;
  }
  ASSERT_EQ(status, SendStatus::Full) << "after " << sent << " unread messages ("
                                      << sent * kPayload / 1024 << " KiB) send never reported Full";

  // Everything accepted arrives, in order; the refused message does not.
  std::size_t received = 0;
  while (received < sent) {
    const Received r = link.server->receive(5000ms);
    ASSERT_EQ(r.status, Received::Message) << "message " << received << " of " << sent;
    ASSERT_EQ(r.message, message(received)) << "message " << received << " of " << sent;
    ++received;
  }
  EXPECT_EQ(link.server->receive(200ms).status, Received::Timeout)
      << "a message refused with Full was delivered";

  // Once the peer has read, the link takes messages again.
  const auto deadline = Clock::now() + 10s;
  SendStatus again = link.client->send("after");
  while (again == SendStatus::Full && Clock::now() < deadline) {
    std::this_thread::sleep_for(10ms);
    again = link.client->send("after");
  }
  ASSERT_EQ(again, SendStatus::Sent);
  const Received r = link.server->receive(5000ms);
  ASSERT_EQ(r.status, Received::Message);
  EXPECT_EQ(r.message, "after");
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(TransportContract);
INSTANTIATE_TEST_SUITE_P(Contract, TransportContract,
                         ::testing::ValuesIn(subjects(sdk::Kind::Transport)),
                         detail::subject_test_name);

}  // namespace rhr::testing
