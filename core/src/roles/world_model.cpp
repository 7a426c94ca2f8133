#include "rhr/core/roles/world_model.hpp"

#include <cmath>

namespace rhr::core {

sdk::Pose2D WorldModel::base_pose(const sdk::Pose2D& odometry) const {
  const double c = std::cos(odometry.theta), s = std::sin(odometry.theta);
  sdk::Pose2D base = odometry;
  base.x += c * base_offset_.x() - s * base_offset_.y();
  base.y += s * base_offset_.x() + c * base_offset_.y();
  return base;
}

void WorldModel::update(const std::vector<sdk::Detection>& detections,
                        const sdk::Pose2D& odometry_pose) {
  const sdk::Pose2D odometry = base_pose(odometry_pose);
  const double c = std::cos(odometry.theta), s = std::sin(odometry.theta);
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  r(0, 0) = c;
  r(0, 1) = -s;
  r(1, 0) = s;
  r(1, 1) = c;
  for (const auto& d : detections) {
    if (d.object_id.empty()) continue;
    SeenObject o;
    o.id = d.object_id;
    o.colour = d.colour;
    o.position = r * d.position_base + Eigen::Vector3d(odometry.x, odometry.y, 0);
    o.covariance = r * d.covariance * r.transpose();
    o.seen_s = d.time_s;
    o.confidence = d.confidence;
    objects_[o.id] = std::move(o);
  }
}

const SeenObject* WorldModel::find(const std::string& id) const {
  const auto it = objects_.find(id);
  return it == objects_.end() ? nullptr : &it->second;
}

Eigen::Vector3d WorldModel::to_base(const Eigen::Vector3d& odom, const sdk::Pose2D& odometry) {
  const double c = std::cos(odometry.theta), s = std::sin(odometry.theta);
  const double dx = odom.x() - odometry.x, dy = odom.y() - odometry.y;
  return {c * dx + s * dy, -s * dx + c * dy, odom.z()};
}

}  // namespace rhr::core
