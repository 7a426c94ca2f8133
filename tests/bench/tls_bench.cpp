// TLS figures of the tcp transport, each beside plain tcp in the same run (same plugin, same
// loopback, same framing, blocks of the two interleaved so a noisy machine hits both): the
// round trip of a small message (p50, p99), the throughput of 1 MiB messages one way, and
// the time to connect (TCP + handshake). Certificates: a throwaway PKI made with the
// OpenSSL API in a temporary directory (plugins/tcp/tests/tls_test_pki.hpp).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include "bench_report.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/transport.hpp"
#include "tls_test_pki.hpp"

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using rhr::sdk::Channel;
using rhr::sdk::Received;
using rhr::sdk::SendStatus;
using rhr::sdk::Transport;

namespace {

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

double us_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

// One link of a transport: the listener, and both ends of one connection.
struct Link {
  std::unique_ptr<rhr::sdk::Listener> listener;
  std::unique_ptr<Channel> client, server;
};

Link open_link(Transport& t) {
  Link l;
  l.listener = t.listen("127.0.0.1:0");
  const std::string a = l.listener->address();
  auto pending = std::async(std::launch::async, [&t, a] { return t.connect(a, 5000ms); });
  l.server = l.listener->accept(5000ms);
  l.client = pending.get();
  if (!l.server || !l.client) throw std::runtime_error("bench: no link on " + a);
  return l;
}

std::string take(Channel& ch) {
  for (;;) {
    Received r = ch.receive(5000ms);
    if (r.status == Received::Message) return r.message;
    if (r.status == Received::Closed) throw std::runtime_error("bench: link closed");
  }
}

void put(Channel& ch, const std::string& m) {
  for (;;) {
    const SendStatus s = ch.send(m);
    if (s == SendStatus::Sent) return;
    if (s == SendStatus::Closed) throw std::runtime_error("bench: link closed");
    std::this_thread::sleep_for(50us);
  }
}

// Round trips of `n` small messages echoed by the server's end, in µs each.
void round_trips(Link& l, int n, std::vector<double>* out) {
  const std::string m = "QUERY POSITION";  // an RCP request's size
  auto echo = std::async(std::launch::async, [&] {
    for (int i = 0; i < n; ++i) put(*l.server, take(*l.server));
  });
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    put(*l.client, m);
    take(*l.client);
    out->push_back(us_since(t0));
  }
  echo.get();
}

// MiB/s of `n` 1 MiB messages from client to server (until the server has the last one).
double throughput(Link& l, int n) {
  const std::string big(1 << 20, 'b');
  const auto t0 = Clock::now();
  auto sink = std::async(std::launch::async, [&] {
    for (int i = 0; i < n; ++i) take(*l.server);
  });
  for (int i = 0; i < n; ++i) put(*l.client, big);
  sink.get();
  return n / (us_since(t0) / 1e6);
}

// Connect (TCP, and the handshake with TLS) and accept, in ms.
double connect_ms(Transport& t, rhr::sdk::Listener& listener) {
  const std::string a = listener.address();
  const auto t0 = Clock::now();
  auto pending = std::async(std::launch::async, [&t, a] { return t.connect(a, 5000ms); });
  auto server = listener.accept(5000ms);
  auto client = pending.get();
  const double ms = us_since(t0) / 1000.0;
  if (!server || !client) throw std::runtime_error("bench: no connection on " + a);
  return ms;
}

}  // namespace

int main() {
  const auto dir =
      std::filesystem::temp_directory_path() / ("rhr-tls-bench-" + std::to_string(::getpid()));
  const auto pki = rhr::tcp_test::write_test_pki(dir.string());

  rhr::core::SearchPath path;
  path.add(RHR_PLUGIN_DIR, "bench");
  rhr::core::PluginLoader loader(rhr::core::PluginCatalog::discover(path));
  auto plain_handle = loader.create("tcp", rhr::sdk::Kind::Transport);
  rhr::sdk::Params plain_params;
  plain_params.apply_defaults(plain_handle.info().parameters);
  plain_handle->configure({}, plain_params);
  auto tls_handle = loader.create("tcp", rhr::sdk::Kind::Transport);
  rhr::sdk::Params tls_params;
  tls_params.set("tls", true);
  tls_params.set("tls_cert", pki.server_cert);
  tls_params.set("tls_key", pki.server_key);
  tls_params.set("tls_ca", pki.ca);
  tls_params.apply_defaults(tls_handle.info().parameters);
  tls_handle->configure({}, tls_params);
  Transport& plain = *plain_handle.as<Transport>();
  Transport& tls = *tls_handle.as<Transport>();

  Link p = open_link(plain);
  Link s = open_link(tls);
  {  // warm up both
    std::vector<double> scratch;
    round_trips(p, 500, &scratch);
    round_trips(s, 500, &scratch);
    throughput(p, 4);
    throughput(s, 4);
  }
  std::vector<double> plain_rtt, tls_rtt, plain_mibs, tls_mibs;
  for (int round = 0; round < 5; ++round) {
    round_trips(p, 2000, &plain_rtt);
    round_trips(s, 2000, &tls_rtt);
    plain_mibs.push_back(throughput(p, 32));
    tls_mibs.push_back(throughput(s, 32));
  }
  rhr::bench::emit("tls", "small_message_rtt_us_p50", percentile(tls_rtt, 0.5), "us", "tcp-plain",
                   percentile(plain_rtt, 0.5));
  rhr::bench::emit("tls", "small_message_rtt_us_p99", percentile(tls_rtt, 0.99), "us", "tcp-plain",
                   percentile(plain_rtt, 0.99));
  rhr::bench::emit("tls", "throughput_1mib_messages_mib_per_s", percentile(tls_mibs, 0.5), "MiB/s",
                   "tcp-plain", percentile(plain_mibs, 0.5));

  std::vector<double> plain_connect, tls_connect;
  for (int i = 0; i < 40; ++i) {
    plain_connect.push_back(connect_ms(plain, *p.listener));
    tls_connect.push_back(connect_ms(tls, *s.listener));
  }
  rhr::bench::emit("tls", "connect_ms_p50", percentile(tls_connect, 0.5), "ms", "tcp-plain",
                   percentile(plain_connect, 0.5));

  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  return 0;
}
