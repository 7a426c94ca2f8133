#include "recognition.hpp"

#include <algorithm>
#include <cmath>

namespace rhr::plugins::colour_blobs {
namespace {

void measure(Located& g, const RectifiedGeometry& geometry, const Eigen::Isometry3d& left_in_base,
             const RecognitionOptions& o) {
  g.point = triangulate(geometry, g.u, g.v, g.disparity_px, o.pixel_sigma_px, g.disparity_sigma_px,
                        left_in_base);
  g.width_m = g.box_left.width * g.point.depth_m / geometry.fx;
  g.height_m = g.box_left.height * g.point.depth_m / geometry.fy;
  g.metres_per_px = g.point.depth_m / geometry.fx;
}

bool touches_border(const Blob& b, const Segmentation& s) {
  return b.x0 == 0 || b.y0 == 0 || b.x1 == s.width - 1 || b.y1 == s.height - 1;
}

// Pixels between two boxes along the axis where they are farthest apart; 0 when they touch
// or overlap.
int gap(const cv::Rect& a, const cv::Rect& b) {
  const int gx = std::max(b.x - (a.x + a.width), a.x - (b.x + b.width));
  const int gy = std::max(b.y - (a.y + a.height), a.y - (b.y + b.height));
  return std::max({0, gx, gy});
}

Located combine(const Located& a, const Located& b, const RectifiedGeometry& geometry,
                const Eigen::Isometry3d& left_in_base, const RecognitionOptions& o) {
  Located g = a;
  const double wa = a.area_left, wb = b.area_left, w = wa + wb;
  g.u = (a.u * wa + b.u * wb) / w;
  g.v = (a.v * wa + b.v * wb) / w;
  g.disparity_px = (a.disparity_px * wa + b.disparity_px * wb) / w;
  g.disparity_sigma_px = std::sqrt(wa * wa * a.disparity_sigma_px * a.disparity_sigma_px +
                                   wb * wb * b.disparity_sigma_px * b.disparity_sigma_px) /
                         w;
  g.area_left = a.area_left + b.area_left;
  g.area_right = a.area_right + b.area_right;
  g.box_left = a.box_left | b.box_left;
  g.box_right = a.box_right | b.box_right;
  g.cut = a.cut || b.cut;
  for (std::uint8_t c : b.classes) {
    if (std::find(g.classes.begin(), g.classes.end(), c) == g.classes.end()) g.classes.push_back(c);
  }
  measure(g, geometry, left_in_base, o);
  return g;
}

double depth_sigma(const Located& g) {
  return g.point.depth_m * g.disparity_sigma_px / g.disparity_px;
}

}  // namespace

Located locate(const Segmentation& left, const Segmentation& right, const BlobMatch& match,
               const RectifiedGeometry& geometry, const Eigen::Isometry3d& left_in_base,
               const RecognitionOptions& o) {
  const Blob& l = left.blobs[static_cast<std::size_t>(match.left)];
  const Blob& r = right.blobs[static_cast<std::size_t>(match.right)];
  Located g;
  g.cls = l.cls;
  g.classes = {l.cls};
  g.box_left = l.box();
  g.box_right = r.box();
  const cv::Point2d c = l.centroid();
  g.u = c.x;
  g.v = c.y;
  g.area_left = static_cast<double>(l.area);
  g.area_right = static_cast<double>(r.area);
  g.disparity_px = match.disparity_px;
  g.disparity_sigma_px = match.disparity_sigma_px;
  g.cut = touches_border(l, left) || touches_border(r, right);
  measure(g, geometry, left_in_base, o);
  return g;
}

std::vector<Located> merge_objects(std::vector<Located> located,
                                   const std::vector<ObjectModel>& objects,
                                   const RectifiedGeometry& geometry,
                                   const Eigen::Isometry3d& left_in_base,
                                   const RecognitionOptions& o) {
  std::stable_sort(located.begin(), located.end(),
                   [](const Located& a, const Located& b) { return a.area_left > b.area_left; });
  const auto someone_is = [&](std::uint8_t cls) {
    return std::any_of(objects.begin(), objects.end(),
                       [&](const ObjectModel& m) { return m.cls == cls; });
  };
  std::vector<bool> absorbed(located.size(), false);
  for (std::size_t i = 0; i < located.size(); ++i) {
    if (absorbed[i]) continue;
    Located& a = located[i];
    double limit = 0;
    std::vector<std::uint8_t> allowed{a.cls};
    for (const ObjectModel& m : objects) {
      if (m.cls != a.cls || !m.sized()) continue;
      limit = std::max(limit, m.diagonal() * o.size_slack);
      allowed.insert(allowed.end(), m.part_classes.begin(), m.part_classes.end());
    }
    if (limit <= 0) continue;  // no sized object of this colour: nothing to merge into
    for (bool changed = true; changed;) {
      changed = false;
      for (std::size_t j = 0; j < located.size(); ++j) {
        if (j == i || absorbed[j]) continue;
        const Located& b = located[j];
        const bool may =
            std::find(allowed.begin(), allowed.end(), b.cls) != allowed.end() || !someone_is(b.cls);
        if (!may || gap(a.box_left, b.box_left) > o.merge_gap_px) continue;
        const double dz = std::abs(a.point.depth_m - b.point.depth_m);
        const double sz = std::hypot(depth_sigma(a), depth_sigma(b));
        if (dz > std::max(limit, 3 * sz)) continue;
        Located u = combine(a, b, geometry, left_in_base, o);
        const double slack_m = 2.0 * u.metres_per_px;
        if (u.width_m > limit + slack_m || u.height_m > limit + slack_m) continue;
        a = std::move(u);
        absorbed[j] = true;
        changed = true;
      }
    }
  }
  std::vector<Located> out;
  for (std::size_t i = 0; i < located.size(); ++i) {
    if (!absorbed[i]) out.push_back(std::move(located[i]));
  }
  return out;
}

Verdict check(const Located& g, const ObjectModel* object, const sdk::GroundPlane& ground,
              const RecognitionOptions& o) {
  Verdict v;
  const auto reject = [&](std::string why) {
    v.accepted = false;
    v.why = std::move(why);
    return v;
  };
  if (!std::isfinite(g.point.depth_m) || g.point.depth_m <= 0 || !g.point.position.allFinite() ||
      !g.point.covariance.allFinite()) {
    return reject("no finite depth");
  }
  if (ground.known) {
    const double h = ground.up.dot(g.point.position) + ground.base_height_m;
    if (h < -0.1) return reject("below the ground");
    if (h > o.max_height_m) return reject("higher above the ground than any object");
    // A region lying on the ground shows a tall image at a small height: the floor.
    if (!g.cut && h < 0.3 * g.height_m - 0.03) return reject("flat on the ground");
  }
  const double extent = std::max(g.width_m, g.height_m);
  if (!object) {
    if (extent > o.max_unmatched_size_m) return reject("larger than any object");
    v.accepted = true;
    v.score = 0.5;
    return v;
  }
  if (!object->sized()) {
    v.accepted = true;
    v.score = 0.5;
    return v;
  }
  const double slack_m = 2.0 * g.metres_per_px;  // two pixels of quantisation
  const double limit = object->diagonal() * o.size_slack + slack_m;
  if (g.width_m > limit || g.height_m > limit) return reject("larger than " + object->id);
  Eigen::Vector3d s = object->size;
  std::sort(s.data(), s.data() + 3);
  if (!g.cut) {
    if (extent + slack_m < 0.3 * s[1]) return reject("smaller than " + object->id);
    // Aspect: whatever the view, between the object's flattest and its most elongated.
    const double aspect = (g.height_m + slack_m / 2) / (g.width_m + slack_m / 2);
    const double elongation = s[2] / s[0];
    if (aspect > 1.6 * elongation || aspect < 1.0 / (1.6 * elongation)) {
      return reject("not shaped like " + object->id);
    }
  }
  const double ratio = extent / s[2];
  v.score = g.cut ? std::min(1.0, ratio) : (ratio < 1 ? ratio : 1 / ratio);
  v.accepted = true;
  return v;
}

}  // namespace rhr::plugins::colour_blobs
