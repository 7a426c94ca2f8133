#include "body_tracker.hpp"

#include <algorithm>
#include <cmath>

#include "rhr/sdk/types.hpp"

namespace rhr::core {

void BodyTracker::sample(const sdk::GroundTruth& truth) {
  const Eigen::Vector3d p = truth.base.translation();
  const Eigen::Matrix3d r = truth.base.rotation();
  RobotRecord& rec = record_;
  if (rec.samples == 0) {
    rec.standing_height_m = p.z();
    rec.min_base_height_m = p.z();
  } else {
    rec.distance_walked_m += std::hypot(p.x() - rec.x, p.y() - rec.y);
  }
  ++rec.samples;
  rec.x = p.x();
  rec.y = p.y();
  rec.z = p.z();
  // Z-Y-X (yaw, pitch, roll) angles of the base.
  const double deg = 180 / sdk::kPi;
  rec.yaw_deg = std::atan2(r(1, 0), r(0, 0)) * deg;
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0)) * deg;
  const double roll = std::atan2(r(2, 1), r(2, 2)) * deg;
  const double tilt = std::max(std::abs(pitch), std::abs(roll));
  rec.min_base_height_m = std::min(rec.min_base_height_m, p.z());
  rec.max_tilt_deg = std::max(rec.max_tilt_deg, tilt);
  const bool down = p.z() < kFallHeightFraction * rec.standing_height_m || tilt > kFallTiltDeg;
  if (down && !rec.fell) {
    rec.fell = true;
    rec.fell_at_s = truth.time_s;
  }
  add_path_point({truth.time_s, p.x(), p.y(), rec.yaw_deg});
  for (const auto& [id, pose] : truth.objects) {
    const Eigen::Vector3d o = pose.translation();
    const std::array<double, 3> at{o.x(), o.y(), o.z()};
    if (rec.samples == 1) rec.objects_start[id] = at;
    rec.objects_end[id] = at;
  }
}

// A point every path_step_s; the newest sample is kept aside and ends the path.
void BodyTracker::add_path_point(const PathPoint& at) {
  std::vector<PathPoint>& path = record_.path;
  latest_ = at;
  if (!path.empty() && at.t_s - path.back().t_s < record_.path_step_s - 1e-9) return;
  if (path.size() >= kMaxPathPoints) {
    // Keep every other point and double the step: a long run keeps its whole shape.
    std::size_t kept = 0;
    for (std::size_t i = 0; i < path.size(); i += 2) path[kept++] = path[i];
    path.resize(kept);
    record_.path_step_s *= 2;
    if (at.t_s - path.back().t_s < record_.path_step_s - 1e-9) return;
  }
  path.push_back(at);
}

RobotRecord BodyTracker::record() const {
  RobotRecord r = record_;
  if (!r.path.empty() && latest_.t_s > r.path.back().t_s) r.path.push_back(latest_);
  return r;
}

}  // namespace rhr::core
