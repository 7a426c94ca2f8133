// The tcp transport beyond its contract, over real loopback sockets: address forms, large
// binary messages, a slow reader, a killed peer, reconnecting, 1,000 connections at once
// and line framing. Its source is linked in statically (RHR_STATIC_COMPONENTS).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <future>
#include <random>
#include <thread>

#include "channel_test_helpers.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/transport.hpp"

using namespace std::chrono_literals;
using rhr::sdk::Channel;
using rhr::sdk::Received;
using rhr::sdk::SendStatus;
using rhr::sdk::Transport;
using Clock = std::chrono::steady_clock;
using rhr::tcp_test::port_of;
using rhr::tcp_test::receive_one;

namespace {

struct Tcp {
  explicit Tcp(rhr::sdk::Params p = {}) {
    handle = std::make_unique<rhr::core::ComponentHandle>(
        loader.create("tcp", rhr::sdk::Kind::Transport));
    p.apply_defaults(handle->info().parameters);
    (*handle)->configure({}, p);
    t = handle->as<Transport>();
  }
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  std::unique_ptr<rhr::core::ComponentHandle> handle;
  Transport* t = nullptr;
};

// A raw client socket connected to 127.0.0.1:port.
int raw_connect(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

std::string frame(const std::string& m) {
  const auto n = static_cast<std::uint32_t>(m.size());
  std::string f = {static_cast<char>(n >> 24), static_cast<char>(n >> 16),
                   static_cast<char>(n >> 8), static_cast<char>(n)};
  return f + m;
}

}  // namespace

TEST(TcpTransport, AddressForms) {
  Tcp tcp;
  for (const char* a : {"tcp:127.0.0.1:0", "127.0.0.1:0", "tcp://localhost:0", "tcp:[::1]:0"}) {
    SCOPED_TRACE(a);
    std::unique_ptr<rhr::sdk::Listener> l;
    try {
      l = tcp.t->listen(a);
    } catch (const rhr::sdk::TransportError& e) {
      if (std::string(a).find("::1") != std::string::npos) continue;  // no IPv6 here
      FAIL() << e.what();
    }
    EXPECT_EQ(l->address().rfind("tcp:", 0), 0u) << l->address();
    EXPECT_GT(port_of(l->address()), 0);
    auto client = tcp.t->connect(l->address(), 2000ms);
    auto server = l->accept(2000ms);
    ASSERT_TRUE(server);
    EXPECT_EQ(client->peer(), l->address());
  }
  for (const char* bad : {"nonsense", "tcp:", "tcp:127.0.0.1", "tcp:127.0.0.1:99999",
                          "tcp:127.0.0.1:http", "tcp:no-such-host.invalid:80"}) {
    EXPECT_THROW(tcp.t->listen(bad), rhr::sdk::TransportError) << bad;
  }
}

TEST(TcpTransport, OneMebibyteBinaryMessagesBothWays) {
  Tcp tcp;
  auto l = tcp.t->listen("tcp:127.0.0.1:0");
  auto client = tcp.t->connect(l->address(), 2000ms);
  auto server = l->accept(2000ms);
  ASSERT_TRUE(server);
  std::mt19937 rng(1);
  std::string big(1 << 20, '\0');
  for (char& c : big) c = static_cast<char>(rng());  // NUL, LF, everything
  auto sent = std::async(std::launch::async, [&] {
    for (int i = 0; i < 3; ++i) {
      while (client->send(big) == SendStatus::Full) std::this_thread::sleep_for(1ms);
    }
  });
  for (int i = 0; i < 3; ++i) EXPECT_EQ(receive_one(*server), big) << i;
  sent.get();
  ASSERT_EQ(server->send(big), SendStatus::Sent);
  ASSERT_EQ(server->send(""), SendStatus::Sent);
  EXPECT_EQ(receive_one(*client), big);
  EXPECT_EQ(receive_one(*client), "");
}

TEST(TcpTransport, SlowReaderBoundsTheSendersMemory) {
  rhr::sdk::Params p;
  p.set("send_queue_bytes", std::int64_t{64 * 1024});
  Tcp tcp(p);
  auto l = tcp.t->listen("tcp:127.0.0.1:0");
  auto client = tcp.t->connect(l->address(), 2000ms);
  auto server = l->accept(2000ms);
  ASSERT_TRUE(server);
  const std::string m(4096, 'm');
  // Nobody reads: the sender is pushed back after the kernel's buffers and 64 KiB.
  std::size_t accepted = 0;
  while (client->send(m) == SendStatus::Sent) {
    accepted += m.size();
    ASSERT_LT(accepted, std::size_t{64} << 20) << "send never reported Full";
  }
  // A reader taking one message a millisecond gets everything, in order, while the
  // sender keeps trying; the sender is Full again and again, never unbounded.
  std::atomic<bool> done{false};
  std::size_t fulls = 0, total = accepted / m.size();
  auto writer = std::async(std::launch::async, [&] {
    for (int i = 0; i < 2000; ++i) {
      while (client->send(m) == SendStatus::Full) {
        ++fulls;
        std::this_thread::sleep_for(200us);
      }
    }
    done = true;
  });
  total += 2000;
  for (std::size_t i = 0; i < total; ++i) {
    const std::string got = receive_one(*server);
    ASSERT_EQ(got.size(), m.size()) << i;
    if (i % 16 == 0) std::this_thread::sleep_for(1ms);
  }
  writer.get();
  EXPECT_TRUE(done);
  EXPECT_GT(fulls, 0u) << "the slow reader pushed back";
  EXPECT_EQ(server->receive(100ms).status, Received::Timeout);
}

TEST(TcpTransport, AKilledPeerProcessClosesTheLink) {
  Tcp tcp;
  auto l = tcp.t->listen("tcp:127.0.0.1:0");
  const int port = port_of(l->address());
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The peer: connects, sends one message, waits to be killed. No goodbye.
    const int fd = raw_connect(port);
    const std::string f = frame("from the child");
    if (fd < 0 || ::write(fd, f.data(), f.size()) < 0) ::_exit(1);
    ::pause();
    ::_exit(0);
  }
  auto server = l->accept(5000ms);
  ASSERT_TRUE(server);
  EXPECT_EQ(receive_one(*server), "from the child");
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  const auto t0 = Clock::now();
  Received r = server->receive(5000ms);
  EXPECT_EQ(r.status, Received::Closed);
  EXPECT_LT(Clock::now() - t0, 2s);
  EXPECT_FALSE(server->is_open());
  EXPECT_EQ(server->send("anyone?"), SendStatus::Closed);
}

TEST(TcpTransport, ClientReconnectsAfterTheLinkIsReset) {
  // A raw server accepts the client, then resets the link (SO_LINGER 0) and goes away; a
  // transport listener takes the port over; the client reconnects and what it queued in
  // between arrives.
  const int raw = ::socket(AF_INET, SOCK_STREAM, 0);
  const int one = 1;
  setsockopt(raw, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  ASSERT_EQ(::bind(raw, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(raw, 4), 0);
  socklen_t len = sizeof a;
  getsockname(raw, reinterpret_cast<sockaddr*>(&a), &len);
  const int port = ntohs(a.sin_port);

  rhr::sdk::Params p;
  p.set("reconnect_ms", std::int64_t{5000});
  Tcp tcp(p);
  auto client = tcp.t->connect("tcp:127.0.0.1:" + std::to_string(port), 2000ms);
  const int accepted = ::accept(raw, nullptr, nullptr);
  ASSERT_GE(accepted, 0);
  ASSERT_EQ(client->send("before"), SendStatus::Sent);
  const linger hard{1, 0};
  setsockopt(accepted, SOL_SOCKET, SO_LINGER, &hard, sizeof hard);
  ::close(accepted);  // RST
  ::close(raw);

  // The client notices the loss and keeps the channel open.
  EXPECT_EQ(client->receive(300ms).status, Received::Timeout);
  EXPECT_TRUE(client->is_open());
  EXPECT_EQ(client->send("queued while lost"), SendStatus::Sent);

  Tcp server_side;
  auto l = server_side.t->listen("tcp:127.0.0.1:" + std::to_string(port));
  std::unique_ptr<Channel> server;
  const auto deadline = Clock::now() + 5s;
  while (!server && Clock::now() < deadline) {
    client->receive(20ms);  // drives the reconnect
    server = l->accept(0ms);
  }
  ASSERT_TRUE(server) << "the client did not reconnect";
  EXPECT_EQ(receive_one(*server), "queued while lost");
  ASSERT_EQ(server->send("welcome back"), SendStatus::Sent);
  EXPECT_EQ(receive_one(*client), "welcome back");

  // An orderly close is not a loss: the client reports Closed, no reconnect.
  server->close();
  EXPECT_EQ(client->receive(2000ms).status, Received::Closed);
  EXPECT_EQ(l->accept(300ms), nullptr);
}

TEST(TcpTransport, WithoutReconnectALossCloses) {
  const int raw = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  ASSERT_EQ(::bind(raw, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(raw, 4), 0);
  socklen_t len = sizeof a;
  getsockname(raw, reinterpret_cast<sockaddr*>(&a), &len);
  Tcp tcp;
  auto client = tcp.t->connect("127.0.0.1:" + std::to_string(ntohs(a.sin_port)), 2000ms);
  const int accepted = ::accept(raw, nullptr, nullptr);
  ::close(accepted);  // EOF without goodbye
  ::close(raw);
  EXPECT_EQ(client->receive(2000ms).status, Received::Closed);
  EXPECT_EQ(client->send("x"), SendStatus::Closed);
}

TEST(TcpTransport, AThousandConnectionsAtOnce) {
  Tcp tcp;
  auto l = tcp.t->listen("tcp:127.0.0.1:0");
  const std::string address = l->address();
  constexpr int kThreads = 8, kPerThread = 125, kTotal = kThreads * kPerThread;
  std::vector<std::unique_ptr<Channel>> clients(kTotal);
  std::vector<std::thread> connectors;
  std::atomic<int> failures{0};
  for (int t = 0; t < kThreads; ++t) {
    connectors.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i) {
        const int k = t * kPerThread + i;
        try {
          clients[static_cast<std::size_t>(k)] = tcp.t->connect(address, 10000ms);
          clients[static_cast<std::size_t>(k)]->send("hello " + std::to_string(k));
        } catch (const rhr::sdk::TransportError&) {
          ++failures;
        }
      }
    });
  }
  std::vector<std::unique_ptr<Channel>> servers;
  const auto deadline = Clock::now() + 30s;
  while (static_cast<int>(servers.size()) < kTotal && Clock::now() < deadline) {
    if (auto ch = l->accept(100ms)) servers.push_back(std::move(ch));
  }
  for (auto& t : connectors) t.join();
  EXPECT_EQ(failures.load(), 0);
  ASSERT_EQ(static_cast<int>(servers.size()), kTotal);
  std::vector<bool> seen(kTotal, false);
  for (auto& s : servers) {
    const std::string m = receive_one(*s);
    ASSERT_EQ(m.rfind("hello ", 0), 0u) << m;
    const int k = std::stoi(m.substr(6));
    EXPECT_FALSE(seen[static_cast<std::size_t>(k)]);
    seen[static_cast<std::size_t>(k)] = true;
    ASSERT_EQ(s->send("bye " + std::to_string(k)), SendStatus::Sent);
  }
  for (int k = 0; k < kTotal; ++k) {
    EXPECT_EQ(receive_one(*clients[static_cast<std::size_t>(k)]), "bye " + std::to_string(k));
  }
  for (auto& s : servers) s->close();
  for (auto& c : clients) EXPECT_EQ(c->receive(2000ms).status, Received::Closed);
}

TEST(TcpTransport, LineFramingServesLineClients) {
  rhr::sdk::Params p;
  p.set("framing", std::string("line"));
  p.set("max_message_bytes", std::int64_t{1024});
  Tcp tcp(p);
  auto l = tcp.t->listen("tcp:127.0.0.1:0");
  const int fd = raw_connect(port_of(l->address()));
  ASSERT_GE(fd, 0);
  auto server = l->accept(2000ms);
  ASSERT_TRUE(server);
  const std::string huge(1 << 20, 'A');  // a 1 MB line: cut, the rest dropped
  const std::string input = "CONNECT operator\r\nSTOP\n\n" + huge + "\nQUERY POSITION\n";
  std::size_t off = 0;
  auto writer = std::async(std::launch::async, [&] {
    while (off < input.size()) {
      const ssize_t n = ::write(fd, input.data() + off, input.size() - off);
      if (n <= 0) break;
      off += static_cast<std::size_t>(n);
    }
  });
  EXPECT_EQ(receive_one(*server), "CONNECT operator\r");
  EXPECT_EQ(receive_one(*server), "STOP");
  EXPECT_EQ(receive_one(*server), "");
  EXPECT_EQ(receive_one(*server), std::string(1025, 'A')) << "cut to the limit plus one byte";
  EXPECT_EQ(receive_one(*server), "QUERY POSITION");
  writer.get();
  ASSERT_EQ(server->send("OK COMMAND 1 COMPLETED"), SendStatus::Sent);
  EXPECT_THROW(server->send("two\nlines"), std::invalid_argument);
  char buf[64] = {};
  const ssize_t n = ::read(fd, buf, sizeof buf);
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(std::max<ssize_t>(n, 0))),
            "OK COMMAND 1 COMPLETED\n");
  ::close(fd);  // the end of the stream is the close
  EXPECT_EQ(server->receive(2000ms).status, Received::Closed);
}

TEST(TcpTransport, ABadFrameClosesTheLink) {
  rhr::sdk::Params p;
  p.set("max_message_bytes", std::int64_t{1000});
  Tcp tcp(p);
  auto l = tcp.t->listen("tcp:127.0.0.1:0");
  const int fd = raw_connect(port_of(l->address()));
  auto server = l->accept(2000ms);
  ASSERT_TRUE(server);
  const std::string f = frame("fine") + frame(std::string(2000, 'x'));
  ASSERT_EQ(::write(fd, f.data(), f.size()), static_cast<ssize_t>(f.size()));
  EXPECT_EQ(receive_one(*server), "fine");
  EXPECT_EQ(server->receive(2000ms).status, Received::Closed);
  ::close(fd);
}

TEST(TcpTransport, ABatchLeavesInOneWrite) {
  // The lines of a batch reach the peer together: one read takes them all, so a client
  // waiting for a reply wakes once, not once a line.
  rhr::sdk::Params p;
  p.set("framing", std::string("line"));
  Tcp tcp(p);
  auto l = tcp.t->listen("tcp:127.0.0.1:0");
  const int fd = raw_connect(port_of(l->address()));
  ASSERT_GE(fd, 0);
  auto server = l->accept(2000ms);
  ASSERT_TRUE(server);
  const rhr::sdk::BatchSent r =
      server->send_batch({"POSITION 0.000 0.000 1.00", "OK COMMAND 7 COMPLETED"});
  EXPECT_EQ(r.status, SendStatus::Sent);
  EXPECT_EQ(r.sent, 2u);
  pollfd pf{fd, POLLIN, 0};
  ASSERT_EQ(::poll(&pf, 1, 2000), 1);
  char buf[256] = {};
  const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(std::max<ssize_t>(n, 0))),
            "POSITION 0.000 0.000 1.00\nOK COMMAND 7 COMPLETED\n");
  EXPECT_THROW(server->send_batch({"fine", "two\nlines"}), std::invalid_argument);
  ::close(fd);
}

TEST(TcpTransport, ABatchStopsAtAFullQueue) {
  rhr::sdk::Params p;
  p.set("send_queue_bytes", std::int64_t{64 * 1024});
  Tcp tcp(p);
  auto l = tcp.t->listen("tcp:127.0.0.1:0");
  auto client = tcp.t->connect(l->address(), 2000ms);
  auto server = l->accept(2000ms);
  ASSERT_TRUE(server);
  // Nobody reads: batches are taken until the kernel and 64 KiB are full, then cut.
  std::vector<std::string> batch;
  for (int i = 0; i < 64; ++i) batch.push_back(std::string(4096, static_cast<char>('a' + i % 26)));
  std::size_t sent = 0;
  rhr::sdk::BatchSent r;
  for (int round = 0; round < 10000; ++round) {
    r = client->send_batch(batch);
    sent += r.sent;
    if (r.status != SendStatus::Sent) break;
  }
  ASSERT_EQ(r.status, SendStatus::Full);
  EXPECT_LT(r.sent, batch.size());
  // Everything taken arrives, in order, and nothing refused does.
  for (std::size_t i = 0; i < sent; ++i) {
    const std::string got = receive_one(*server);
    ASSERT_EQ(got, batch[i % batch.size()]) << i;
  }
  EXPECT_EQ(server->receive(200ms).status, Received::Timeout);
}

TEST(TcpTransport, KeepaliveIsSetToFindAHalfOpenLink) {
  // A cut cable sends nothing: without keepalive a reader would wait for ever. The link's
  // socket probes an idle peer and drops a link whose data goes unacknowledged.
  rhr::sdk::Params p;
  p.set("keepalive_s", std::int64_t{6});
  Tcp tcp(p);
  auto l = tcp.t->listen("tcp:127.0.0.1:0");
  auto client = tcp.t->connect(l->address(), 2000ms);
  auto server = l->accept(2000ms);
  ASSERT_TRUE(server);
  for (Channel* ch : {client.get(), server.get()}) {
    const int fd = ch->wait_handle();
    ASSERT_GE(fd, 0);
    int on = 0, idle = 0, interval = 0, count = 0;
    unsigned user_timeout = 0;
    socklen_t len = sizeof on;
    getsockopt(fd, SOL_SOCKET, SO_KEEPALIVE, &on, &len);
    len = sizeof idle;
    getsockopt(fd, IPPROTO_TCP, TCP_KEEPIDLE, &idle, &len);
    len = sizeof interval;
    getsockopt(fd, IPPROTO_TCP, TCP_KEEPINTVL, &interval, &len);
    len = sizeof count;
    getsockopt(fd, IPPROTO_TCP, TCP_KEEPCNT, &count, &len);
    len = sizeof user_timeout;
    getsockopt(fd, IPPROTO_TCP, TCP_USER_TIMEOUT, &user_timeout, &len);
    EXPECT_EQ(on, 1);
    EXPECT_EQ(idle, 3);
    EXPECT_EQ(interval, 1);
    EXPECT_EQ(count, 3);
    EXPECT_EQ(user_timeout, 6000u);
    EXPECT_LE(idle + interval * count, 6) << "an idle half-open link is found within keepalive_s";
  }
  // The handle is the link's: it polls readable when a message comes.
  ASSERT_EQ(client->send("ping"), SendStatus::Sent);
  pollfd pf{server->wait_handle(), POLLIN, 0};
  EXPECT_EQ(::poll(&pf, 1, 2000), 1);
  EXPECT_EQ(receive_one(*server), "ping");
  client->close();
  EXPECT_EQ(client->wait_handle(), -1) << "a closed end has no handle";

  rhr::sdk::Params off;
  off.set("keepalive_s", std::int64_t{0});
  Tcp plain(off);
  auto l2 = plain.t->listen("tcp:127.0.0.1:0");
  auto c2 = plain.t->connect(l2->address(), 2000ms);
  int on = 1;
  socklen_t len = sizeof on;
  getsockopt(c2->wait_handle(), SOL_SOCKET, SO_KEEPALIVE, &on, &len);
  EXPECT_EQ(on, 0) << "keepalive_s: 0 turns it off";
}
