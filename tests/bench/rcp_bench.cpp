// RCP figures: parse + format time per command against a std::istringstream tokenizer;
// the round trip of QUERY POSITION against a blocking TCP echo of one RCP line on the same
// loopback in the same run (the floor of peers/tcp_echo_limit.cpp);
// pipelined commands per second; memory per tcp connection.
//
// The round trips and the pipelined figure go the way a user's do: an operator's tcp
// channel (line framing, as config/examples/teleop.yaml serves) to a robot role run by the
// runtime (`rhr run GRAPH --role robot`, wall clock, kinematic plant), whose command
// server answers — not a stand-in server.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_report.hpp"
#include "rhr/core/graph/graph.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/runtime/runtime.hpp"
#include "rhr/sdk/rcp.hpp"
#include "rhr/sdk/transport.hpp"

namespace rcp = rhr::sdk::rcp;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

// The peer of the codec: split on blanks, join with one space (what a minimal server did
// before the codec: no checks, no types).
std::string tokenize_peer(const std::string& line) {
  std::istringstream is(line);
  std::string out, w;
  while (is >> w) {
    if (!out.empty()) out += ' ';
    out += w;
  }
  return out;
}

void codec_figures() {
  const std::vector<std::string> lines = {
      "CONNECT operator",
      "CONTROL BEGIN",
      "MOVE WALKING FORWARD 3 STEPS",
      "MOVE HEAD LEFT 30 DEGREES",
      "STOP",
      "DIRECT locomotion gait slow",
      "QUERY PARAM walk.step_length",
      "SET walk.step_length 0.04",
      "QUERY SENSOR [contacts, grips, imu]",
      "QUERY POSITION",
      "POSITION 1.250 -0.500 0.90",
      "GOTO OBJECT(cup)",
      "GOTO 2 -1.5",
      "GRAB OBJECT(cup)",
      "USE OBJECT(door_handle)",
      "DROP OBJECT(cup)",
      "SELECT STRATEGY FOR 7 [pour_left, pour_right]",
      "USE STRATEGY FOR 7 pour_left",
      "OK COMMAND 3 COMPLETED",
      "KO COMMAND 4 502 GRAB is not available in this graph",
      "NOTIFY SKILL REQUIRED FOR 12 OBJECT(door_handle)",
  };
  constexpr int kIterations = 20000;
  std::size_t sink = 0;
  for (const auto& line : lines) {
    const double ours = rhr::bench::median_seconds(
        [&] {
          for (int i = 0; i < kIterations; ++i) {
            const rcp::ParseResult r = rcp::parse(line);
            sink += rcp::format(r.value()).size();
          }
        },
        5);
    const double peer = rhr::bench::median_seconds(
        [&] {
          for (int i = 0; i < kIterations; ++i) sink += tokenize_peer(line).size();
        },
        5);
    std::string name = line.substr(0, line.find(' '));
    if (name == "MOVE" || name == "QUERY" || name == "GOTO" || name == "USE") {
      const auto second = line.find(' ', name.size() + 1);
      name = line.substr(0, second);
      for (char& c : name) c = c == ' ' ? '_' : c;
    }
    rhr::bench::emit("rcp", "parse_format_ns." + name, ours / kIterations * 1e9, "ns",
                     "istringstream-tokenize", peer / kIterations * 1e9);
  }
  if (sink == 42) std::printf("\n");  // keeps the loops
}

// ---- the echo floor: blocking sockets, TCP_NODELAY, one RCP-sized line ----------------

std::vector<double> echo_rtts(int rounds) {
  const int one = 1;
  const int srv = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(srv, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::listen(srv, 1);
  socklen_t len = sizeof a;
  ::getsockname(srv, reinterpret_cast<sockaddr*>(&a), &len);
  std::thread echo([srv, one] {
    const int c = ::accept(srv, nullptr, nullptr);
    ::setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    char b[256];
    for (;;) {
      const ssize_t n = ::read(c, b, sizeof b);
      if (n <= 0) break;
      if (::write(c, b, static_cast<std::size_t>(n)) != n) break;
    }
    ::close(c);
  });
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  ::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::setsockopt(s, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  const char* m = "MOVE WALKING FORWARD 3 STEPS\n";
  const std::size_t ml = std::strlen(m);
  char b[256];
  std::vector<double> ts;
  ts.reserve(static_cast<std::size_t>(rounds));
  for (int i = 0; i < rounds; ++i) {
    const auto t0 = Clock::now();
    if (::write(s, m, ml) != static_cast<ssize_t>(ml)) break;
    std::size_t got = 0;
    while (got < ml) {
      const ssize_t n = ::read(s, b + got, sizeof b - got);
      if (n <= 0) break;
      got += static_cast<std::size_t>(n);
    }
    ts.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  ::close(s);
  echo.join();
  ::close(srv);
  return ts;
}

// ---- RCP over the tcp transport to the runtime's robot ---------------------------------

// The robot of config/examples/teleop.yaml without users: `rhr run GRAPH --role robot`.
constexpr const char* kRobotGraph = R"(rhr: 1
name: rcp_bench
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
    serves: { rcp: earth_robot }
)";

// Reads lines until the OK of a QUERY POSITION; false on a broken link.
bool await_completed(rhr::sdk::Channel& ch) {
  for (;;) {
    rhr::sdk::Received r = ch.receive(5000ms);
    if (r.status != rhr::sdk::Received::Message) return false;
    const rcp::ParseResult p = rcp::parse(r.message);
    if (p && std::holds_alternative<rcp::Ok>(p.value())) return true;
  }
}

long rss_kib() {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return 0;
}

// Runs the peer program peers/tcp_echo_limit.cpp (built with the benchmarks) and
// returns its rtt_us_p50, or 0.
double peer_program_p50(const std::string& program) {
  FILE* p = ::popen(program.c_str(), "r");
  if (!p) return 0;
  char buf[512] = {};
  const std::size_t n = std::fread(buf, 1, sizeof buf - 1, p);
  ::pclose(p);
  const std::string out(buf, n);
  const auto at = out.find("\"rtt_us_p50\":");
  return at == std::string::npos ? 0 : std::atof(out.c_str() + at + 13);
}

void tcp_figures(const rhr::core::PluginLoader& loader, rhr::sdk::Transport& tcp,
                 rhr::sdk::Transport& line_tcp, const std::string& echo_peer) {
  // The robot: a runtime serving the graph's robot role in a thread of its own.
  char dir_template[] = "/tmp/rhr_bench_rcp_XXXXXX";
  const char* dir = ::mkdtemp(dir_template);
  if (!dir) {
    std::fprintf(stderr, "rhr_bench_rcp: mkdtemp failed\n");
    return;
  }
  const std::string graph_file = std::string(dir) + "/robot.yaml";
  std::ofstream(graph_file) << kRobotGraph;
  rhr::core::Graph graph = rhr::core::parse_graph(graph_file);
  rhr::core::check_components(graph, loader);
  std::atomic<bool> stop{false};
  rhr::core::RunOptions run;
  run.role = "robot";
  run.stop = &stop;
  rhr::core::Runtime runtime(graph, loader, run);
  runtime.start();
  std::thread robot([&] { runtime.run(); });

  auto client = line_tcp.connect(runtime.served_address("robot"), 2000ms);
  client->send("CONNECT operator");
  if (!await_completed(*client)) {
    std::fprintf(stderr, "rhr_bench_rcp: the robot did not answer CONNECT\n");
    stop = true;
    robot.join();
    return;
  }

  const std::string query = rcp::format(rcp::QueryPosition{});
  constexpr int kRounds = 20000;
  for (int i = 0; i < 1000; ++i) {  // warm up
    client->send(query);
    await_completed(*client);
  }
  // Interleave the two in blocks so that a noisy neighbour hits both alike.
  std::vector<double> ours, echo;
  for (int block = 0; block < 5; ++block) {
    for (int i = 0; i < kRounds / 5; ++i) {
      const auto t0 = Clock::now();
      client->send(query);
      if (!await_completed(*client)) break;
      ours.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
    const auto e = echo_rtts(kRounds / 5);
    echo.insert(echo.end(), e.begin(), e.end());
  }
  // One line out, one line back: without control the robot refuses a MOVE with one KO.
  const std::string move = "MOVE WALKING FORWARD 3 STEPS";
  std::vector<double> single;
  for (int i = 0; i < kRounds / 2; ++i) {
    const auto t0 = Clock::now();
    client->send(move);
    if (client->receive(5000ms).status != rhr::sdk::Received::Message) break;
    single.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  const double p50 = percentile(ours, 0.5), p99 = percentile(ours, 0.99);
  const double e50 = percentile(echo, 0.5), e99 = percentile(echo, 0.99);
  rhr::bench::emit("rcp", "tcp_query_position_rtt_us_p50", p50, "us", "c-tcp-echo", e50);
  rhr::bench::emit("rcp", "tcp_query_position_rtt_us_p99", p99, "us", "c-tcp-echo", e99);
  rhr::bench::emit("rcp", "tcp_one_line_rtt_us_p50", percentile(single, 0.5), "us", "c-tcp-echo",
                   e50);
  if (!echo_peer.empty()) {
    const double shared = peer_program_p50(echo_peer);
    if (shared > 0) {
      rhr::bench::emit("rcp", "tcp_query_position_rtt_us_p50", p50, "us", "tcp_echo_limit.cpp",
                       shared);
    }
  }

  // Pipelined: the operator sends commands back to back while a reader counts the OKs.
  constexpr int kPipelined = 200000;
  std::atomic<int> completed{0};
  const auto t0 = Clock::now();
  std::thread reader([&] {
    while (completed < kPipelined && await_completed(*client)) ++completed;
  });
  for (int i = 0; i < kPipelined; ++i) {
    while (client->send(query) == rhr::sdk::SendStatus::Full) std::this_thread::sleep_for(20us);
  }
  reader.join();
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  rhr::bench::emit("rcp", "tcp_pipelined_commands_per_s", completed / s, "1/s", "target-100000",
                   100000);
  client->close();
  stop = true;
  robot.join();
  runtime.stop();
  std::remove(graph_file.c_str());
  ::rmdir(dir);

  auto listener = tcp.listen("tcp:127.0.0.1:0");

  // Memory per connection: 1,000 idle links, both ends in this process.
  const long before = rss_kib();
  std::vector<std::unique_ptr<rhr::sdk::Channel>> ends;
  for (int i = 0; i < 1000; ++i) {
    ends.push_back(tcp.connect(listener->address(), 2000ms));
    ends.push_back(listener->accept(2000ms));
    ends.back()->send(query);  // one message each way, so buffers exist
    ends[ends.size() - 2]->receive(1000ms);
  }
  const long after = rss_kib();
  rhr::bench::emit("rcp", "tcp_memory_per_link_kib", static_cast<double>(after - before) / 1000.0,
                   "KiB", "none", 0);
}

}  // namespace

int main(int argc, char** argv) {
  std::string echo_peer;  // --echo-peer PROGRAM: the shared peer, run beside ours
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--echo-peer") echo_peer = argv[++i];
  }
  codec_figures();
  rhr::core::SearchPath path;
  path.add(RHR_PLUGIN_DIR, "bench");
  rhr::core::PluginLoader loader(rhr::core::PluginCatalog::discover(path));
  auto handle = loader.create("tcp", rhr::sdk::Kind::Transport);
  rhr::sdk::Params params;
  params.apply_defaults(handle.info().parameters);
  handle->configure({}, params);
  // The operator's end of the robot's link: the link's parameters.
  auto line_handle = loader.create("tcp", rhr::sdk::Kind::Transport);
  rhr::sdk::Params line_params;
  line_params.set("framing", std::string("line"));
  line_params.set("max_message_bytes", std::int64_t{4096});
  line_params.apply_defaults(line_handle.info().parameters);
  line_handle->configure({}, line_params);
  tcp_figures(loader, *handle.as<rhr::sdk::Transport>(), *line_handle.as<rhr::sdk::Transport>(),
              echo_peer);
  return 0;
}
