#pragma once
// Private to core: the robot role's perception loop. At its own rate of graph time it
// renders the plant's head cameras into a StereoFrame (the robot's own kinematics, never
// ground truth), runs the role's perception on it with the store's objects as catalogue,
// and keeps the world model.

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

namespace spdlog {
class logger;
}

namespace rhr::core {

class RobotPerception {
 public:
  /// How often the catalogue is read again from the store, s of graph time.
  static constexpr double kCatalogueRefreshS = 5.0;

  /// Every pointer but `locomotion` and `store` must be non-null; all must outlive this.
  RobotPerception(sdk::Plant& plant, sdk::Perception& perception, sdk::Locomotion* locomotion,
                  sdk::Store* store, spdlog::logger& log);

  /// False when the plant has no stereo pair the model knows (then tick does nothing).
  bool ready() const { return pair_.has_value(); }
  /// One perception cycle at graph time `t_s`. A frame perception refuses is logged and
  /// skipped: it never stops the robot.
  void tick(double t_s);

  const WorldModel& world() const { return world_; }

 private:
  void refresh_catalogue(double t_s);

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
};

}  // namespace rhr::core
