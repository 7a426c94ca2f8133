#pragma once
// Private to core: the host of an operator role. It connects to the robot's RCP link
// through a delayed channel and passes lines between it and the role's console; with a
// `video:` link it also takes the robot's camera frames and hands the newest to the console.

#include <map>
#include <memory>
#include <optional>

#include "command_log.hpp"
#include "rhr/core/runtime/delayed_link.hpp"
#include "role_host.hpp"

namespace rhr::core {

class OperatorHost final : public RoleHost {
 public:
  OperatorHost(const RoleSpec& spec, HostServices services);
  ~OperatorHost() override;

  void start(const std::map<std::string, std::unique_ptr<Link>>& links) override;
  void close() noexcept override;
  void pump() override;
  void set_delay(const std::string& link, const DelaySpec& delay) override;
  /// True when the role has no console or its console is finished.
  bool finished() const override;
  void report(RunReport& out) const override;

 private:
  // One session tick: what arrived goes to the console, what it has to say goes out.
  void exchange(double t_s);
  // The video link's tick: the console's request out, the newest frame of each camera in.
  void exchange_video(double t_s);
  // Connects `link` through a delay stage; throws RuntimeError naming the link and why.
  std::unique_ptr<DelayedChannel> connect(const Link& link) const;
  // Lets the run's message log see the command link's lines (HostServices::messages).
  void observe_rcp();
  // A closed command link is connected again for a console that reconnects().
  bool reconnect(double t_s);
  void apply_delay_request();
  void tell_console(const std::string& detail);

  const Link* rcp_link_ = nullptr;
  const Link* video_link_ = nullptr;
  std::unique_ptr<DelayedChannel> channel_;
  std::unique_ptr<DelayedChannel> video_;
  bool peer_closed_ = false;
  bool video_closed_ = false;
  bool console_1_1_ = false;  // the console has the 1.1 calls (frames, link state, delay)
  std::optional<sdk::VideoSettings> video_asked_;  // what the robot was last asked for
  bool video_asked_once_ = false;
  double last_reconnect_s_ = -1e300;
  std::string video_error_;
  std::optional<CommandLog> log_;  // when the run is recorded
};

}  // namespace rhr::core
