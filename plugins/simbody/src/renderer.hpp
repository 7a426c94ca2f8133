#pragma once
// Head-camera images: the scene projected through a pinhole camera, flat-shaded, with a
// depth buffer for occlusion. No GPU and no display are needed.

#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "rhr/sdk/plant.hpp"
#include "scene.hpp"

namespace rhr::plugins::simbody {

class Renderer {
 public:
  /// A solid placed in the world.
  struct Item {
    const Shape* shape = nullptr;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< the shape's world pose
  };

  explicit Renderer(const Scene& scene);

  /// Renders `items` and the ground through `camera` mounted at world pose `x_camera`
  /// (optical axis +x, image right -y, image down -z). Pixel (u, v) samples the ray
  /// through u = cx + fx·(-y/x), v = cy + fy·(-z/x) in camera coordinates. `out` is
  /// (re)allocated as CV_8UC3 BGR.
  void render(const std::vector<Item>& items, const sdk::CameraInfo& camera,
              const Eigen::Isometry3d& x_camera, cv::Mat& out);

 private:
  struct Triangle {
    Eigen::Vector3f a, b, c, normal;  // in the shape's frame
  };
  const std::vector<Triangle>& mesh(const Shape& shape);
  void draw_ground(const sdk::CameraInfo& cam, const Eigen::Isometry3d& x, cv::Mat& out);

  const Scene& scene_;
  std::vector<Triangle> box_, sphere_, cylinder_;
  std::vector<float> inv_depth_;
};

}  // namespace rhr::plugins::simbody
