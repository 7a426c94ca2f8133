#pragma once
// Private to core: the robot role's perception loop (robot_vision.hpp), compiled into the
// robot vision module, never into librhr_core.

#include <memory>
#include <optional>
#include <string>

#include "rhr/core/roles/world_model.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/stereo_capture.hpp"
#include "rhr/sdk/store.hpp"
#include "robot_vision.hpp"

namespace spdlog {
class logger;
}

namespace rhr::core {

class RobotPerception final : public RobotVision {
 public:
  /// How often the catalogue is read again from the store, s of graph time.
  static constexpr double kCatalogueRefreshS = 5.0;

  /// Every pointer but `locomotion` and `store` must be non-null; all must outlive this.
  RobotPerception(sdk::Plant& plant, sdk::Perception& perception, sdk::Locomotion* locomotion,
                  sdk::Store* store, spdlog::logger& log);

  bool ready() const override { return pair_.has_value(); }
  void tick(double t_s) override;
  const WorldModel& world() const override { return world_; }
  std::vector<sdk::VideoFrame> encode_latest(const sdk::VideoSettings& settings,
                                             std::uint64_t after_sequence) override;

 private:
  void refresh_catalogue(double t_s);
  void set_base_offset();

  sdk::Plant& plant_;
  sdk::Perception& perception_;
  sdk::Locomotion* locomotion_;
  sdk::Store* store_;
  spdlog::logger& log_;
  std::optional<sdk::RobotModel> model_;
  std::optional<sdk::StereoPair> pair_;
  WorldModel world_;
  double catalogue_read_s_ = -1;
  std::size_t catalogue_size_ = 0;
  std::string last_error_;
  // The newest capture, for the video link, and what was last encoded of it.
  std::optional<sdk::StereoFrame> latest_;
  std::vector<sdk::Detection> latest_detections_;
  double latest_capture_s_ = 0;  // graph time of the tick that captured it
  double latest_capture_unix_s_ = 0;
  std::uint64_t sequence_ = 0;
  std::uint64_t encoded_sequence_ = 0;
  sdk::VideoSettings encoded_settings_;
  std::vector<sdk::VideoFrame> encoded_;
};

}  // namespace rhr::core
