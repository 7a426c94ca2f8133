// The operator's console in a browser (issue 15): an HTTP and WebSocket server in the
// operator role that serves the page shipped with this plugin, passes its commands to the
// robot under the RCP session's rules, and streams the robot's video and replies back.
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "assets.hpp"
#include "bridge.hpp"
#include "rhr/sdk/console.hpp"
#include "rhr/sdk/plugin.hpp"
#include "web_server.hpp"

namespace rhr::plugins {

namespace {

// "x y radius" in metres, one keep-out area of the map.
web::KeepOut keep_out_of(const std::string& text, std::size_t index) {
  std::istringstream in(text);
  web::KeepOut k;
  std::string extra;
  if (!(in >> k.x >> k.y >> k.radius_m) || (in >> extra) || !(k.radius_m > 0) ||
      !std::isfinite(k.x) || !std::isfinite(k.y) || !std::isfinite(k.radius_m)) {
    throw std::invalid_argument("keep_out[" + std::to_string(index) + "]: '" + text.substr(0, 60) +
                                "' is not 'X Y RADIUS' (metres, radius > 0)");
  }
  return k;
}

}  // namespace

class WebConsole : public sdk::Console, private web::ServerHandler, private web::PageSink {
 public:
  static std::vector<sdk::ParamSpec> parameters() {
    return {
        sdk::ParamSpec::text("address", "127.0.0.1")
            .describe("address to serve the page on (loopback unless told otherwise)"),
        sdk::ParamSpec::integer("port", 8080).range(0, 65535).describe("TCP port; 0: any free one"),
        sdk::ParamSpec::integer("max_connections", 64)
            .range(2, 4096)
            .describe("HTTP and WebSocket connections at once"),
        sdk::ParamSpec::integer("max_message_bytes", 65536)
            .range(1024, 16777216)
            .in("B")
            .describe("largest WebSocket message a page may send"),
        sdk::ParamSpec::texts("allowed_origins", {})
            .describe("origins allowed besides the console's own (http://HOST:PORT)"),
        sdk::ParamSpec::real("video_rate_hz", 10)
            .range(0.1, 30)
            .in("Hz")
            .describe("frames per second per camera until the page asks for another"),
        sdk::ParamSpec::choice("video_encoding", {"jpeg", "png"}, "jpeg")
            .describe("video encoding until the page asks for another"),
        sdk::ParamSpec::integer("video_quality", 75).range(1, 100).describe("JPEG quality"),
        sdk::ParamSpec::integer("drive_steps", 20)
            .range(1, 10000)
            .describe("steps a held Forward or Back asks for (released: STOP)"),
        sdk::ParamSpec::real("step_length_m", 0.04)
            .range(0.001, 1)
            .in("m")
            .describe("one step, for the map's predicted (ghost) pose"),
        sdk::ParamSpec::texts("keep_out", {})
            .describe("keep-out areas drawn on the map, each 'X Y RADIUS' in metres"),
        sdk::ParamSpec::text("port_file", "")
            .describe("file to write the bound port to at start (for scripts and tests)"),
        sdk::ParamSpec::real("rate_hz", 100)
            .range(1, 1000)
            .in("Hz")
            .describe("how often the host exchanges lines and frames with the console"),
    };
  }

  void configure(const sdk::ComponentContext& ctx, const sdk::Params& params) override {
    Console::configure(ctx, params);
    logger_ = ctx.logger ? ctx.logger : spdlog::default_logger();
    options_.address = params.get_string("address");
    options_.port = static_cast<int>(params.get_int("port"));
    options_.max_connections = static_cast<std::size_t>(params.get_int("max_connections"));
    options_.max_message_bytes = static_cast<std::size_t>(params.get_int("max_message_bytes"));
    options_.extra_origins = params.get_strings("allowed_origins");
    bridge_options_.video.rate_hz = params.get_double("video_rate_hz");
    bridge_options_.video.encoding = params.get_string("video_encoding");
    bridge_options_.video.quality = static_cast<int>(params.get_int("video_quality"));
    bridge_options_.drive_steps = static_cast<int>(params.get_int("drive_steps"));
    bridge_options_.step_length_m = params.get_double("step_length_m");
    const auto areas = params.get_strings("keep_out");
    bridge_options_.keep_out.clear();
    for (std::size_t i = 0; i < areas.size(); ++i) {
      bridge_options_.keep_out.push_back(keep_out_of(areas[i], i));
    }
    rate_hz_ = params.get_double("rate_hz");
    port_file_ = params.get_string("port_file");
    // The robot's side works before start() and after stop(): lines and frames simply
    // reach no page.
    bridge_ =
        std::make_unique<web::Bridge>(bridge_options_, static_cast<web::PageSink&>(*this), log());
  }

  void start() override {
    server_ = std::make_unique<web::WebServer>(options_, web::page_assets(),
                                               static_cast<web::ServerHandler&>(*this), logger());
    server_->start();
    log().info("the console is at http://{}:{}/",
               options_.address.find(':') != std::string::npos ? "[" + options_.address + "]"
                                                               : options_.address,
               server_->port());
    if (!port_file_.empty()) {
      std::ofstream out(port_file_ + ".tmp");
      out << server_->port() << "\n";
      out.close();
      if (!out || std::rename((port_file_ + ".tmp").c_str(), port_file_.c_str()) != 0) {
        throw std::runtime_error("port_file: cannot write '" + port_file_ + "'");
      }
    }
  }

  void stop() noexcept override {
    if (server_) server_->stop();
    server_.reset();
  }

  void receive(const std::string& line, double t_s) override { bridge_->receive(line, t_s); }
  std::vector<std::string> outgoing(double t_s) override { return bridge_->outgoing(t_s); }
  void receive_frame(const sdk::VideoFrame& frame) override { bridge_->receive_frame(frame); }
  std::optional<sdk::VideoSettings> video_settings() const override {
    return bridge_->video_settings();
  }
  void link_changed(const sdk::LinkState& state) override { bridge_->link_changed(state); }
  std::optional<double> take_delay_request() override { return bridge_->take_delay_request(); }
  bool reconnects() const override { return true; }
  double default_rate_hz() const override { return rate_hz_; }

 private:
  void on_open(web::ClientId id) override { bridge_->page_opened(id); }
  void on_text(web::ClientId id, const std::string& text) override {
    bridge_->page_message(id, text);
  }
  void on_close(web::ClientId id) override { bridge_->page_closed(id); }
  void on_binary(web::ClientId id) override { bridge_->page_binary(id); }
  void send_text(web::ClientId id, std::string json) override {
    if (server_) server_->send_text(id, std::move(json));
  }
  void send_frame(web::ClientId id, const std::string& camera,
                  std::shared_ptr<const std::string> data) override {
    if (server_) server_->send_frame(id, camera, std::move(data));
  }

  // The component's logger, shared with the server's thread (spdlog loggers are thread-safe).
  std::shared_ptr<spdlog::logger> logger() const { return logger_; }

  web::ServerOptions options_;
  web::BridgeOptions bridge_options_;
  double rate_hz_ = 100;
  std::string port_file_;
  std::shared_ptr<spdlog::logger> logger_ = spdlog::default_logger();
  std::unique_ptr<web::Bridge> bridge_;
  std::unique_ptr<web::WebServer> server_;
};

}  // namespace rhr::plugins

RHR_REGISTER_COMPONENT(rhr::plugins::WebConsole, web_console, RHR_PLUGIN_VERSION)
