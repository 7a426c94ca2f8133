// config/examples/teleop.yaml over real sockets: the robot alone (`rhr run --role robot`)
// in one process, the operator (`rhr run --role operator`, `rhr rcp --script`) in others,
// and bad input against the running server — each answered with its code or a clean
// close, the server unharmed and other sessions unaffected.
#include <arpa/inet.h>
#include <fcntl.h>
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
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rhr_test/child_process.hpp"
#include "rhr_test/temp_dir.hpp"

namespace {

using Clock = std::chrono::steady_clock;

using rhr_test::Child;
using rhr_test::free_port;
using rhr_test::read_file;

// A raw loopback client: whatever bytes, lines back. `source` is the address it connects
// from: Linux routes all of 127.0.0.0/8 to the loopback, so 127.0.0.2 is another host as
// far as the robot can tell.
class Raw {
 public:
  explicit Raw(int port, const char* source = nullptr) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (source) {
      sockaddr_in from{};
      from.sin_family = AF_INET;
      ::inet_pton(AF_INET, source, &from.sin_addr);
      if (::bind(fd_, reinterpret_cast<sockaddr*>(&from), sizeof from) != 0) return;
    }
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ok_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  ~Raw() {
    if (fd_ >= 0) ::close(fd_);
  }
  Raw(const Raw&) = delete;
  Raw& operator=(const Raw&) = delete;
  bool ok() const { return ok_; }
  bool send(const std::string& bytes) {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return false;
      sent += static_cast<std::size_t>(n);
    }
    return true;
  }
  // The next line, or nullopt on timeout; "<closed>" once the server closed.
  std::optional<std::string> line(std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    const auto until = Clock::now() + timeout;
    for (;;) {
      if (auto nl = buf_.find('\n'); nl != std::string::npos) {
        std::string l = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return l;
      }
      if (closed_) return std::string("<closed>");
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char b[65536];
      const ssize_t n = ::recv(fd_, b, sizeof b, 0);
      if (n <= 0) {
        closed_ = true;
      } else {
        buf_.append(b, static_cast<std::size_t>(n));
      }
    }
  }
  // A line (or "<closed>") if one has come, without waiting for one.
  std::optional<std::string> line_if_any() {
    pollfd p{fd_, POLLIN, 0};
    if (buf_.find('\n') == std::string::npos && !closed_ && ::poll(&p, 1, 0) <= 0) {
      return std::nullopt;
    }
    return line(std::chrono::milliseconds(100));
  }
  // Sends a line and returns the replies up to the first OK/KO COMMAND ... final one.
  std::string ask(const std::string& l) {
    send(l + "\n");
    auto r = line();
    return r ? *r : "<timeout>";
  }

 private:
  int fd_ = -1;
  bool ok_ = false;
  bool closed_ = false;
  std::string buf_;
};

class Teleop : public ::testing::Test {
 protected:
  void SetUp() override {
    port_ = free_port();
    std::string graph = read_file(std::string(RHR_SOURCE_DIR) + "/config/examples/teleop.yaml");
    const std::string address = "address: 127.0.0.1:7400";
    const auto at = graph.find(address);
    ASSERT_NE(at, std::string::npos);
    graph.replace(at, address.size(), "address: 127.0.0.1:" + std::to_string(port_) + link_);
    const std::string serves = "serves: { rcp: earth_robot, users: users.yaml }";
    ASSERT_NE(graph.find(serves), std::string::npos);
    graph.replace(graph.find(serves), serves.size(), serves_);
    graph_ = dir_.path() / "teleop.yaml";
    std::ofstream(graph_) << graph;
    std::filesystem::copy_file(std::string(RHR_SOURCE_DIR) + "/config/examples/users.yaml",
                               dir_.path() / "users.yaml");
    robot_ = std::make_unique<Child>(
        std::vector<std::string>{RHR_BINARY, "run", graph_.string(), "--role", "robot", "--path",
                                 RHR_PLUGIN_DIR},
        dir_.path() / "robot.log");
    // Ready once it accepts.
    for (int i = 0; i < 500; ++i) {
      Raw probe(port_);
      if (probe.ok()) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    FAIL() << "the robot never listened:\n" << read_file(dir_.path() / "robot.log");
  }
  void TearDown() override {
    EXPECT_TRUE(robot_->alive()) << "the robot died:\n" << read_file(dir_.path() / "robot.log");
    robot_.reset();
  }
  // A working session, proving the server unharmed.
  void expect_server_serves() {
    Raw c(port_);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c.ask("CONNECT observer watcher moonwalk"), "OK COMMAND 1 COMPLETED");
    EXPECT_EQ(c.ask("QUERY POSITION"), "POSITION 0.000 0.000 1.00");
    EXPECT_EQ(c.line(), "OK COMMAND 2 COMPLETED");
  }

  rhr_test::TempDir dir_{"rhr_teleop"};
  // The robot's `serves:` and more keys of its link; a test may change them before SetUp.
  std::string serves_ = "serves: { rcp: earth_robot, users: users.yaml }";
  std::string link_;
  int port_ = 0;
  std::filesystem::path graph_;
  std::unique_ptr<Child> robot_;
};

TEST_F(Teleop, RobotAndOperatorInTwoProcesses) {
  Child op({RHR_BINARY, "run", graph_.string(), "--role", "operator", "--path", RHR_PLUGIN_DIR},
           dir_.path() / "operator.log");
  ASSERT_EQ(op.wait(), 0) << read_file(dir_.path() / "operator.log");
  const std::string log = read_file(dir_.path() / "operator.log");
  for (const char* l :
       {"< OK COMMAND 1 COMPLETED", "< OK COMMAND 4 QUEUED", "< OK COMMAND 4 STARTED",
        "< OK COMMAND 4 COMPLETED", "< PARAM command.4 COMPLETED", "< POSITION 0.000 0.000 1.00",
        "< SENSOR encoders ", "< KO COMMAND 9 502 MOVE WALKING needs a locomotion component",
        "< OK COMMAND 12 COMPLETED", "12 of 12 lines sent, 1 refused, 0 timed out"}) {
    EXPECT_NE(log.find(l), std::string::npos) << l << "\n" << log;
  }
  expect_server_serves();
}

TEST_F(Teleop, RcpScriptClient) {
  const auto script = dir_.path() / "mission.rcp";
  std::ofstream(script) << "# a mission\nCONNECT operator demo moonwalk\nCONTROL BEGIN\n"
                           "MOVE HEAD RIGHT 10 DEGREES\nQUERY PARAM head_speed\n"
                           "!MOVE TURNING LEFT 90 DEGREES\n!SET warp 9\nDISCONNECT\n";
  Child rcp({RHR_BINARY, "rcp", "127.0.0.1:" + std::to_string(port_), "--script", script.string(),
             "--timeout", "5"},
            dir_.path() / "rcp.log");
  ASSERT_EQ(rcp.wait(), 0) << read_file(dir_.path() / "rcp.log");
  const std::string out = read_file(dir_.path() / "rcp.log");
  for (const char* l :
       {"> CONNECT operator demo moonwalk\nOK COMMAND 1 COMPLETED\n",
        "OK COMMAND 3 QUEUED\nOK COMMAND 3 STARTED\nOK COMMAND 3 COMPLETED\n",
        "PARAM head_speed 0\nOK COMMAND 4 COMPLETED\n", "KO COMMAND 5 502 MOVE TURNING",
        "KO COMMAND 6 550 no parameter 'warp'", "OK COMMAND 7 COMPLETED"}) {
    EXPECT_NE(out.find(l), std::string::npos) << l << "\n" << out;
  }
  // An unexpected KO fails the script.
  std::ofstream(script) << "CONNECT operator demo wrong\n";
  Child bad({RHR_BINARY, "rcp", "127.0.0.1:" + std::to_string(port_), "--script", script.string(),
             "--timeout", "5"},
            dir_.path() / "bad.log");
  EXPECT_EQ(bad.wait(), 1) << read_file(dir_.path() / "bad.log");
  EXPECT_NE(read_file(dir_.path() / "bad.log").find("535 bad user, password or profile"),
            std::string::npos);
}

TEST_F(Teleop, BadInputIsRefusedWithItsCode) {
  Raw c(port_);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c.ask("xyzzy plugh"), "KO COMMAND 1 500 unknown command 'xyzzy'");
  EXPECT_EQ(c.ask("MOVE HEAD LEFT 10 DEGREES"),
            "KO COMMAND 2 530 not connected; send CONNECT <profile> first");
  EXPECT_EQ(c.ask("CONNECT operator"),
            "KO COMMAND 3 535 this robot needs credentials: CONNECT <profile> <user> <password>");
  EXPECT_EQ(c.ask("CONNECT operator demo nope"), "KO COMMAND 4 535 bad user, password or profile");
  EXPECT_EQ(c.ask(std::string("STOP\0now", 8)),
            "KO COMMAND 5 500 control byte 0x00 at column 5 is not allowed in a line");
  EXPECT_EQ(c.ask("\x01\x02\xff\xfe garbage").rfind("KO COMMAND 6 500 ", 0), 0u);
  // A 1 MB line: cut by the link to its limit, refused as too long, the rest dropped.
  EXPECT_EQ(c.ask(std::string(1 << 20, 'A')).rfind("KO COMMAND 7 503 line is", 0), 0u);
  EXPECT_EQ(c.ask("CONNECT operator demo moonwalk"), "OK COMMAND 8 COMPLETED");
  EXPECT_EQ(c.ask("MOVE HEAD UP 5 DEGREES"), "KO COMMAND 9 531 send CONTROL BEGIN before MOVE");

  // Another session holds control: the motion is refused naming it; observers only look.
  Raw other(port_);
  EXPECT_EQ(other.ask("CONNECT operator demo moonwalk"), "OK COMMAND 1 COMPLETED");
  EXPECT_EQ(other.ask("CONTROL BEGIN"), "OK COMMAND 2 COMPLETED");
  EXPECT_EQ(c.line(), "NOTIFY STATE CONTROL demo");
  EXPECT_EQ(c.ask("MOVE HEAD UP 5 DEGREES"), "KO COMMAND 10 453 control is held by demo");
  Raw eve(port_);
  EXPECT_EQ(eve.ask("CONNECT observer watcher moonwalk"), "OK COMMAND 1 COMPLETED");
  EXPECT_EQ(eve.ask("CONTROL BEGIN"),
            "KO COMMAND 2 531 profile of watcher observes; it may not take control");
  EXPECT_EQ(eve.ask("CONNECT operator watcher moonwalk"),
            "KO COMMAND 3 450 already connected as watcher; DISCONNECT first");

  // A truncated line and a close: nothing is answered, nothing breaks.
  {
    Raw cut(port_);
    cut.send("CONNECT operator de");
  }
  EXPECT_EQ(other.ask("QUERY POSITION"), "POSITION 0.000 0.000 1.00");
  EXPECT_EQ(other.line(), "OK COMMAND 3 COMPLETED");
  expect_server_serves();
}

TEST_F(Teleop, AByteASecondDoesNotSlowOthers) {
  Raw slow(port_);
  const std::string line = "QUERY POSITION\n";
  std::atomic<bool> dribbled{false};
  std::thread dribble([&] {
    for (char ch : line) {
      slow.send(std::string(1, ch));
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    dribbled = true;
  });
  // Meanwhile another session logs in (a password check) and is answered five times, all
  // before the slow line is whole (3.75 s): it never waits for the slow session.
  Raw fast(port_);
  EXPECT_EQ(fast.ask("CONNECT observer watcher moonwalk"), "OK COMMAND 1 COMPLETED");
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(fast.ask("QUERY POSITION"), "POSITION 0.000 0.000 1.00");
    fast.line();
  }
  EXPECT_FALSE(dribbled) << "the fast session was answered only after the slow line";
  dribble.join();
  EXPECT_EQ(slow.line(), "KO COMMAND 1 530 not connected; send CONNECT <profile> first");
}

TEST_F(Teleop, AThousandConnectionsAtOnce) {
  // From 100 addresses, 10 each: at most pending_sessions (64) of them wait to log in; each
  // further one closes the oldest of the busiest address. From one address, 16 get in.
  {
    std::vector<std::unique_ptr<Raw>> one;
    for (int i = 0; i < 20; ++i) one.push_back(std::make_unique<Raw>(port_, "127.0.0.9"));
    int from_one = 0;
    for (auto& c : one) {
      const std::string r = c->ask("QUERY POSITION");
      if (r == "KO COMMAND 1 530 not connected; send CONNECT <profile> first") {
        ++from_one;
      } else {
        EXPECT_EQ(r, "KO 421 too many connections from 127.0.0.9 (sessions_per_source = 16)");
      }
    }
    EXPECT_EQ(from_one, 16);
  }
  std::vector<std::unique_ptr<Raw>> many;
  for (int i = 0; i < 1000; ++i) {
    const std::string from = "127.0.1." + std::to_string(1 + i % 100);
    many.push_back(std::make_unique<Raw>(port_, from.c_str()));
  }
  // Once the last is answered every one has been taken (in order), and the oldest closed.
  ASSERT_EQ(many.back()->ask("QUERY POSITION"),
            "KO COMMAND 1 530 not connected; send CONNECT <profile> first");
  int served = 1, full = 0, other = 0;
  many.pop_back();
  for (auto& c : many) {
    if (!c->ok()) {
      ++other;
      continue;
    }
    const std::string r = c->ask("QUERY POSITION");
    if (r == "KO COMMAND 1 530 not connected; send CONNECT <profile> first") {
      ++served;
    } else if (r == "KO 421 the server is full; closing this connection, which has not logged in") {
      ++full;
      EXPECT_EQ(c->line(), "<closed>") << "a refused connection is closed";
    } else {
      ++other;
      ADD_FAILURE() << r;
    }
  }
  EXPECT_EQ(served + full, 1000);
  EXPECT_EQ(other, 0);
  EXPECT_GE(served, 32);
  EXPECT_LE(served, 64);
  many.clear();
  // Closed sessions are forgotten: a new one is served.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  expect_server_serves();
}

TEST_F(Teleop, LostControllingLinkStopsTheRobotAndTheSessionResumes) {
  Raw eve(port_);
  EXPECT_EQ(eve.ask("CONNECT observer watcher moonwalk"), "OK COMMAND 1 COMPLETED");
  {
    Raw demo(port_);
    EXPECT_EQ(demo.ask("CONNECT operator demo moonwalk"), "OK COMMAND 1 COMPLETED");
    EXPECT_EQ(demo.ask("CONTROL BEGIN"), "OK COMMAND 2 COMPLETED");
    EXPECT_EQ(demo.ask("SET head_speed 5"), "OK COMMAND 3 COMPLETED");
    EXPECT_EQ(demo.ask("MOVE HEAD LEFT 60 DEGREES"), "OK COMMAND 4 QUEUED");  // 12 s
    EXPECT_EQ(demo.line(), "OK COMMAND 4 STARTED");
    EXPECT_EQ(eve.line(), "NOTIFY STATE CONTROL demo");
  }  // the console's link drops mid-motion
  const auto lost = Clock::now();
  EXPECT_EQ(eve.line(), "NOTIFY STATE CONTROL demo (link lost)");
  EXPECT_EQ(eve.line(), "NOTIFY STATE CONTROL none");
  EXPECT_LT(Clock::now() - lost, std::chrono::milliseconds(1500)) << "watchdog_s is 0.5 s";
  Raw back(port_);
  EXPECT_EQ(back.ask("CONNECT operator demo moonwalk"), "OK COMMAND 1 COMPLETED");
  EXPECT_EQ(back.line(), "NOTIFY STATE SESSION resumed 4");
  EXPECT_EQ(back.ask("QUERY PARAM command.4"),
            "PARAM command.4 FAILED 451 link lost; stopped after watchdog_s = 0.5 s");
  EXPECT_EQ(back.line(), "OK COMMAND 5 COMPLETED");
  EXPECT_EQ(back.ask("CONTROL BEGIN"), "OK COMMAND 6 COMPLETED");
}

TEST_F(Teleop, ALoginFloodFromOneAddressDoesNotLockOutAnOperator) {
  // Two dozen connections from 127.0.0.2 guess demo's password (each guess a real Argon2id
  // check of 64 MiB) as fast as the robot answers.
  std::vector<std::unique_ptr<Raw>> flood;
  for (int i = 0; i < 24; ++i) flood.push_back(std::make_unique<Raw>(port_, "127.0.0.2"));
  std::atomic<bool> stop{false};
  std::atomic<int> refused{0}, busy{0}, backoff{0}, wrong{0};
  std::vector<std::thread> guessers;
  for (auto& c : flood) {
    guessers.emplace_back([&, raw = c.get()] {
      while (!stop) {
        const std::string r = raw->ask("CONNECT operator demo guess");
        if (r.find("too many connections from 127.0.0.2") != std::string::npos) {
          ++refused;
          return;
        }
        if (r.find(" 421 ") != std::string::npos) ++busy;
        if (r.find(" 455 too many failed logins") != std::string::npos) ++backoff;
        if (r.find(" 535 ") != std::string::npos) ++wrong;
        if (r == "<closed>" || r == "<timeout>") return;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  // The operator at another address logs in as demo: checked at once, not refused.
  Raw op(port_, "127.0.0.1");
  ASSERT_TRUE(op.ok());
  const auto t0 = Clock::now();
  EXPECT_EQ(op.ask("CONNECT operator demo moonwalk"), "OK COMMAND 1 COMPLETED");
  const auto took = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0);
  EXPECT_EQ(op.ask("CONTROL BEGIN"), "OK COMMAND 2 COMPLETED");
  // The flood goes on until its address backs off (three failed checks: slow on a busy
  // machine).
  for (int i = 0; i < 1000 && backoff == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  stop = true;
  for (auto& g : guessers) g.join();
  RecordProperty("operator_login_ms", static_cast<int>(took.count()));
  EXPECT_LT(took, std::chrono::seconds(5)) << "a few password checks at most, not the flood's";
  EXPECT_EQ(refused, 8) << "sessions_per_source = 16";
  EXPECT_GT(busy, 0) << "logins_per_source = 2";
  EXPECT_GT(backoff, 0) << "after 3 failures the address backs off";
  EXPECT_GE(wrong, 3);
}

TEST_F(Teleop, AnOperatorCannotSetTheWatchdogBeyondTheGraphsBound) {
  Raw c(port_);
  EXPECT_EQ(c.ask("CONNECT operator demo moonwalk"), "OK COMMAND 1 COMPLETED");
  EXPECT_EQ(c.ask("CONTROL BEGIN"), "OK COMMAND 2 COMPLETED");
  EXPECT_EQ(c.ask("SET watchdog_s 86400"),
            "KO COMMAND 3 501 watchdog_s must be a number in [0.001, 5] s (bounds set by the "
            "robot's graph)");
  EXPECT_EQ(c.ask("SET watchdog_s 5"), "OK COMMAND 4 COMPLETED");
}

// The same robot with small limits, so that they are hit within a second.
class TeleopLimits : public Teleop {
 protected:
  TeleopLimits() {
    serves_ =
        "serves:\n"
        "      rcp: earth_robot\n"
        "      users: users.yaml\n"
        "      limits: { max_sessions: 40, reserved_sessions: 4, sessions_per_source: 8,\n"
        "                pending_sessions: 20, idle_timeout_s: 0.5 }";
  }
};

// The same robot with a liveness rule on its link and a tighter bound on watchdog_s.
class TeleopLiveness : public Teleop {
 protected:
  TeleopLiveness() {
    serves_ =
        "serves:\n"
        "      rcp: earth_robot\n"
        "      users: users.yaml\n"
        "      runtime: { watchdog_s: { value: 0.5, max: 1 } }";
    link_ = "\n    liveness_s: 0.5";
  }
};

TEST_F(TeleopLimits, IdleConnectionsThatReconnectAtOnceDoNotKeepAnOperatorOut) {
  // One address: 8 connections, the rest refused at once.
  std::vector<std::unique_ptr<Raw>> one;
  for (int i = 0; i < 12; ++i) one.push_back(std::make_unique<Raw>(port_, "127.0.0.2"));
  for (int i = 8; i < 12; ++i) {
    EXPECT_EQ(one[i]->line(),
              "KO 421 too many connections from 127.0.0.2 (sessions_per_source = 8)");
    EXPECT_EQ(one[i]->line(), "<closed>");
  }
  EXPECT_FALSE(one[7]->line(std::chrono::milliseconds(100)).has_value()) << "the eighth waits";
  // Eight more addresses keep 64 idle connections open, each reconnecting the moment the
  // robot closes it.
  std::atomic<bool> stop{false};
  std::atomic<int> closed{0};
  std::thread churn([&] {
    std::vector<std::unique_ptr<Raw>> idle;
    std::vector<std::string> from;
    for (int i = 0; i < 64; ++i) {
      from.push_back("127.0.0." + std::to_string(3 + i % 8));
      idle.push_back(std::make_unique<Raw>(port_, from.back().c_str()));
    }
    while (!stop) {
      for (std::size_t i = 0; i < idle.size() && !stop; ++i) {
        const auto l = idle[i]->line_if_any();
        if (!l) continue;
        ++closed;
        idle[i] = std::make_unique<Raw>(port_, from[i].c_str());
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  Raw op(port_, "127.0.0.1");
  ASSERT_TRUE(op.ok());
  EXPECT_EQ(op.ask("CONNECT operator demo moonwalk"), "OK COMMAND 1 COMPLETED");
  EXPECT_EQ(op.ask("CONTROL BEGIN"), "OK COMMAND 2 COMPLETED");
  stop = true;
  churn.join();
  EXPECT_GT(closed, 0) << "the robot closed idle connections to make room";
  // A logged-in observer that says nothing gives its slot back after idle_timeout_s.
  Raw eve(port_, "127.0.0.1");
  EXPECT_EQ(eve.ask("CONNECT observer watcher moonwalk"), "OK COMMAND 1 COMPLETED");
  EXPECT_EQ(eve.line(), "KO 421 no line for 0.5 s (idle_timeout_s); closing");
  EXPECT_EQ(eve.line(), "<closed>");
}

TEST_F(TeleopLiveness, ASilentControllerLosesItsMotionAndTheGraphBoundsSet) {
  Raw demo(port_);
  EXPECT_EQ(demo.ask("CONNECT operator demo moonwalk"), "OK COMMAND 1 COMPLETED");
  EXPECT_EQ(demo.ask("CONTROL BEGIN"), "OK COMMAND 2 COMPLETED");
  EXPECT_EQ(demo.ask("SET watchdog_s 2"),
            "KO COMMAND 3 501 watchdog_s must be a number in [0.001, 1] s (bounds set by the "
            "robot's graph)");
  EXPECT_EQ(demo.ask("SET head_speed 5"), "OK COMMAND 4 COMPLETED");
  EXPECT_EQ(demo.ask("MOVE HEAD LEFT 60 DEGREES"), "OK COMMAND 5 QUEUED");  // 12 s
  EXPECT_EQ(demo.line(), "OK COMMAND 5 STARTED");
  // The link stays open; the console says nothing for liveness_s = 0.5 s.
  const auto t0 = Clock::now();
  EXPECT_EQ(demo.line(), "KO COMMAND 5 451 no line from demo for liveness_s = 0.5 s; stopped");
  EXPECT_EQ(demo.line(), "NOTIFY STATE CONTROL none");
  EXPECT_LT(Clock::now() - t0, std::chrono::milliseconds(1500));
  EXPECT_EQ(demo.ask("QUERY PARAM control"), "PARAM control none");
}

}  // namespace

// The robot served over TLS (a throwaway PKI made by rhr_tcp_test_pki), the operator's
// console `rhr rcp tls:...` verifying it against the CA; a console without the CA, or
// without TLS, is refused and the robot keeps serving.
TEST(TeleopTls, RcpConsoleOverTls) {
  rhr_test::TempDir dir("rhr_teleop_tls");
  const auto pki = dir.path() / "pki";
  Child make_pki({RHR_TEST_PKI_TOOL, pki.string()}, dir.path() / "pki.log");
  ASSERT_EQ(make_pki.wait(), 0) << read_file(dir.path() / "pki.log");

  const int port = free_port();
  std::string graph = read_file(std::string(RHR_SOURCE_DIR) + "/config/examples/teleop.yaml");
  const std::string address = "address: 127.0.0.1:7400";
  const std::string params = "params: { framing: line, max_message_bytes: 4096 }";
  ASSERT_NE(graph.find(address), std::string::npos);
  ASSERT_NE(graph.find(params), std::string::npos);
  graph.replace(graph.find(address), address.size(),
                "address: tls:127.0.0.1:" + std::to_string(port));
  graph.replace(graph.find(params), params.size(),
                "params: { framing: line, max_message_bytes: 4096, tls_cert: pki/server.pem, "
                "tls_key: pki/server.key }");
  const auto graph_file = dir.path() / "teleop.yaml";
  std::ofstream(graph_file) << graph;
  std::filesystem::copy_file(std::string(RHR_SOURCE_DIR) + "/config/examples/users.yaml",
                             dir.path() / "users.yaml");
  Child robot({RHR_BINARY, "run", graph_file.string(), "--role", "robot", "--path", RHR_PLUGIN_DIR},
              dir.path() / "robot.log");

  const auto script = dir.path() / "mission.rcp";
  std::ofstream(script) << "CONNECT operator demo moonwalk\nCONTROL BEGIN\n"
                           "MOVE HEAD LEFT 10 DEGREES\nQUERY POSITION\nDISCONNECT\n";
  const std::string tls_address = "tls:127.0.0.1:" + std::to_string(port);
  const std::string ca = "tls_ca=" + (pki / "ca.pem").string();
  // The robot may still be starting: the console retries connecting for 5 s.
  Child rcp({RHR_BINARY, "rcp", tls_address, "--param", ca, "--script", script.string(),
             "--timeout", "5"},
            dir.path() / "rcp.log");
  ASSERT_EQ(rcp.wait(), 0) << read_file(dir.path() / "rcp.log")
                           << read_file(dir.path() / "robot.log");
  const std::string out = read_file(dir.path() / "rcp.log");
  for (const char* l :
       {"OK COMMAND 1 COMPLETED", "OK COMMAND 3 COMPLETED",
        "POSITION 0.000 0.000 1.00\nOK COMMAND 4 COMPLETED", "OK COMMAND 5 COMPLETED"}) {
    EXPECT_NE(out.find(l), std::string::npos) << l << "\n" << out;
  }

  // Without the CA, the robot's certificate cannot be verified.
  Child unverified({RHR_BINARY, "rcp", tls_address, "--script", script.string()},
                   dir.path() / "unverified.log");
  EXPECT_EQ(unverified.wait(), 1);
  EXPECT_NE(read_file(dir.path() / "unverified.log").find("certificate verify failed"),
            std::string::npos)
      << read_file(dir.path() / "unverified.log");

  // A console that does not speak TLS gets no reply and fails its script.
  Child plain({RHR_BINARY, "rcp", "127.0.0.1:" + std::to_string(port), "--script", script.string(),
               "--timeout", "2"},
              dir.path() / "plain.log");
  EXPECT_EQ(plain.wait(), 1) << read_file(dir.path() / "plain.log");
  EXPECT_EQ(read_file(dir.path() / "plain.log").find("OK COMMAND"), std::string::npos);

  // A parameter the transport does not have is named.
  Child typo(
      {RHR_BINARY, "rcp", tls_address, "--param", "tls_cafile=x", "--script", script.string()},
      dir.path() / "typo.log");
  EXPECT_EQ(typo.wait(), 1);
  EXPECT_NE(read_file(dir.path() / "typo.log").find("no parameter 'tls_cafile'"), std::string::npos)
      << read_file(dir.path() / "typo.log");

  // The robot served all of that and still serves.
  Child again({RHR_BINARY, "rcp", tls_address, "--param", ca, "--script", script.string()},
              dir.path() / "again.log");
  EXPECT_EQ(again.wait(), 0) << read_file(dir.path() / "again.log");
  EXPECT_TRUE(robot.alive()) << read_file(dir.path() / "robot.log");
}
