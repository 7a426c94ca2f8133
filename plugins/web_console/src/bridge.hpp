#pragma once
// What the console does between its pages and the robot, apart from the sockets: it takes
// each page's messages, keeps the RCP session's state (logged in, control) from the lines
// it sends and the replies that come back, and decides what reaches the robot. Every call
// takes the bridge's lock: the server's thread calls the page side, the host's thread the
// robot side (console.hpp's threading rule).

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "rhr/sdk/console.hpp"
#include "web_server.hpp"

namespace rhr::plugins::web {

/// Where the bridge's messages for pages go (the server, in the plugin).
class PageSink {
 public:
  virtual ~PageSink() = default;
  virtual void send_text(ClientId id, std::string json) = 0;
  virtual void send_frame(ClientId id, const std::string& camera,
                          std::shared_ptr<const std::string> data) = 0;
};

struct KeepOut {
  double x = 0, y = 0, radius_m = 0;
};

struct BridgeOptions {
  sdk::VideoSettings video;       ///< what a page gets until it asks for another
  std::vector<KeepOut> keep_out;  ///< drawn on the map
  int drive_steps = 20;           ///< steps a held drive button asks for
  double step_length_m = 0.04;    ///< the ghost's guess of one step
  std::size_t max_waiting_lines = 256;
};

class Bridge {
 public:
  Bridge(BridgeOptions options, PageSink& sink, spdlog::logger& log);

  // ---- the pages (server thread) ----
  void page_opened(ClientId id);
  void page_message(ClientId id, const std::string& text);
  void page_binary(ClientId id);
  void page_closed(ClientId id);

  // ---- the robot (host thread) ----
  void receive(const std::string& line, double t_s);
  std::vector<std::string> outgoing(double t_s);
  void receive_frame(const sdk::VideoFrame& frame);
  std::optional<sdk::VideoSettings> video_settings() const;
  void link_changed(const sdk::LinkState& state);
  std::optional<double> take_delay_request();

  /// The line as the log shows it: a CONNECT's password replaced by asterisks.
  static std::string masked(const std::string& line);

 private:
  enum class Sent { Other, Connect, ControlBegin, ControlEnd, Disconnect };
  void note(ClientId id, const std::string& level, const std::string& text);  // lock held
  void send_state(ClientId id);                                               // lock held
  void rcp_from_page(ClientId id, const std::string& line);                   // lock held
  void video_from_page(ClientId id, const std::string& args);                 // lock held
  void delay_from_page(ClientId id, const std::string& args);                 // lock held
  void log_line(const char* dir, const std::string& line, double t_s, long long id);
  std::string hello() const;  // lock held

  BridgeOptions options_;
  PageSink& sink_;
  spdlog::logger& log_;
  mutable std::mutex mutex_;
  std::set<ClientId> pages_;
  ClientId owner_ = 0;  // the page that connected the RCP session
  std::deque<std::string> waiting_;
  std::map<long long, Sent> sent_;  // command id -> what it was, for the replies
  long long next_id_ = 1;
  bool link_open_ = false, video_open_ = false, has_video_ = false;
  bool logged_in_ = false, control_ = false;
  std::string user_;
  std::string rcp_address_, video_address_;
  double delay_s_ = 0;
  std::optional<double> delay_request_;
  sdk::VideoSettings video_;
  double graph_epoch_ms_ = 0;  // wall time (ms since 1970) at graph time 0
  double now_s_ = 0;
};

}  // namespace rhr::plugins::web
