#pragma once
// Private to core: a robot role's video link (docs/rcp.md, "Video"). It serves the link
// beside RCP, takes each operator's request (rate, encoding, quality) and sends the newest
// capture of the role's perception loop to each at its rate, lossy by design: a frame the
// link cannot take now is dropped, never queued behind the ones in flight.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "rhr/core/runtime/delayed_link.hpp"
#include "robot_vision.hpp"
#include "role_host.hpp"

namespace rhr::core {

class VideoServer {
 public:
  /// Listens on `link` (throws RuntimeError naming it when it cannot). `vision` and the
  /// services must outlive the server.
  VideoServer(const std::string& role, Link& link, RobotVision& vision,
              const HostServices& services, spdlog::logger& log);
  ~VideoServer();

  /// Accepts operators, reads their requests, sends what is due; at graph time `t_s`.
  void tick(double t_s);
  void pump();
  void set_delay(const DelaySpec& delay);
  void close() noexcept;
  const std::string& link_name() const { return link_name_; }
  std::string address() const;
  /// Frames sent and dropped (the link could not take them) since the start.
  std::uint64_t frames_sent() const { return sent_; }
  std::uint64_t frames_dropped() const { return dropped_; }

 private:
  struct Session {
    std::unique_ptr<DelayedChannel> channel;
    std::optional<sdk::VideoSettings> settings;
    std::uint64_t last_sequence = 0;
    double last_sent_s = -1e300;
  };
  void read_requests(Session& s);
  void send_due(Session& s, double t_s);

  std::string link_name_;
  const LinkSpec* spec_;
  sdk::Version link_version_;
  RobotVision& vision_;
  const HostServices& services_;
  spdlog::logger& log_;
  std::unique_ptr<sdk::Listener> listener_;
  std::vector<Session> sessions_;
  std::uint64_t sent_ = 0, dropped_ = 0;
  std::string last_error_;
};

}  // namespace rhr::core
