#pragma once
/// @file
/// Consoles: the operator's interface to a remote robot (seed §3.3.1).

#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"

namespace rhr::sdk {

/// Contract (checked by the console contract suite): receive() accepts any line without
/// throwing (a console shows what it cannot parse); outgoing() returns non-empty lines
/// without CR or LF, each to be sent once; finished() never turns back to false.
class Console : public Component {
 public:
  static constexpr Kind kind = Kind::Console;
  static constexpr Version interface_version{1, 0};
  static constexpr const char* interface_name = "rhr.console";
  ~Console() override;

  /// A line from the robot (a reply or a notification), at time `t_s`.
  virtual void receive(const std::string& line, double t_s) = 0;
  /// Lines the operator sends now, in order.
  virtual std::vector<std::string> outgoing(double t_s) = 0;
  /// A camera frame from the robot, for display.
  virtual void show_frame(const std::string& camera, const cv::Mat& image) {
    (void)camera;
    (void)image;
  }
  /// True when the operator has nothing more to do (a scripted session is over).
  virtual bool finished() const { return false; }
  double default_rate_hz() const override { return 50; }
};

}  // namespace rhr::sdk
