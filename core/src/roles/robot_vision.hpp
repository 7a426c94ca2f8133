#pragma once
// Private to core: the robot role's perception loop, behind an interface. The loop handles
// images, so its code lives in a module (`<libdir>/rhr/librhr_robot_vision.so`, beside
// librhr_core) that a robot host loads only when its role has a perception component: a
// graph without one, and every `rhr` command, start without loading OpenCV.

#include <cstdint>
#include <memory>
#include <vector>

#include "rhr/core/roles/world_model.hpp"
#include "rhr/sdk/console.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/store.hpp"

namespace spdlog {
class logger;
}

namespace rhr::core {

/// At its own rate of graph time, renders the plant's head cameras into a StereoFrame (the
/// robot's own kinematics, never ground truth), runs the role's perception on it with the
/// store's objects as catalogue, and keeps the world model.
class RobotVision {
 public:
  virtual ~RobotVision() = default;
  /// False when the plant has no stereo pair the model knows (then tick does nothing).
  virtual bool ready() const = 0;
  /// One perception cycle at graph time `t_s`. A frame perception refuses is logged and
  /// skipped: it never stops the robot.
  virtual void tick(double t_s) = 0;
  virtual const WorldModel& world() const = 0;
  /// The newest capture after `after_sequence`, encoded as `settings` say: one frame per
  /// camera ("left", then "right"), each with that capture's detections boxed in its own
  /// image and stamped with the capture time; empty when nothing newer was captured.
  /// Throws std::runtime_error when the encoder fails.
  virtual std::vector<sdk::VideoFrame> encode_latest(const sdk::VideoSettings& settings,
                                                     std::uint64_t after_sequence) = 0;
};

/// Loads the module and makes the loop; every reference must outlive it, `locomotion` and
/// `store` may be null. Throws RuntimeError naming the module when it cannot be loaded.
std::unique_ptr<RobotVision> make_robot_vision(sdk::Plant& plant, sdk::Perception& perception,
                                               sdk::Locomotion* locomotion, sdk::Store* store,
                                               spdlog::logger& log);

/// The module's entry point, extern "C" under this name.
using MakeRobotVisionFn = RobotVision* (*)(sdk::Plant&, sdk::Perception&, sdk::Locomotion*,
                                           sdk::Store*, spdlog::logger&);
inline constexpr const char* kMakeRobotVisionSymbol = "rhr_make_robot_vision";

}  // namespace rhr::core
