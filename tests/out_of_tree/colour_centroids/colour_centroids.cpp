// Perception by colour: in each image of a rectified stereo pair, the pixels of each
// saturated primary (red, green, blue) are one object; the disparity of their centroids
// gives its depth. A colour that fills more than a quarter of the image is background.
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/plugin.hpp"

namespace sdk = rhr::sdk;

namespace {

const std::array<const char*, 3> kColours = {"blue", "green", "red"};  // BGR channel order

// The colour class of a pixel: the channel that stands 100 above the other two, or -1.
int colour_of(const cv::Vec3b& p) {
  for (int c = 0; c < 3; ++c) {
    if (p[c] >= 150 && p[(c + 1) % 3] + 100 <= p[c] && p[(c + 2) % 3] + 100 <= p[c]) return c;
  }
  return -1;
}

// Where one colour class shows in one image.
struct Region {
  double count = 0, u = 0, v = 0;  // pixels, then their centroid
  cv::Rect box;
};

std::array<Region, 3> regions(const cv::Mat& image) {
  std::array<Region, 3> out;
  std::array<cv::Point, 3> lo, hi;
  lo.fill({image.cols, image.rows});
  hi.fill({-1, -1});
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const int c = colour_of(image.at<cv::Vec3b>(y, x));
      if (c < 0) continue;
      out[c].count += 1;
      out[c].u += x;
      out[c].v += y;
      lo[c] = {std::min(lo[c].x, x), std::min(lo[c].y, y)};
      hi[c] = {std::max(hi[c].x, x), std::max(hi[c].y, y)};
    }
  }
  for (int c = 0; c < 3; ++c) {
    if (out[c].count == 0) continue;
    out[c].u /= out[c].count;
    out[c].v /= out[c].count;
    out[c].box = cv::Rect(lo[c], hi[c] + cv::Point(1, 1));
  }
  return out;
}

void check_camera(const sdk::CameraInfo& c, const cv::Mat& image, const std::string& field) {
  if (!(c.fx > 0 && c.fy > 0 && std::isfinite(c.fx) && std::isfinite(c.fy) && std::isfinite(c.cx) &&
        std::isfinite(c.cy))) {
    throw std::invalid_argument(field + ": focal lengths must be positive and finite");
  }
  if (c.width != image.cols || c.height != image.rows) {
    throw std::invalid_argument(field + ": size differs from the image's");
  }
}

void check(const sdk::StereoFrame& f) {
  for (const auto& [image, name] : {std::pair{&f.left, "left"}, std::pair{&f.right, "right"}}) {
    if (image->empty() || image->type() != CV_8UC3) {
      throw std::invalid_argument(std::string(name) + ": must be a non-empty CV_8UC3 image");
    }
  }
  if (f.left.size() != f.right.size()) throw std::invalid_argument("right: size differs from left");
  check_camera(f.left_info, f.left, "left_info");
  check_camera(f.right_info, f.right, "right_info");
  if (!f.right_in_left.matrix().allFinite() || !(f.baseline_m() > 0)) {
    throw std::invalid_argument("right_in_left: must be finite with a baseline above zero");
  }
  if (!f.left_in_base.matrix().allFinite()) throw std::invalid_argument("left_in_base: not finite");
}

}  // namespace

class ColourCentroidPerception : public sdk::Perception {
 public:
  static std::vector<sdk::ParamSpec> parameters() { return {}; }  // none

  std::vector<std::string> set_catalogue(
      const std::vector<sdk::CatalogueObject>& objects) override {
    std::vector<std::string> problems;
    names_.fill("");
    for (const auto& o : objects) {
      auto c = std::find(kColours.begin(), kColours.end(), o.colour);
      if (c == kColours.end()) {
        problems.push_back("object '" + o.id + "': colour '" + o.colour +
                           "' is not red, green or blue");
      } else {
        names_[static_cast<std::size_t>(c - kColours.begin())] = o.id;
      }
    }
    return problems;
  }

  std::vector<sdk::Detection> detect(const sdk::StereoFrame& f) override {
    check(f);
    const auto left = regions(f.left), right = regions(f.right);
    const double quarter = 0.25 * static_cast<double>(f.left.total());
    std::vector<sdk::Detection> out;
    for (std::size_t c = 0; c < 3; ++c) {
      const Region &l = left[c], &r = right[c];
      const double disparity = l.u - r.u;  // the right camera sees it further left
      if (l.count < 20 || r.count < 20 || l.count > quarter || r.count > quarter) continue;
      if (std::abs(l.v - r.v) > 3 || disparity < 0.5) continue;
      const sdk::CameraInfo& cam = f.left_info;
      const double depth = cam.fx * f.baseline_m() / disparity;
      // Camera frame: optical axis +x, image right -y, image down -z.
      const Eigen::Vector3d p(depth, -(l.u - cam.cx) * depth / cam.fx,
                              -(l.v - cam.cy) * depth / cam.fy);
      sdk::Detection d;
      d.object_id = names_[c];
      d.colour = kColours[c];
      d.box_left = l.box;
      d.box_right = r.box;
      d.position_base = f.left_in_base * p;
      // Half a pixel across the ray, one pixel of disparity along it.
      const Eigen::Vector3d ray = (f.left_in_base.linear() * p).normalized();
      const double across = 0.5 * depth / cam.fx, along = depth * depth / (cam.fx * f.baseline_m());
      d.covariance = across * across * (Eigen::Matrix3d::Identity() - ray * ray.transpose()) +
                     along * along * ray * ray.transpose();
      d.distance_m = std::hypot(d.position_base.x(), d.position_base.y());
      d.bearing_rad = std::atan2(d.position_base.y(), d.position_base.x());
      d.confidence = std::min(1.0, l.count / static_cast<double>(l.box.area()));
      d.time_s = f.time_s;
      out.push_back(d);
    }
    return out;
  }

 private:
  std::array<std::string, 3> names_;  // the catalogued object of each colour
};

RHR_REGISTER_COMPONENT(ColourCentroidPerception, colour_centroids, RHR_PLUGIN_VERSION)
