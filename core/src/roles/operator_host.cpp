#include "operator_host.hpp"

#include <algorithm>
#include <chrono>

namespace rhr::core {

namespace {

constexpr int kLinesPerTick = 256;  // lines a console takes per tick
constexpr std::chrono::milliseconds kConnectTimeout{2000};

}  // namespace

OperatorHost::OperatorHost(const RoleSpec& spec, HostServices services)
    : RoleHost(spec, std::move(services)) {}

OperatorHost::~OperatorHost() = default;

void OperatorHost::start(const std::map<std::string, std::unique_ptr<Link>>& links) {
  if (spec().connects_rcp.empty()) return;
  const HostServices& hs = services();
  Link& link = *links.at(spec().connects_rcp);
  std::unique_ptr<sdk::Channel> channel;
  try {
    channel = link.api->connect(link.spec->address, kConnectTimeout);
  } catch (const std::exception& e) {
    throw RuntimeError("roles." + name() + ": cannot connect to link '" + link.spec->name +
                       "' at '" + link.spec->address + "': " + e.what() +
                       (hs.single_role ? " (with --role, the serving robot must run in another "
                                         "process and the link must use a socket transport)"
                                       : ""));
  }
  // Every link has a delay stage (zero by default) so it can be changed while running.
  const Clock* clock = hs.clock;
  channel_ = std::make_unique<DelayedChannel>(
      std::move(channel), hs.delay_of(link.spec->name), [clock] { return clock->now(); },
      hs.graph->seed ^ 0x0e47, link.version);
  log().info("connected to link '{}'", link.spec->name);
  if (hs.record) log_.emplace(name());
  if (hs.messages) {
    std::string robot = link.spec->name;
    for (const RoleSpec& r : hs.graph->roles) {
      if (r.serves_rcp == link.spec->name) robot = r.name;
    }
    channel_->observe([log = hs.messages, link = link.spec->name, from = name(), to = robot](
                          const std::string& line, double sent_s, double arrived_s) {
      log->add(link, from, to, line, sent_s, arrived_s);
    });
  }
  if (sdk::Console* console = slots().console) {
    const double rate = std::min(console->default_rate_hz(), 1.0 / hs.graph->step_s);
    hs.executor->add(
        "roles." + name() + ".session", [this](const sdk::TickContext& tc) { exchange(tc.time_s); },
        rate > 0 ? rate : kHostRateHz);
  }
}

void OperatorHost::exchange(double t_s) {
  sdk::Console& console = *slots().console;
  for (int n = 0; n < kLinesPerTick; ++n) {
    sdk::Received r = channel_->receive(kNoWait);
    if (r.status == sdk::Received::Closed) {
      if (!peer_closed_) log().info("robot closed the link");
      peer_closed_ = true;
    }
    if (r.status != sdk::Received::Message) break;
    if (log_) log_->received(r.message, t_s);
    console.receive(r.message, t_s);
  }
  for (const auto& line : console.outgoing(t_s)) {
    if (channel_->send(line) != sdk::SendStatus::Sent) {
      log().warn("could not send '{}': link closed or full", line);
    } else if (log_) {
      log_->sent(line, t_s);
    }
  }
  channel_->pump();
}

bool OperatorHost::finished() const { return !slots().console || slots().console->finished(); }

void OperatorHost::pump() {
  if (channel_) channel_->pump();
}

void OperatorHost::set_delay(const std::string& link, const DelaySpec& delay) {
  if (spec().connects_rcp == link && channel_) channel_->set_delay(delay);
}

void OperatorHost::close() noexcept {
  try {
    if (channel_) channel_->close();
  } catch (const std::exception& e) {
    log().warn("closing links: {}", e.what());
  }
}

void OperatorHost::report(RunReport& out) const {
  if (log_) out.commands.insert(out.commands.end(), log_->records().begin(), log_->records().end());
}

}  // namespace rhr::core
