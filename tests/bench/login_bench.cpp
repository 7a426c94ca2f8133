// Login figures of the robot's RCP server (docs/rcp.md, "Limits"): the Argon2id check of
// the decoy hash beside that of a user's hash; the time a failed CONNECT takes for a known
// user with a wrong password and for an unknown user (the same work: a decoy check, so the
// ratio is ~1 and timing tells no names apart); and an operator's login time while two
// dozen connections from another address guess demo's password, beside the same login on a
// quiet robot, with the default limits and without backoff (only logins_per_source).
//
//   build/bin/rhr_bench_login        (scripts/bench.sh runs it with the others)
//
// The robot is the runtime's (`rhr run GRAPH --role robot`: wall clock, kinematic plant, tcp
// with line framing, default limits) with a users file of libsodium's interactive cost, as
// `rhr user hash` makes. Clients are plain sockets bound to loopback addresses: Linux routes
// 127.0.0.0/8 to lo, so each address is a source of its own for the robot.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bench_report.hpp"
#include "rhr/core/graph/graph.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/roles/users.hpp"
#include "rhr/core/runtime/runtime.hpp"

using Clock = std::chrono::steady_clock;

namespace {

constexpr const char* kRobotGraph = R"(rhr: 1
name: login_bench
clock: { mode: wall, step_s: 0.001 }
links:
  earth_robot:
    plugin: tcp
    address: 127.0.0.1:0
    params: { framing: line, max_message_bytes: 4096 }
roles:
  robot:
    kind: robot
    components:
      plant: { plugin: kinematic }
    serves: { rcp: earth_robot, users: users.yaml }
)";

// One RCP connection from a chosen loopback address.
class Client {
 public:
  Client(int port, const std::string& source) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in from{};
    from.sin_family = AF_INET;
    ::inet_pton(AF_INET, source.c_str(), &from.sin_addr);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(static_cast<std::uint16_t>(port));
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ok_ = ::bind(fd_, reinterpret_cast<sockaddr*>(&from), sizeof from) == 0 &&
          ::connect(fd_, reinterpret_cast<sockaddr*>(&to), sizeof to) == 0;
    const int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  ~Client() { ::close(fd_); }
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;
  bool ok() const { return ok_; }
  // Sends a line and returns the first line back ("" on a closed link or after 10 s).
  std::string ask(const std::string& line) {
    const std::string out = line + "\n";
    if (::send(fd_, out.data(), out.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(out.size())) {
      return "";
    }
    const auto until = Clock::now() + std::chrono::seconds(10);
    for (;;) {
      if (auto nl = buf_.find('\n'); nl != std::string::npos) {
        std::string l = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return l;
      }
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now()).count();
      if (left <= 0) return "";
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) continue;
      char b[4096];
      const ssize_t n = ::recv(fd_, b, sizeof b, 0);
      if (n <= 0) return "";
      buf_.append(b, static_cast<std::size_t>(n));
    }
  }

 private:
  int fd_ = -1;
  bool ok_ = false;
  std::string buf_;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Milliseconds from CONNECT to its reply, which must start with `expect`.
std::optional<double> timed_connect(int port, const std::string& source, const std::string& line,
                                    const std::string& expect) {
  Client c(port, source);
  if (!c.ok()) return std::nullopt;
  const auto t0 = Clock::now();
  const std::string r = c.ask(line);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (r.rfind(expect, 0) != 0) {
    std::fprintf(stderr, "rhr_bench_login: '%s' from %s answered '%s'\n", line.c_str(),
                 source.c_str(), r.c_str());
    return std::nullopt;
  }
  return ms;
}

// A robot role run by the runtime in a thread of its own, from a graph in `dir`.
class Robot {
 public:
  Robot(const rhr::core::PluginLoader& loader, const std::string& dir, const std::string& limits) {
    std::string text = kRobotGraph;
    const std::string serves = "users: users.yaml";
    text.replace(text.find(serves), serves.size(), serves + limits);
    file_ = dir + "/robot.yaml";
    std::ofstream(file_) << text;
    graph_ = rhr::core::parse_graph(file_);
    rhr::core::check_components(graph_, loader);
    rhr::core::RunOptions run;
    run.role = "robot";
    run.stop = &stop_;
    runtime_ = std::make_unique<rhr::core::Runtime>(graph_, loader, run);
    runtime_->start();
    thread_ = std::thread([this] { runtime_->run(); });
    const std::string address = runtime_->served_address("robot");
    port_ = std::stoi(address.substr(address.rfind(':') + 1));
  }
  ~Robot() {
    stop_ = true;
    thread_.join();
    runtime_->stop();
    std::remove(file_.c_str());
  }
  int port() const { return port_; }

 private:
  std::string file_;
  rhr::core::Graph graph_;
  std::atomic<bool> stop_{false};
  std::unique_ptr<rhr::core::Runtime> runtime_;
  std::thread thread_;
  int port_ = 0;
};

// Median milliseconds of `n` operator logins from 127.0.0.1 (each a new session).
std::vector<double> operator_logins(int port, int n) {
  std::vector<double> t;
  for (int i = 0; i < n; ++i) {
    Client c(port, "127.0.0.1");
    const auto t0 = Clock::now();
    const std::string r = c.ask("CONNECT operator demo moonwalk");
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (r != "OK COMMAND 1 COMPLETED") {
      std::fprintf(stderr, "rhr_bench_login: the operator got '%s'\n", r.c_str());
      continue;
    }
    t.push_back(ms);
    c.ask("DISCONNECT");
  }
  return t;
}

// The operator's logins while 24 connections from 127.0.0.2 guess demo's password.
std::vector<double> logins_during_flood(int port, int n, long& guesses) {
  std::atomic<bool> flooding{true};
  std::atomic<long> answered{0};
  std::vector<std::thread> guessers;
  for (int i = 0; i < 24; ++i) {
    guessers.emplace_back([&] {
      Client c(port, "127.0.0.2");
      while (flooding) {
        const std::string r = c.ask("CONNECT operator demo guess");
        if (r.empty() || r.find("too many connections") != std::string::npos) return;
        ++answered;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  std::vector<double> during = operator_logins(port, n);
  flooding = false;
  for (auto& g : guessers) g.join();
  guesses = answered;
  return during;
}

}  // namespace

int main() {
  char dir_template[] = "/tmp/rhr_bench_login_XXXXXX";
  const char* dir = ::mkdtemp(dir_template);
  if (!dir) {
    std::fprintf(stderr, "rhr_bench_login: mkdtemp failed\n");
    return 1;
  }
  const std::string hash = rhr::core::hash_password("moonwalk");  // interactive cost
  const std::string users = std::string(dir) + "/users.yaml";
  std::ofstream(users) << "profiles: { operator: operator, observer: observer }\nusers:\n"
                          "  demo: { hash: '"
                       << hash << "', profiles: [operator, observer] }\n";
  rhr::core::SearchPath path;
  path.add(RHR_PLUGIN_DIR, "bench");
  rhr::core::PluginLoader loader(rhr::core::PluginCatalog::discover(path));

  // The floor: one Argon2id check of the same hash in this process, measured between the
  // logins below.
  std::vector<double> verify;
  auto check_floor = [&] {
    verify.push_back(
        rhr::bench::median_seconds([&] { (void)rhr::core::verify_password(hash, "wrong"); }, 1) *
        1e3);
  };
  double verify_ms = 0;
  {
    // The work alone: a check against the decoy beside a check against demo's hash.
    rhr::core::UserDirectory d;
    d.users["demo"] = {"demo", hash, {"operator"}};
    const std::string decoy = rhr::core::decoy_hash(d);
    std::vector<double> user_check, decoy_check;
    for (int i = 0; i < 10; ++i) {
      user_check.push_back(
          rhr::bench::median_seconds([&] { (void)rhr::core::verify_password(hash, "wrong"); }, 1) *
          1e3);
      decoy_check.push_back(
          rhr::bench::median_seconds([&] { (void)rhr::core::verify_password(decoy, "wrong"); }, 1) *
          1e3);
    }
    rhr::bench::emit("login", "decoy_check_ms", median(decoy_check), "ms", "user_hash_check_ms",
                     median(user_check));
  }
  {
    Robot robot(loader, dir, "");  // the default limits
    // Failed logins, each from an address of its own (so none is held back by backoff),
    // known user, unknown user and the floor interleaved so that a noisy neighbour hits
    // all three alike.
    constexpr int kAttempts = 16;
    std::vector<double> known, unknown;
    for (int i = 0; i < kAttempts; ++i) {
      const std::string refused = "KO COMMAND 1 535 ";
      auto known_attempt = [&] {
        if (auto ms = timed_connect(robot.port(), "127.0.2." + std::to_string(1 + i),
                                    "CONNECT operator demo wrong", refused)) {
          known.push_back(*ms);
        }
      };
      auto unknown_attempt = [&] {
        if (auto ms =
                timed_connect(robot.port(), "127.0.3." + std::to_string(1 + i),
                              "CONNECT operator nobody" + std::to_string(i) + " wrong", refused)) {
          unknown.push_back(*ms);
        }
      };
      // Each order half of the time: whatever comes after the floor's check is not favoured.
      check_floor();
      if (i % 2 == 0) {
        known_attempt();
        unknown_attempt();
      } else {
        unknown_attempt();
        known_attempt();
      }
    }
    verify_ms = median(verify);
    const double known_ms = median(known), unknown_ms = median(unknown);
    rhr::bench::emit("login", "failed_login_ms.known_user", known_ms, "ms", "argon2id-verify",
                     verify_ms);
    rhr::bench::emit("login", "failed_login_ms.unknown_user", unknown_ms, "ms",
                     "failed_login_ms.known_user", known_ms);

    const double quiet_ms = median(operator_logins(robot.port(), 5));
    rhr::bench::emit("login", "operator_login_ms.quiet", quiet_ms, "ms", "argon2id-verify",
                     verify_ms);
    long guesses = 0;
    const std::vector<double> during = logins_during_flood(robot.port(), 5, guesses);
    rhr::bench::emit("login", "operator_login_ms.during_flood", median(during), "ms",
                     "operator_login_ms.quiet", during.size() == 5 ? quiet_ms : 0);
    std::fprintf(stderr, "rhr_bench_login: default limits: %ld flood lines answered\n", guesses);
  }
  {
    // Without backoff only the flood's share of the checker (logins_per_source) protects
    // the operator: the flood keeps two checks queued all the time.
    Robot robot(loader, dir, ", limits: { backoff_s: 0 }");
    const double quiet_ms = median(operator_logins(robot.port(), 5));
    long guesses = 0;
    const std::vector<double> during = logins_during_flood(robot.port(), 5, guesses);
    rhr::bench::emit("login", "operator_login_ms.during_flood_without_backoff", median(during),
                     "ms", "operator_login_ms.quiet", during.size() == 5 ? quiet_ms : 0);
    std::fprintf(stderr, "rhr_bench_login: backoff_s 0: %ld flood lines answered\n", guesses);
  }
  std::remove(users.c_str());
  ::rmdir(dir);
  return 0;
}
