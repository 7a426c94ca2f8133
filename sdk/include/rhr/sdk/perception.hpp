#pragma once
/// @file
/// Perception: camera frames -> detected objects with 3-D positions.

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"
#include "rhr/sdk/plant.hpp"

namespace rhr::sdk {

/// A rectified stereo pair taken at one instant.
struct StereoFrame {
  double time_s = 0;
  cv::Mat left, right;  ///< CV_8UC3, BGR, same size
  CameraInfo left_info, right_info;
  double baseline_m = 0;  ///< distance between the optical centres, > 0
};

/// An object seen in a frame.
struct Detection {
  std::string label;                                   ///< what it looks like ("red", "antenna")
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< in the left camera's frame, m
  cv::Rect box_left, box_right;                        ///< px
  double confidence = 0;                               ///< [0, 1]
};

/// Contract (checked by the perception contract suite): an empty or mismatched frame
/// throws std::invalid_argument; a uniform image gives no detection; results are
/// deterministic for the same frame.
class Perception : public Component {
 public:
  static constexpr Kind kind = Kind::Perception;
  static constexpr Version interface_version{1, 0};
  static constexpr const char* interface_name = "rhr.perception";
  ~Perception() override;

  virtual std::vector<Detection> detect(const StereoFrame& frame) = 0;
};

}  // namespace rhr::sdk
