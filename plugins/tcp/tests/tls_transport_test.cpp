// The tcp transport over TLS, with real loopback sockets and real OpenSSL: round trips and
// 1 MiB messages in both framings, batches, a slow reader, orderly close, mutual TLS, the
// refusals (unknown CA, wrong name, no client certificate, plaintext on either side), a
// killed peer, a reconnect's new handshake and bad parameters. The certificates are made
// at test time (tls_test_pki.hpp) in a temporary directory.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <random>
#include <thread>

#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include "channel_test_helpers.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/transport.hpp"
#include "tls_test_pki.hpp"

using namespace std::chrono_literals;
using rhr::sdk::Channel;
using rhr::sdk::Listener;
using rhr::sdk::Params;
using rhr::sdk::Received;
using rhr::sdk::SendStatus;
using rhr::sdk::Transport;
using rhr::sdk::TransportError;
using Clock = std::chrono::steady_clock;
using rhr::tcp_test::port_of;
using rhr::tcp_test::receive_one;

namespace {

// The test PKI, made once per test process and removed when it exits.
struct PkiDir {
  PkiDir()
      : path(std::filesystem::temp_directory_path() /
             ("rhr-tls-test-" + std::to_string(::getpid()))),
        pki(rhr::tcp_test::write_test_pki(path.string())) {}
  ~PkiDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::filesystem::path path;
  rhr::tcp_test::TestPki pki;
};

const rhr::tcp_test::TestPki& pki() {
  static PkiDir dir;
  return dir.pki;
}

// A transport whose log lines are kept, to check what a listener says when it drops a
// connection.
struct Tcp {
  explicit Tcp(Params p = {}) {
    handle = std::make_unique<rhr::core::ComponentHandle>(
        loader.create("tcp", rhr::sdk::Kind::Transport));
    p.apply_defaults(handle->info().parameters);
    rhr::sdk::ComponentContext ctx;
    ctx.logger = std::make_shared<spdlog::logger>("rhr.test.tcp", sink);
    ctx.logger->set_level(spdlog::level::debug);
    (*handle)->configure(ctx, p);
    t = handle->as<Transport>();
  }
  std::string log() const {
    std::string all;
    for (const auto& line : sink->last_formatted()) all += line;
    return all;
  }
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink =
      std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(256);
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  std::unique_ptr<rhr::core::ComponentHandle> handle;
  Transport* t = nullptr;
};

// The robot's end: its certificate and key.
Params listener_params() {
  Params p;
  p.set("tls", true);
  p.set("tls_cert", pki().server_cert);
  p.set("tls_key", pki().server_key);
  return p;
}

// The operator's end: the CA that signed the robot's certificate.
Params client_params() {
  Params p;
  p.set("tls", true);
  p.set("tls_ca", pki().ca);
  return p;
}

Params with(Params p, const std::string& name, rhr::sdk::ParamValue v) {
  p.set(name, std::move(v));
  return p;
}

struct Pair {
  std::unique_ptr<Channel> client, server;
};

// Connects (on another thread: the handshake needs both ends) and accepts.
Pair open_pair(Transport& client_side, Listener& l, const std::string& address = "") {
  const std::string a = address.empty() ? l.address() : address;
  auto pending =
      std::async(std::launch::async, [&client_side, a] { return client_side.connect(a, 5000ms); });
  Pair p;
  p.server = l.accept(5000ms);
  p.client = pending.get();
  return p;
}

// What connect() throws (empty when it does not).
std::string connect_error(Transport& t, const std::string& address,
                          std::chrono::milliseconds timeout = 3000ms) {
  try {
    t.connect(address, timeout);
  } catch (const TransportError& e) {
    return e.what();
  }
  return {};
}

// Waits until the channel reports Closed, dropping messages; false after `limit`.
bool closes_within(Channel& ch, std::chrono::milliseconds limit) {
  const auto deadline = Clock::now() + limit;
  while (Clock::now() < deadline) {
    if (ch.receive(50ms).status == Received::Closed) return true;
  }
  return false;
}

std::string random_bytes(std::size_t n, bool no_lf) {
  std::mt19937 rng(7);
  std::string s(n, '\0');
  for (char& c : s) {
    c = static_cast<char>(rng());
    if (no_lf && c == '\n') c = 'n';
  }
  return s;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

class TlsFraming : public ::testing::TestWithParam<std::string> {};

TEST_P(TlsFraming, RoundTripAndAMebibyteEachWay) {
  const bool line = GetParam() == "line";
  Tcp robot(with(listener_params(), "framing", GetParam()));
  Tcp op(with(client_params(), "framing", GetParam()));
  auto l = robot.t->listen("tcp:127.0.0.1:0");
  EXPECT_EQ(l->address().rfind("tls:127.0.0.1:", 0), 0u) << l->address();
  auto [client, server] = open_pair(*op.t, *l);
  ASSERT_TRUE(client && server);
  EXPECT_EQ(client->peer(), l->address());
  EXPECT_EQ(server->peer().rfind("tls:127.0.0.1:", 0), 0u) << server->peer();

  ASSERT_EQ(client->send("QUERY POSITION"), SendStatus::Sent);
  EXPECT_EQ(receive_one(*server), "QUERY POSITION");
  ASSERT_EQ(server->send("POSITION 1 2 0.9"), SendStatus::Sent);
  EXPECT_EQ(receive_one(*client), "POSITION 1 2 0.9");

  const std::string big = random_bytes(1 << 20, line);  // NUL and everything (line: no LF)
  auto sent = std::async(std::launch::async, [&] {
    for (int i = 0; i < 2; ++i) {
      while (client->send(big) == SendStatus::Full) std::this_thread::sleep_for(1ms);
    }
  });
  for (int i = 0; i < 2; ++i) EXPECT_EQ(receive_one(*server), big) << i;
  sent.get();
  while (server->send(big) == SendStatus::Full) std::this_thread::sleep_for(1ms);
  ASSERT_EQ(server->send(""), SendStatus::Sent);
  EXPECT_EQ(receive_one(*client), big);
  EXPECT_EQ(receive_one(*client), "");
  EXPECT_EQ(client->receive(0ms).status, Received::Timeout);
  EXPECT_TRUE(contains(robot.log(), "TLS TLSv1.3")) << "TLS 1.3 when both ends have it";
}

TEST_P(TlsFraming, ABatchArrivesWholeAndInOrder) {
  Tcp robot(with(listener_params(), "framing", GetParam()));
  Tcp op(with(client_params(), "framing", GetParam()));
  auto l = robot.t->listen("127.0.0.1:0");
  auto [client, server] = open_pair(*op.t, *l);
  ASSERT_TRUE(client && server);
  std::vector<std::string> batch;
  for (int i = 0; i < 600; ++i) batch.push_back("line " + std::to_string(i));
  batch.push_back(std::string(40000, 'x'));  // one beyond a record
  batch.push_back("last");
  const auto r = server->send_batch(batch);
  EXPECT_EQ(r.sent, batch.size());
  EXPECT_EQ(r.status, SendStatus::Sent);
  for (std::size_t i = 0; i < batch.size(); ++i) ASSERT_EQ(receive_one(*client), batch[i]) << i;
}

TEST_P(TlsFraming, CloseDeliversEverythingThenClosed) {
  Tcp robot(with(listener_params(), "framing", GetParam()));
  Tcp op(with(client_params(), "framing", GetParam()));
  auto l = robot.t->listen("127.0.0.1:0");
  auto [client, server] = open_pair(*op.t, *l);
  ASSERT_TRUE(client && server);
  const std::string chunk(100000, 'c');
  for (int i = 0; i < 30; ++i) {
    while (client->send(chunk + std::to_string(i)) == SendStatus::Full) {
      std::this_thread::sleep_for(1ms);
    }
  }
  client->close();  // goodbye (length framing), close_notify, FIN — after all of it
  EXPECT_FALSE(client->is_open());
  EXPECT_EQ(client->send("late"), SendStatus::Closed);
  for (int i = 0; i < 30; ++i) ASSERT_EQ(receive_one(*server), chunk + std::to_string(i)) << i;
  EXPECT_TRUE(closes_within(*server, 2000ms));
  EXPECT_EQ(server->send("anyone?"), SendStatus::Closed);
}

INSTANTIATE_TEST_SUITE_P(Framings, TlsFraming, ::testing::Values("length", "line"),
                         [](const auto& p) { return p.param; });

TEST(TlsTransport, AddressFormsAndOneTransportForBothEnds) {
  // tls: true on one transport serving both ends (one process, as `rhr run` without
  // --role): its listener's address reads tls:HOST:PORT.
  Params both = listener_params();
  both.set("tls_ca", pki().ca);
  Tcp tcp(both);
  auto l = tcp.t->listen("localhost:0");
  EXPECT_EQ(l->address().rfind("tls:", 0), 0u) << l->address();
  const std::string port = std::to_string(port_of(l->address()));
  // localhost is the certificate's DNS name, 127.0.0.1 its IP address.
  for (const std::string& a : {"tls:localhost:" + port, "tls://127.0.0.1:" + port,
                               "tcp:127.0.0.1:" + port, "127.0.0.1:" + port}) {
    SCOPED_TRACE(a);
    auto [client, server] = open_pair(*tcp.t, *l, a);
    ASSERT_TRUE(client && server);
    ASSERT_EQ(client->send("hi"), SendStatus::Sent);
    EXPECT_EQ(receive_one(*server), "hi");
  }
  // tls: false, but a tls: address: that link runs TLS.
  Tcp plain_params(with(client_params(), "tls", false));
  auto [client, server] = open_pair(*plain_params.t, *l, "tls:127.0.0.1:" + port);
  ASSERT_TRUE(client && server);
  ASSERT_EQ(server->send("over tls"), SendStatus::Sent);
  EXPECT_EQ(receive_one(*client), "over tls");
  EXPECT_THROW(tcp.t->listen("tls:127.0.0.1"), TransportError);
}

TEST(TlsTransport, SlowReaderBoundsTheSendersMemory) {
  Tcp robot(listener_params());
  Tcp op(with(client_params(), "send_queue_bytes", std::int64_t{64 * 1024}));
  auto l = robot.t->listen("127.0.0.1:0");
  auto [client, server] = open_pair(*op.t, *l);
  ASSERT_TRUE(client && server);
  const std::string m(4096, 'm');
  std::size_t accepted = 0;
  while (client->send(m) == SendStatus::Sent) {
    accepted += m.size();
    ASSERT_LT(accepted, std::size_t{64} << 20) << "send never reported Full";
  }
  std::size_t fulls = 0, total = accepted / m.size();
  auto writer = std::async(std::launch::async, [&] {
    for (int i = 0; i < 1500; ++i) {
      while (client->send(m) == SendStatus::Full) {
        ++fulls;
        std::this_thread::sleep_for(200us);
      }
    }
  });
  total += 1500;
  for (std::size_t i = 0; i < total; ++i) {
    ASSERT_EQ(receive_one(*server).size(), m.size()) << i;
    if (i % 16 == 0) std::this_thread::sleep_for(1ms);
  }
  writer.get();
  EXPECT_GT(fulls, 0u) << "the slow reader pushed back";
  EXPECT_EQ(server->receive(100ms).status, Received::Timeout);
}

TEST(TlsTransport, MutualTlsAcceptsAClientCertificateAndRefusesOthers) {
  Params rp = listener_params();
  rp.set("tls_verify_client", true);
  rp.set("tls_ca", pki().ca);
  Tcp robot(rp);
  auto l = robot.t->listen("127.0.0.1:0");

  Params cp = client_params();
  cp.set("tls_client_cert", pki().client_cert);
  cp.set("tls_client_key", pki().client_key);
  Tcp op(cp);
  {
    auto [client, server] = open_pair(*op.t, *l);
    ASSERT_TRUE(client && server);
    ASSERT_EQ(client->send("CONNECT operator"), SendStatus::Sent);
    EXPECT_EQ(receive_one(*server), "CONNECT operator");
  }
  // No certificate: the listener refuses the handshake. In TLS 1.3 the client's side of it
  // ends first, so the refusal reaches the client on its first use of the link.
  Tcp anonymous(client_params());
  auto refused = [&](Transport& t) {
    std::unique_ptr<Channel> c;
    try {
      c = t.connect(l->address(), 3000ms);
    } catch (const TransportError& e) {
      return std::string(e.what());
    }
    c->send("let me in");
    return closes_within(*c, 3000ms) ? std::string("closed") : std::string();
  };
  EXPECT_FALSE(refused(*anonymous.t).empty()) << "a client without a certificate got in";
  EXPECT_EQ(l->accept(300ms), nullptr);
  // A certificate from another CA: refused too.
  Params ip = client_params();
  ip.set("tls_client_cert", pki().other_client_cert);
  ip.set("tls_client_key", pki().other_client_key);
  Tcp intruder(ip);
  EXPECT_FALSE(refused(*intruder.t).empty()) << "a certificate of an unknown CA got in";
  EXPECT_EQ(l->accept(300ms), nullptr);
  const std::string log = robot.log();
  EXPECT_TRUE(contains(log, "peer did not return a certificate")) << log;
  EXPECT_TRUE(contains(log, "certificate verify failed")) << log;
  RecordProperty("mtls_log", log);
  // And the listener still serves the good client.
  auto [client, server] = open_pair(*op.t, *l);
  ASSERT_TRUE(client && server);
}

TEST(TlsTransport, AnUnknownCaIsRefusedWithTheReason) {
  Tcp robot(listener_params());
  auto l = robot.t->listen("127.0.0.1:0");
  Tcp op(with(client_params(), "tls_ca", pki().other_ca));
  const auto t0 = Clock::now();
  const std::string e = connect_error(*op.t, l->address());
  EXPECT_TRUE(contains(e, "certificate verify failed")) << e;
  EXPECT_TRUE(contains(e, "unable to get local issuer certificate")) << e;
  RecordProperty("unknown_ca_error", e);
  EXPECT_TRUE(contains(e, pki().other_ca)) << e;
  EXPECT_TRUE(contains(e, l->address())) << e;
  EXPECT_LT(Clock::now() - t0, 2s);
  EXPECT_EQ(l->accept(200ms), nullptr) << "the listener took a refused connection";
}

TEST(TlsTransport, AWrongServerNameIsRefused) {
  Tcp robot(listener_params());
  auto l = robot.t->listen("127.0.0.1:0");
  Tcp op(with(client_params(), "tls_server_name", std::string("robot7.example")));
  const std::string e = connect_error(*op.t, l->address());
  EXPECT_TRUE(contains(e, "certificate verify failed")) << e;
  EXPECT_TRUE(contains(e, "hostname mismatch")) << e;
  EXPECT_TRUE(contains(e, "robot7.example")) << e;
  RecordProperty("name_error", e);
  // The right name, given explicitly, is accepted on an address that is not it.
  Tcp named(with(client_params(), "tls_server_name", std::string("localhost")));
  auto [client, server] = open_pair(*named.t, *l);
  EXPECT_TRUE(client && server);
}

TEST(TlsTransport, APlaintextClientIsDroppedWhileTlsClientsAreServed) {
  Tcp robot(with(listener_params(), "tls_handshake_ms", std::int64_t{500}));
  auto l = robot.t->listen("127.0.0.1:0");
  const std::string plain_address = "tcp:127.0.0.1:" + std::to_string(port_of(l->address()));
  Tcp plain;
  auto intruder = plain.t->connect(plain_address, 2000ms);  // TCP itself connects
  ASSERT_EQ(intruder->send("CONNECT operator demo moonwalk"), SendStatus::Sent);
  // And one that connects and says nothing at all.
  auto silent = plain.t->connect(plain_address, 2000ms);

  Tcp op(client_params());
  auto [client, server] = open_pair(*op.t, *l);
  ASSERT_TRUE(client && server) << "the plaintext clients blocked the TLS one";
  ASSERT_EQ(client->send("hello"), SendStatus::Sent);
  EXPECT_EQ(receive_one(*server), "hello");
  // The plaintext client is dropped at once, the silent one after tls_handshake_ms.
  EXPECT_TRUE(closes_within(*intruder, 2000ms));
  EXPECT_TRUE(closes_within(*silent, 3000ms));
  EXPECT_EQ(l->accept(100ms), nullptr) << "a plaintext client was handed on";
  const std::string log = robot.log();
  EXPECT_TRUE(contains(log, "TLS handshake failed") && contains(log, "not a TLS client")) << log;
  EXPECT_TRUE(contains(log, "no TLS handshake within 500 ms")) << log;
  RecordProperty("listener_log", log);
  auto again = open_pair(*op.t, *l);
  EXPECT_TRUE(again.client && again.server) << "the listener stopped serving";
}

TEST(TlsTransport, ATlsClientOfAPlaintextListenerFailsWithinItsTimeout) {
  Tcp plain;
  auto l = plain.t->listen("127.0.0.1:0");
  Tcp op(client_params());
  // A plaintext host that reads: the ClientHello is a bad frame, it drops the link.
  {
    std::atomic<bool> stop{false};
    auto host = std::async(std::launch::async, [&] {
      while (!stop) {
        if (auto ch = l->accept(50ms)) {
          while (ch->receive(50ms).status != Received::Closed && !stop) {
          }
        }
      }
    });
    const auto t0 = Clock::now();
    const std::string e = connect_error(*op.t, l->address(), 3000ms);
    stop = true;
    host.get();
    EXPECT_TRUE(contains(e, "TLS handshake with tls:127.0.0.1:")) << e;
    EXPECT_TRUE(contains(e, "plaintext")) << e;
    EXPECT_LT(Clock::now() - t0, 3500ms);
    RecordProperty("plaintext_listener_error", e);
  }
  // A plaintext host that never reads: the handshake times out with connect's timeout.
  const auto t0 = Clock::now();
  const std::string e = connect_error(*op.t, l->address(), 600ms);
  const auto took = Clock::now() - t0;
  EXPECT_TRUE(contains(e, "timed out after 600 ms")) << e;
  RecordProperty("silent_listener_error", e);
  EXPECT_TRUE(contains(e, "plaintext")) << e;
  EXPECT_GE(took, 550ms);
  EXPECT_LT(took, 1500ms);
}

TEST(TlsTransport, AKilledPeerMidStreamClosesTheLink) {
  Tcp robot(listener_params());
  auto l = robot.t->listen("127.0.0.1:0");
  const std::string address = l->address();
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The peer: connects over TLS and streams until it is killed. No goodbye.
    try {
      Tcp op(client_params());
      auto c = op.t->connect(address, 5000ms);
      const std::string m(10000, 'k');
      for (;;) {
        if (c->send(m) == SendStatus::Closed) ::_exit(1);
        std::this_thread::sleep_for(100us);
      }
    } catch (...) {
      ::_exit(2);
    }
  }
  auto server = l->accept(5000ms);
  ASSERT_TRUE(server);
  for (int i = 0; i < 20; ++i) ASSERT_EQ(receive_one(*server).size(), 10000u);
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  const auto t0 = Clock::now();
  EXPECT_TRUE(closes_within(*server, 3000ms));
  EXPECT_LT(Clock::now() - t0, 2s);
  EXPECT_FALSE(server->is_open());
  EXPECT_EQ(server->send("anyone?"), SendStatus::Closed);
}

TEST(TlsTransport, WritingToAKilledPeerIsNoSignal) {
  // TLS writes to a socket whose peer is gone: an error the link reports (Closed), never a
  // SIGPIPE that would end the process.
  Tcp robot(listener_params());
  auto l = robot.t->listen("127.0.0.1:0");
  const std::string address = l->address();
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      Tcp op(client_params());
      auto c = op.t->connect(address, 5000ms);
      c->send("ready");
      ::pause();
    } catch (...) {
    }
    ::_exit(2);
  }
  auto server = l->accept(5000ms);
  ASSERT_TRUE(server);
  EXPECT_EQ(receive_one(*server), "ready");
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  const std::string m(20000, 'w');
  SendStatus s = SendStatus::Sent;
  const auto deadline = Clock::now() + 5s;
  while (s != SendStatus::Closed && Clock::now() < deadline) {
    s = server->send(m);
    if (s == SendStatus::Full) std::this_thread::sleep_for(1ms);
  }
  EXPECT_EQ(s, SendStatus::Closed);
}

TEST(TlsTransport, AClientReconnectsWithANewHandshake) {
  Tcp robot(listener_params());
  auto l = robot.t->listen("127.0.0.1:0");
  Params cp = with(client_params(), "reconnect_ms", std::int64_t{5000});
  Tcp op(cp);
  auto [client, server] = open_pair(*op.t, *l);
  ASSERT_TRUE(client && server);
  ASSERT_EQ(client->send("before"), SendStatus::Sent);
  EXPECT_EQ(receive_one(*server), "before");
  // Reset the server's end under it (RST, no goodbye): a loss, not a close.
  const int fd = server->wait_handle();
  ASSERT_GE(fd, 0);
  const linger hard{1, 0};
  setsockopt(fd, SOL_SOCKET, SO_LINGER, &hard, sizeof hard);
  ::shutdown(fd, SHUT_RDWR);
  EXPECT_EQ(client->receive(300ms).status, Received::Timeout);
  EXPECT_TRUE(client->is_open());
  EXPECT_EQ(client->send("after"), SendStatus::Sent);
  std::unique_ptr<Channel> again;
  const auto deadline = Clock::now() + 5s;
  while (!again && Clock::now() < deadline) {
    client->receive(20ms);  // drives the reconnect
    again = l->accept(0ms);
  }
  ASSERT_TRUE(again) << "the client did not reconnect";
  EXPECT_EQ(receive_one(*again), "after");
  ASSERT_EQ(again->send("welcome back"), SendStatus::Sent);
  EXPECT_EQ(receive_one(*client), "welcome back");
  again->close();
  EXPECT_TRUE(closes_within(*client, 2000ms)) << "an orderly close is not a loss";
}

TEST(TlsTransport, KeepaliveIsSetOnTlsLinks) {
  Tcp robot(with(listener_params(), "keepalive_s", std::int64_t{6}));
  Tcp op(with(client_params(), "keepalive_s", std::int64_t{6}));
  auto l = robot.t->listen("127.0.0.1:0");
  auto [client, server] = open_pair(*op.t, *l);
  ASSERT_TRUE(client && server);
  for (Channel* ch : {client.get(), server.get()}) {
    int on = 0;
    unsigned user_timeout = 0;
    socklen_t len = sizeof on;
    getsockopt(ch->wait_handle(), SOL_SOCKET, SO_KEEPALIVE, &on, &len);
    len = sizeof user_timeout;
    getsockopt(ch->wait_handle(), IPPROTO_TCP, TCP_USER_TIMEOUT, &user_timeout, &len);
    EXPECT_EQ(on, 1);
    EXPECT_EQ(user_timeout, 6000u);
  }
  // The handle polls readable when a message comes, as without TLS.
  ASSERT_EQ(client->send("ping"), SendStatus::Sent);
  pollfd pf{server->wait_handle(), POLLIN, 0};
  EXPECT_EQ(::poll(&pf, 1, 2000), 1);
  EXPECT_EQ(receive_one(*server), "ping");
}

// validate(): what listen() and connect() would refuse, found with no socket, and said of
// the address (endpoint) or the parameter at fault.
TEST(TlsTransport, ValidateFindsBadAddressesAndTlsFilesWithoutASocket) {
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  const auto info = loader.describe("tcp", rhr::sdk::Kind::Transport);
  ASSERT_NE(info.validate, nullptr);
  using Use = rhr::sdk::ValidationContext::Use;
  const auto problems = [&](Params p, std::vector<rhr::sdk::ValidationContext::Endpoint> ends) {
    p.apply_defaults(info.parameters);
    rhr::sdk::ValidationContext v;
    v.endpoints = std::move(ends);
    info.validate(p, v);
    return v.problems();
  };
  auto ps = problems(Params{}, {{"tcp:127.0.0.1:7400", Use::Listen},
                                {"x:1:2:3", Use::Connect},
                                {"robot", Use::Connect},
                                {"tcp:h:65536", Use::Connect}});
  ASSERT_EQ(ps.size(), 2u);
  EXPECT_EQ(ps[0].endpoint, 2);
  EXPECT_TRUE(contains(ps[0].message, "tcp address 'robot' is not tcp:HOST:PORT")) << ps[0].message;
  EXPECT_EQ(ps[1].endpoint, 3);
  EXPECT_TRUE(contains(ps[1].message, "port out of range")) << ps[1].message;
  // TLS: a listener without a certificate, a certificate that is a FIFO, a key not its
  // certificate's; each found as listen() would find it.
  ps = problems(Params{}, {{"tls:127.0.0.1:7400", Use::Listen}});
  ASSERT_EQ(ps.size(), 1u);
  EXPECT_TRUE(contains(ps[0].message, "set tls_cert")) << ps[0].message;
  const std::string fifo = pki().dir + "/cert.fifo";
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ps = problems(with(listener_params(), "tls_cert", fifo), {{"tls:127.0.0.1:0", Use::Listen}});
  ASSERT_EQ(ps.size(), 1u);
  EXPECT_TRUE(contains(ps[0].message, "not a regular file (a FIFO)")) << ps[0].message;
  ::unlink(fifo.c_str());
  ps = problems(with(listener_params(), "tls_key", pki().client_key),
                {{"tls:127.0.0.1:0", Use::Listen}});
  ASSERT_EQ(ps.size(), 1u);
  EXPECT_TRUE(contains(ps[0].message, "does not match")) << ps[0].message;
  // A good listener and a client that only connects in the clear need nothing more.
  EXPECT_TRUE(problems(listener_params(),
                       {{"tls:127.0.0.1:0", Use::Listen}, {"tcp:127.0.0.1:1", Use::Connect}})
                  .empty());
  // A key without its certificate, at the key's parameter.
  ps = problems(with(Params{}, "tls_key", pki().server_key), {});
  ASSERT_EQ(ps.size(), 1u);
  EXPECT_EQ(ps[0].parameter, "tls_key");
}

TEST(TlsTransport, BadParametersGiveClearErrors) {
  // A listener without a certificate.
  {
    Tcp tcp(with(Params{}, "tls", true));
    try {
      tcp.t->listen("127.0.0.1:0");
      ADD_FAILURE() << "listened with TLS and no certificate";
    } catch (const TransportError& e) {
      EXPECT_TRUE(contains(e.what(), "tls_cert")) << e.what();
      RecordProperty("no_cert_error", e.what());
    }
  }
  const std::string missing = pki().dir + "/no-such.pem";
  auto listen_error = [](Params p) {
    Tcp tcp(std::move(p));
    try {
      tcp.t->listen("127.0.0.1:0");
    } catch (const TransportError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string e = listen_error(with(listener_params(), "tls_cert", missing));
  EXPECT_TRUE(contains(e, missing) && contains(e, "No such file")) << e;
  RecordProperty("missing_cert_error", e);
  e = listen_error(with(listener_params(), "tls_key", missing));
  EXPECT_TRUE(contains(e, missing) && contains(e, "tls_key")) << e;
  // A file that is not PEM.
  const std::string junk = pki().dir + "/junk.pem";
  std::ofstream(junk) << "not a certificate\n";
  e = listen_error(with(listener_params(), "tls_cert", junk));
  EXPECT_TRUE(contains(e, junk) && contains(e, "no usable PEM certificate")) << e;
  // A key that is not the certificate's.
  e = listen_error(with(listener_params(), "tls_key", pki().client_key));
  EXPECT_TRUE(contains(e, "does not match")) << e;
  RecordProperty("key_mismatch_error", e);
  // Mutual TLS without a CA to verify clients with.
  e = listen_error(with(listener_params(), "tls_verify_client", true));
  EXPECT_TRUE(contains(e, "tls_ca")) << e;
  // A client's missing CA file: an error before any network.
  {
    Tcp op(with(client_params(), "tls_ca", missing));
    e = connect_error(*op.t, "tls:127.0.0.1:9");
    EXPECT_TRUE(contains(e, missing) && contains(e, "tls_ca")) << e;
  }
  // A key without its certificate is refused at configure.
  EXPECT_THROW(Tcp(with(Params{}, "tls_key", pki().server_key)), std::exception);
  EXPECT_THROW(Tcp(with(Params{}, "tls_client_key", pki().client_key)), std::exception);
}

}  // namespace

// A client that speaks first, at once: the listener's handshake may read its first records
// ahead with the handshake's last, where the socket no longer signals them. A blocking
// receive must still deliver the line at once, not at the end of its timeout.
TEST(TlsTransport, TheFirstLineSentWithTheHandshakeIsReceivedAtOnce) {
  Tcp robot(with(listener_params(), "framing", std::string("line")));
  Tcp op(with(client_params(), "framing", std::string("line")));
  auto l = robot.t->listen("tcp:127.0.0.1:0");
  for (int round = 0; round < 20; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    auto client = std::async(std::launch::async, [&] {
      auto c = op.t->connect(l->address(), 5000ms);
      EXPECT_EQ(c->send("CONNECT operator demo moonwalk"), SendStatus::Sent);
      return c;
    });
    auto server = l->accept(5000ms);
    ASSERT_TRUE(server);
    auto c = client.get();
    // Give the line time to land wherever it lands, then wait on it as a host would.
    std::this_thread::sleep_for(5ms);
    const auto t0 = Clock::now();
    const rhr::sdk::Received r = server->receive(3000ms);
    const auto waited = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0);
    ASSERT_EQ(r.status, rhr::sdk::Received::Message);
    EXPECT_EQ(r.message, "CONNECT operator demo moonwalk");
    EXPECT_LT(waited.count(), 1000) << "ms: the line was held back until the receive timed out";
  }
}
