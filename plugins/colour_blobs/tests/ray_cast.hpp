#pragma once
// A small exact ray caster for the stereo tests: coloured spheres seen through pinhole
// cameras of any pose, so a pair can be made with any extrinsics (the plant's head has one).

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "rhr/sdk/perception.hpp"

namespace colour_blobs_test {

struct Sphere {
  Eigen::Vector3d centre;  ///< in the base frame
  double radius;
  cv::Vec3b bgr;
};

inline rhr::sdk::CameraInfo pinhole(const std::string& name, int width = 320, int height = 240,
                                    double fov_deg = 60) {
  rhr::sdk::CameraInfo c;
  c.name = c.frame = name;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * fov_deg * rhr::sdk::kPi / 180);
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

/// The image of `spheres` from a camera at `pose` (base frame; +x optical axis, −y image
/// right, −z image down), on a grey background; each sphere shaded by its normal's
/// height as the plant shades faces (0.45 … 1).
inline cv::Mat cast(const std::vector<Sphere>& spheres, const rhr::sdk::CameraInfo& cam,
                    const Eigen::Isometry3d& pose) {
  cv::Mat img(cam.height, cam.width, CV_8UC3, cv::Scalar(120, 120, 120));
  const Eigen::Vector3d o = pose.translation();
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d d_cam(1.0, -(u - cam.cx) / cam.fx, -(v - cam.cy) / cam.fy);
      const Eigen::Vector3d d = (pose.linear() * d_cam).normalized();
      double best = 1e9;
      for (const Sphere& s : spheres) {
        const Eigen::Vector3d oc = o - s.centre;
        const double b = oc.dot(d), c = oc.squaredNorm() - s.radius * s.radius;
        const double disc = b * b - c;
        if (disc < 0) continue;
        const double t = -b - std::sqrt(disc);
        if (t <= 0 || t >= best) continue;
        best = t;
        const Eigen::Vector3d n = (o + t * d - s.centre) / s.radius;
        const double k = 0.45 + 0.55 * std::max(0.0, n.z());
        img.at<cv::Vec3b>(v, u) = cv::Vec3b(static_cast<std::uint8_t>(s.bgr[0] * k),
                                            static_cast<std::uint8_t>(s.bgr[1] * k),
                                            static_cast<std::uint8_t>(s.bgr[2] * k));
      }
    }
  }
  return img;
}

/// A stereo frame of `spheres` with the left camera at `left_in_base` and the right one at
/// `right_in_left` from it.
inline rhr::sdk::StereoFrame cast_pair(const std::vector<Sphere>& spheres,
                                       const Eigen::Isometry3d& left_in_base,
                                       const Eigen::Isometry3d& right_in_left,
                                       const rhr::sdk::CameraInfo& left_cam = pinhole("left"),
                                       const rhr::sdk::CameraInfo& right_cam = pinhole("right")) {
  rhr::sdk::StereoFrame f;
  f.time_s = 2.5;
  f.left_info = left_cam;
  f.right_info = right_cam;
  f.left_in_base = left_in_base;
  f.right_in_left = right_in_left;
  f.left = cast(spheres, left_cam, left_in_base);
  f.right = cast(spheres, right_cam, left_in_base * right_in_left);
  return f;
}

/// The HOAP-3's head: 6 cm baseline, cameras 0.45 m above the base origin.
inline Eigen::Isometry3d head_left() {
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.translation() = Eigen::Vector3d(0.05, 0.03, 0.45);
  return x;
}
inline Eigen::Isometry3d head_right_in_left() {
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.translation() = Eigen::Vector3d(0, -0.06, 0);
  return x;
}

}  // namespace colour_blobs_test
