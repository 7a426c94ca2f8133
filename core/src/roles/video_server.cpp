#include "video_server.hpp"

#include <algorithm>
#include <cmath>

#include "video_link.hpp"

namespace rhr::core {

namespace {

constexpr int kAcceptsPerTick = 8;
constexpr int kRequestsPerTick = 16;  // per session: a flood of requests cannot starve others
constexpr std::size_t kMaxSessions = 16;

// Frames a session may have in the delay stage: what the delay itself holds at the
// session's rate, with room for two more captures. Beyond it a new frame is dropped.
std::size_t in_flight_bound(const DelaySpec& d, const sdk::VideoSettings& s) {
  const double held = std::ceil(s.rate_hz * (d.one_way_s + d.jitter_s));
  return static_cast<std::size_t>(2 * (held + 2));  // two cameras a capture
}

}  // namespace

VideoServer::VideoServer(const std::string& role, Link& link, RobotVision& vision,
                         const HostServices& services, spdlog::logger& log)
    : link_name_(link.spec->name),
      spec_(link.spec),
      link_version_(link.version),
      vision_(vision),
      services_(services),
      log_(log) {
  try {
    listener_ = link.api->listen(link.spec->address);
  } catch (const std::exception& e) {
    throw RuntimeError("roles." + role + ": cannot serve video on link '" + link.spec->name +
                       "' at '" + link.spec->address + "': " + e.what());
  }
  log_.info("serving video on link '{}' at {}", link_name_, listener_->address());
}

VideoServer::~VideoServer() { close(); }

std::string VideoServer::address() const { return listener_ ? listener_->address() : ""; }

void VideoServer::tick(double t_s) {
  for (int n = 0; n < kAcceptsPerTick && listener_; ++n) {
    std::unique_ptr<sdk::Channel> ch = listener_->accept(kNoWait);
    if (!ch) break;
    if (sessions_.size() >= kMaxSessions) {
      log_.warn("video: refused {}: {} operators are watching already", ch->peer(), kMaxSessions);
      ch->send("VIDEO ERROR the robot serves video to at most 16 operators at once");
      ch->close();
      continue;
    }
    Session s;
    const Clock* clock = services_.clock;
    s.channel = std::make_unique<DelayedChannel>(
        std::move(ch), services_.delay_of(link_name_), [clock] { return clock->now(); },
        services_.graph->seed ^ 0x71de0 ^ sessions_.size(), link_version_);
    log_.info("video: operator connected from {}", s.channel->peer());
    sessions_.push_back(std::move(s));
  }
  for (auto& s : sessions_) {
    read_requests(s);
    if (s.channel->is_open()) send_due(s, t_s);
    s.channel->pump();
  }
  sessions_.erase(std::remove_if(sessions_.begin(), sessions_.end(),
                                 [](const Session& s) {
                                   return !s.channel->is_open() && s.channel->in_flight() == 0;
                                 }),
                  sessions_.end());
}

void VideoServer::read_requests(Session& s) {
  for (int n = 0; n < kRequestsPerTick; ++n) {
    sdk::Received r = s.channel->receive(kNoWait);
    if (r.status == sdk::Received::Closed) {
      log_.info("video: operator at {} left", s.channel->peer());
      s.channel->close();
      return;
    }
    if (r.status != sdk::Received::Message) return;
    try {
      s.settings = video::parse_request(r.message);
      s.last_sequence = 0;  // the newest capture goes out at once in the new encoding
      if (s.settings) {
        log_.info("video: {} asks for {} Hz {} (quality {})", s.channel->peer(),
                  s.settings->rate_hz, s.settings->encoding, s.settings->quality);
      } else {
        log_.info("video: {} turned video off", s.channel->peer());
      }
    } catch (const std::invalid_argument& e) {
      log_.warn("video: bad request from {}: {}", s.channel->peer(), e.what());
      s.channel->send("VIDEO ERROR " + std::string(e.what()));
    }
  }
}

void VideoServer::send_due(Session& s, double t_s) {
  if (!s.settings) return;
  // A small allowance so that a 10 Hz request is met by a 10 Hz capture loop.
  if (t_s - s.last_sent_s < 0.9 / s.settings->rate_hz) return;
  std::vector<sdk::VideoFrame> frames;
  try {
    frames = vision_.encode_latest(*s.settings, s.last_sequence);
    last_error_.clear();
  } catch (const std::exception& e) {
    if (e.what() != last_error_) log_.warn("video: {}", e.what());
    last_error_ = e.what();
    return;
  }
  if (frames.empty()) return;
  s.last_sequence = frames.front().sequence;
  s.last_sent_s = t_s;
  if (s.channel->in_flight() + frames.size() > in_flight_bound(s.channel->delay(), *s.settings)) {
    dropped_ += frames.size();
    return;
  }
  std::vector<std::string> messages;
  for (const auto& f : frames) messages.push_back(video::format_frame(f));
  const sdk::BatchSent r = s.channel->send_batch(messages);
  sent_ += r.sent;
  dropped_ += messages.size() - r.sent;
}

void VideoServer::pump() {
  for (auto& s : sessions_) s.channel->pump();
}

void VideoServer::set_delay(const DelaySpec& delay) {
  for (auto& s : sessions_) s.channel->set_delay(delay);
}

void VideoServer::close() noexcept {
  try {
    for (auto& s : sessions_) s.channel->close();
    sessions_.clear();
    if (listener_) listener_->close();
    listener_.reset();
  } catch (const std::exception& e) {
    log_.warn("video: closing: {}", e.what());
  }
}

}  // namespace rhr::core
