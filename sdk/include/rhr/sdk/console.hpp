#pragma once
/// @file
/// Consoles: the operator's interface to a remote robot (seed §3.3.1).

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"

namespace rhr::sdk {

/// What the operator asks of the robot's video link (interface 1.1).
struct VideoSettings {
  /// Frames per second per camera; the robot sends at most this many, never more than its
  /// perception loop captures (10 Hz of graph time by default).
  double rate_hz = 5;
  /// "jpeg" or "png".
  std::string encoding = "jpeg";
  /// JPEG quality 1 … 100 (ignored for PNG).
  int quality = 75;
  bool operator==(const VideoSettings& o) const {
    return rate_hz == o.rate_hz && encoding == o.encoding && quality == o.quality;
  }
  bool operator!=(const VideoSettings& o) const { return !(*this == o); }
};

/// One object the robot's perception found in a frame, as seen in that camera's image.
struct FrameDetection {
  std::string object_id;                    ///< the catalogued object, or empty for an unknown blob
  std::string colour;                       ///< its colour class
  int x = 0, y = 0, width = 0, height = 0;  ///< its box in this image, px
  double distance_m = 0;                    ///< from the robot's base, horizontal
  double bearing_rad = 0;                   ///< 0 ahead, positive to the left
  double confidence = 0;                    ///< [0, 1]
};

/// One encoded image of a robot camera, as the video link delivers it (interface 1.1).
struct VideoFrame {
  std::string camera;    ///< "left" or "right"
  std::string encoding;  ///< "jpeg" or "png"
  std::string data;      ///< the encoded image (a whole JPEG or PNG file)
  int width = 0, height = 0;
  std::uint64_t sequence = 0;  ///< the robot's frame counter: both cameras of a capture share it
  double capture_s = 0;        ///< graph time the robot captured it
  double received_s = 0;       ///< graph time it reached the operator's host
  double encode_s = 0;         ///< wall time the robot took to encode it (for figures)
  /// The capture's wall-clock time (s since 1970, the robot's clock): latency across
  /// processes whose graph clocks started apart.
  double capture_unix_s = 0;
  std::vector<FrameDetection> detections;  ///< perception's result for this very capture
};

/// The operator's links as the host sees them (interface 1.1).
struct LinkState {
  bool rcp_open = false;       ///< the command link is connected
  bool video_open = false;     ///< the video link is connected (false when the role has none)
  bool has_video = false;      ///< the role's graph names a video link
  double one_way_delay_s = 0;  ///< the delay stage of the command link now
  std::string rcp_address;     ///< the command link's address, as the graph names it
  std::string video_address;   ///< the video link's, or empty
  /// Why the state changed, for people: "connected", "robot closed the link", the reason a
  /// delay request was refused, ...
  std::string detail;
};

/// Contract (checked by the console contract suite): receive() accepts any line without
/// throwing (a console shows what it cannot parse); outgoing() returns non-empty lines
/// without CR or LF, each to be sent once; finished() never turns back to false;
/// receive_frame() and link_changed() accept any value without throwing.
///
/// Threads: the host calls every method from one thread (the executor's), between
/// start() and stop(). A console may run threads of its own (a server for a browser):
/// those threads never call the host, touch only the console's own state under the
/// console's own lock, keep what they hand over bounded (drop old frames rather than queue
/// them), and have ended when stop() returns.
///
/// Interface 1.1 added receive_frame(), video_settings(), link_changed(),
/// take_delay_request() and reconnects(), with defaults. A host checks a console's
/// interface version (ComponentInfo::interface_version) before it calls them.
class Console : public Component {
 public:
  static constexpr Kind kind = Kind::Console;
  static constexpr Version interface_version{1, 1};  ///< 1.1: video frames, link state, delay
  static constexpr const char* interface_name = "rhr.console";
  ~Console() override;

  /// A line from the robot (a reply or a notification), at time `t_s`.
  virtual void receive(const std::string& line, double t_s) = 0;
  /// Lines the operator sends now, in order.
  virtual std::vector<std::string> outgoing(double t_s) = 0;
  /// A camera frame from the robot, for display (decoded; kept for 1.0 consoles).
  virtual void show_frame(const std::string& camera, const cv::Mat& image) {
    (void)camera;
    (void)image;
  }
  /// True when the operator has nothing more to do (a scripted session is over).
  virtual bool finished() const { return false; }
  double default_rate_hz() const override { return 50; }

  // ---- interface 1.1 ----
  /// The newest frame of a camera from the video link, encoded as the robot sent it. The
  /// host hands over only the newest of what arrived since the previous tick.
  virtual void receive_frame(const VideoFrame& frame) { (void)frame; }
  /// The video the operator wants now; nullopt: none. Read at every tick; a change is
  /// sent to the robot.
  virtual std::optional<VideoSettings> video_settings() const { return std::nullopt; }
  /// The links changed (connected, closed, delay set or refused).
  virtual void link_changed(const LinkState& state) { (void)state; }
  /// A one-way delay (s) the operator set for the links to the robot since the last call,
  /// taken once; the host validates it (finite, >= 0) and reports through link_changed().
  virtual std::optional<double> take_delay_request() { return std::nullopt; }
  /// True when the host should connect the command link again after it closed, as soon
  /// as the console has a line to send (a person who presses Connect once more).
  virtual bool reconnects() const { return false; }
};

}  // namespace rhr::sdk
