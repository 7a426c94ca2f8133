#include "operator_host.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "video_link.hpp"

namespace rhr::core {

namespace {

constexpr int kLinesPerTick = 256;  // lines a console takes per tick
constexpr int kFramesPerTick = 64;  // video messages read per tick; only the newest is shown
constexpr double kReconnectEveryS = 1.0;
constexpr std::chrono::milliseconds kConnectTimeout{2000};

}  // namespace

OperatorHost::OperatorHost(const RoleSpec& spec, HostServices services)
    : RoleHost(spec, std::move(services)) {}

OperatorHost::~OperatorHost() = default;

std::unique_ptr<DelayedChannel> OperatorHost::connect(const Link& link) const {
  const HostServices& hs = services();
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
  return std::make_unique<DelayedChannel>(
      std::move(channel), hs.delay_of(link.spec->name), [clock] { return clock->now(); },
      hs.graph->seed ^ (&link == video_link_ ? 0x71de0 : 0x0e47), link.version);
}

void OperatorHost::observe_rcp() {
  const HostServices& hs = services();
  if (!hs.messages || !channel_) return;
  const std::string& link = rcp_link_->spec->name;
  std::string robot = link;
  for (const RoleSpec& r : hs.graph->roles) {
    if (r.serves_rcp == link) robot = r.name;
  }
  channel_->observe([log = hs.messages, link, from = name(), to = robot](
                        const std::string& line, double sent_s, double arrived_s) {
    log->add(link, from, to, line, sent_s, arrived_s);
  });
}

void OperatorHost::start(const std::map<std::string, std::unique_ptr<Link>>& links) {
  if (spec().connects_rcp.empty()) return;
  const HostServices& hs = services();
  rcp_link_ = links.at(spec().connects_rcp).get();
  if (!spec().connects_video.empty()) video_link_ = links.at(spec().connects_video).get();
  channel_ = connect(*rcp_link_);
  log().info("connected to link '{}'", rcp_link_->spec->name);
  observe_rcp();
  if (video_link_) {
    video_ = connect(*video_link_);
    log().info("connected to video link '{}'", video_link_->spec->name);
  }
  if (hs.record) log_.emplace(name());
  sdk::Console* console = slots().console;
  if (!console) return;
  const sdk::Version v = slot_version(sdk::Kind::Console);
  console_1_1_ = v.major == 1 && v.minor >= 1;
  if (console_1_1_) tell_console("connected");
  const double rate = std::min(console->default_rate_hz(), 1.0 / hs.graph->step_s);
  hs.executor->add(
      "roles." + name() + ".session",
      [this](const sdk::TickContext& tc) {
        exchange(tc.time_s);
        if (video_) exchange_video(tc.time_s);
      },
      rate > 0 ? rate : kHostRateHz);
}

void OperatorHost::tell_console(const std::string& detail) {
  if (!console_1_1_) return;
  sdk::LinkState s;
  s.rcp_open = channel_ && !peer_closed_;
  s.has_video = video_link_ != nullptr;
  s.video_open = video_ && !video_closed_;
  s.one_way_delay_s = channel_ ? channel_->delay().one_way_s : 0;
  if (rcp_link_) s.rcp_address = rcp_link_->spec->address;
  if (video_link_) s.video_address = video_link_->spec->address;
  s.detail = detail;
  slots().console->link_changed(s);
}

void OperatorHost::apply_delay_request() {
  const std::optional<double> asked = slots().console->take_delay_request();
  if (!asked) return;
  const double d = *asked;
  if (!std::isfinite(d) || d < 0 || d > 86400) {
    log().warn("console asked for a one-way delay of {} s: refused", d);
    tell_console("delay refused: a one-way delay is a finite number of seconds in [0, 86400]");
    return;
  }
  try {
    for (const Link* l : {rcp_link_, video_link_}) {
      if (!l) continue;
      DelaySpec spec = services().delay_of(l->spec->name);
      spec.one_way_s = d;
      services().set_link_delay(l->spec->name, spec);
    }
  } catch (const std::exception& e) {
    tell_console(std::string("delay refused: ") + e.what());
    return;
  }
  log().info("one-way delay set to {} s by the console", d);
  tell_console("delay set");
}

bool OperatorHost::reconnect(double t_s) {
  if (t_s - last_reconnect_s_ < kReconnectEveryS) return false;
  last_reconnect_s_ = t_s;
  try {
    channel_ = connect(*rcp_link_);
    observe_rcp();
    peer_closed_ = false;
    if (video_link_ && (video_closed_ || !video_)) {
      video_ = connect(*video_link_);
      video_closed_ = false;
      video_asked_once_ = false;
    }
  } catch (const std::exception& e) {
    log().warn("{}", e.what());
    tell_console(std::string("cannot reach the robot: ") + e.what());
    return false;
  }
  log().info("connected again to link '{}'", rcp_link_->spec->name);
  tell_console("connected");
  return true;
}

void OperatorHost::exchange(double t_s) {
  sdk::Console& console = *slots().console;
  if (console_1_1_) apply_delay_request();
  for (int n = 0; n < kLinesPerTick && !peer_closed_; ++n) {
    sdk::Received r = channel_->receive(kNoWait);
    if (r.status == sdk::Received::Closed) {
      log().info("robot closed the link");
      peer_closed_ = true;
      tell_console("the robot closed the link");
    }
    if (r.status != sdk::Received::Message) break;
    if (log_) log_->received(r.message, t_s);
    console.receive(r.message, t_s);
  }
  const std::vector<std::string> lines = console.outgoing(t_s);
  if (lines.empty()) {
    channel_->pump();
    return;
  }
  if (peer_closed_ && console_1_1_ && console.reconnects() && !reconnect(t_s)) {
    tell_console("not connected: " + std::to_string(lines.size()) + " line(s) not sent");
    return;
  }
  for (const auto& line : lines) {
    if (channel_->send(line) != sdk::SendStatus::Sent) {
      log().warn("could not send '{}': link closed or full", line);
      if (console_1_1_) tell_console("not sent (link closed or full): " + line.substr(0, 80));
    } else if (log_) {
      log_->sent(line, t_s);
    }
  }
  channel_->pump();
}

void OperatorHost::exchange_video(double t_s) {
  if (video_closed_) return;
  if (console_1_1_) {
    const std::optional<sdk::VideoSettings> want = slots().console->video_settings();
    if (!video_asked_once_ || want != video_asked_) {
      if (video_->send(video::format_request(want)) == sdk::SendStatus::Sent) {
        video_asked_ = want;
        video_asked_once_ = true;
      }
    }
  }
  std::map<std::string, sdk::VideoFrame> newest;
  for (int n = 0; n < kFramesPerTick; ++n) {
    sdk::Received r = video_->receive(kNoWait);
    if (r.status == sdk::Received::Closed) {
      log().info("robot closed the video link");
      video_closed_ = true;
      tell_console("the robot closed the video link");
      break;
    }
    if (r.status != sdk::Received::Message) break;
    std::string reason;
    if (video::is_error(r.message, reason)) {
      log().warn("video: the robot says: {}", reason);
      tell_console("video: " + reason);
      continue;
    }
    try {
      sdk::VideoFrame f = video::parse_frame(r.message);
      f.received_s = t_s;
      std::string camera = f.camera;
      newest[camera] = std::move(f);  // an older one of the same camera is dropped
      video_error_.clear();
    } catch (const std::invalid_argument& e) {
      if (e.what() != video_error_) log().warn("video: a frame was malformed: {}", e.what());
      video_error_ = e.what();
    }
  }
  if (console_1_1_) {
    for (const auto& [camera, frame] : newest) slots().console->receive_frame(frame);
  }
  if (video_) video_->pump();
}

bool OperatorHost::finished() const { return !slots().console || slots().console->finished(); }

void OperatorHost::pump() {
  if (channel_) channel_->pump();
  if (video_) video_->pump();
}

void OperatorHost::set_delay(const std::string& link, const DelaySpec& delay) {
  if (spec().connects_rcp == link && channel_) channel_->set_delay(delay);
  if (spec().connects_video == link && video_) video_->set_delay(delay);
}

void OperatorHost::close() noexcept {
  try {
    if (channel_) channel_->close();
    if (video_) video_->close();
  } catch (const std::exception& e) {
    log().warn("closing links: {}", e.what());
  }
}

void OperatorHost::report(RunReport& out) const {
  if (log_) out.commands.insert(out.commands.end(), log_->records().begin(), log_->records().end());
}

}  // namespace rhr::core
