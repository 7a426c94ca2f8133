#pragma once
/// @file
/// What a robot knows of the catalogued objects it has seen: each one's last position in
/// the odometry frame, when it was seen, how sure perception was and how uncertain the
/// position is. The robot role fills it from its perception (RobotHost); the command server
/// answers `QUERY SENSOR [objects]` and locates GOTO and GRAB OBJECT targets from it.

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/types.hpp"

namespace rhr::core {

/// One catalogued object as last seen.
struct SeenObject {
  std::string id;
  std::string colour;
  /// Odometry frame: x, y on the ground plane of the odometry, z the height in the base
  /// frame, m.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< of position, m²
  double seen_s = 0;                                     ///< the frame's capture time
  double confidence = 0;                                 ///< [0, 1]
};

class WorldModel {
 public:
  /// Records the catalogued objects among `detections` (those with an object id) as seen
  /// at their capture time by a robot whose locomotion reports `odometry` (the base is at
  /// base_pose(odometry)); an object seen again replaces what was known of it.
  void update(const std::vector<sdk::Detection>& detections, const sdk::Pose2D& odometry);

  /// Every object seen, by id.
  const std::map<std::string, SeenObject>& objects() const { return objects_; }
  /// One object, or nullptr when it was never seen.
  const SeenObject* find(const std::string& id) const;
  /// The frames perception has looked at.
  std::size_t frames() const { return frames_; }
  void count_frame() { ++frames_; }

  /// A position in the odometry frame, as seen from a base at `odometry` (base frame).
  static Eigen::Vector3d to_base(const Eigen::Vector3d& odom, const sdk::Pose2D& odometry);

  /// Where the base's origin is in the frame of the odometry pose (locomotion's odometry
  /// is the middle of the feet, which on the HOAP-3 stands 2 cm behind the base), m. Set by
  /// the robot's perception from its model; zero until then.
  void set_base_offset(const Eigen::Vector2d& base_in_odometry) { base_offset_ = base_in_odometry; }
  const Eigen::Vector2d& base_offset() const { return base_offset_; }
  /// The base's pose in the odometry frame when locomotion reports `odometry`.
  sdk::Pose2D base_pose(const sdk::Pose2D& odometry) const;
  /// A position in the odometry frame in the base frame of a robot whose locomotion
  /// reports `odometry` (to_base with the base offset).
  Eigen::Vector3d in_base(const Eigen::Vector3d& odom, const sdk::Pose2D& odometry) const {
    return to_base(odom, base_pose(odometry));
  }

 private:
  std::map<std::string, SeenObject> objects_;
  std::size_t frames_ = 0;
  Eigen::Vector2d base_offset_ = Eigen::Vector2d::Zero();
};

}  // namespace rhr::core
