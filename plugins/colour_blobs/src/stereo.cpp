#include "stereo.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace rhr::plugins::colour_blobs {
namespace {

// rhr's camera axes (x ahead, y left, z up) to the usual pinhole axes (x right, y down,
// z ahead): v_cv = kToCv · v_rhr.
Eigen::Matrix3d to_cv() {
  Eigen::Matrix3d c;
  c << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  return c;
}

struct Intrinsics {
  double fx, fy, cx, cy;
};

Intrinsics intrinsics(const sdk::CameraInfo& c) { return {c.fx, c.fy, c.cx, c.cy}; }

struct RowExtent {
  int y, x0, x1;
};

void row_extents(const Segmentation& s, const Blob& b, std::vector<RowExtent>& out) {
  out.clear();
  for (std::int32_t i = b.first_run; i >= 0; i = s.runs[static_cast<std::size_t>(i)].next) {
    const Run& r = s.runs[static_cast<std::size_t>(i)];
    if (!out.empty() && out.back().y == r.y) {
      out.back().x0 = std::min(out.back().x0, r.x0);
      out.back().x1 = std::max(out.back().x1, r.x1);
    } else {
      out.push_back({r.y, r.x0, r.x1});
    }
  }
}

double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2) return *mid;
  const double upper = *mid;
  const double lower = *std::max_element(v.begin(), mid);
  return 0.5 * (lower + upper);
}

}  // namespace

const RectifiedGeometry& Rectifier::prepare(const sdk::StereoFrame& f, bool enabled) {
  const Intrinsics l = intrinsics(f.left_info), r = intrinsics(f.right_info);
  const Eigen::Matrix3d rot = f.right_in_left.linear();
  const Eigen::Vector3d t = f.right_in_left.translation();
  const double baseline = t.norm();
  if (!(baseline > 0) || !std::isfinite(baseline)) {
    throw std::invalid_argument("right_in_left: the baseline must be positive and finite, got " +
                                std::to_string(baseline) + " m");
  }
  if (-t.y() <= 0) {
    throw std::invalid_argument(
        "right_in_left: the right camera is not to the image right of the left one (its y "
        "must be negative); are the cameras swapped?");
  }
  width_ = f.left.cols;
  height_ = f.left.rows;
  geometry_ = RectifiedGeometry{};
  geometry_.fx = l.fx;
  geometry_.fy = l.fy;
  geometry_.cx = l.cx;
  geometry_.cy = l.cy;
  geometry_.baseline_m = baseline;

  const double f_max = std::max({l.fx, l.fy, r.fx, r.fy});
  const double half_size = 0.5 * std::max(width_, height_);
  const double angle = Eigen::AngleAxisd(rot).angle();
  // Rows move by disparity · sin(angle of the baseline off the image's x axis).
  const double off_axis = std::sqrt(t.x() * t.x() + t.z() * t.z()) / baseline;
  const bool aligned = f_max * angle <= tolerance_px_ && 200.0 * off_axis <= tolerance_px_ &&
                       std::abs(l.fx - r.fx) * half_size / l.fx <= tolerance_px_ &&
                       std::abs(l.fy - r.fy) * half_size / l.fy <= tolerance_px_ &&
                       std::abs(l.cx - r.cx) <= tolerance_px_ &&
                       std::abs(l.cy - r.cy) <= tolerance_px_;
  if (aligned || !enabled) {
    if (enabled) geometry_.baseline_m = -t.y();
    return geometry_;
  }
  geometry_.remapped = true;

  const Eigen::Matrix3d c = to_cv();
  const Eigen::Matrix3d rot_cv = c * rot * c.transpose();  // right axes in left (pinhole)
  const Eigen::Vector3d t_cv = c * t;
  const Eigen::Vector3d e1 = t_cv.normalized();
  const Eigen::Vector3d axis = (Eigen::Vector3d::UnitZ() + rot_cv.col(2)).normalized();
  const Eigen::Vector3d e2 = axis.cross(e1).normalized();
  const Eigen::Vector3d e3 = e1.cross(e2);
  Eigen::Matrix3d rect;  // left (pinhole) -> rectified (pinhole)
  rect.row(0) = e1.transpose();
  rect.row(1) = e2.transpose();
  rect.row(2) = e3.transpose();
  geometry_.rectified_to_left = c.transpose() * rect.transpose() * c;

  Key key;
  const Eigen::Quaterniond q(rot);
  key.values << l.fx, l.fy, l.cx, l.cy, r.fx, r.fy, r.cx, r.cy, t.x(), t.y(), t.z(), q.w(), q.x(),
      q.y(), q.z(), static_cast<double>(width_) * 65536.0 + height_;
  if (have_maps_ && key == key_) return geometry_;

  const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  map_left_.assign(n, -1);
  map_right_.assign(n, -1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  where_left_.assign(n, cv::Point2f(nan, nan));
  where_right_.assign(n, cv::Point2f(nan, nan));
  const Eigen::Matrix3d to_left = rect.transpose();
  const Eigen::Matrix3d to_right = rot_cv.transpose() * rect.transpose();
  const auto source = [&](const Eigen::Vector3d& ray, const Intrinsics& k, std::int32_t& offset,
                          cv::Point2f& where) {
    if (ray.z() <= 1e-9) return;
    const double u = k.fx * ray.x() / ray.z() + k.cx;
    const double v = k.fy * ray.y() / ray.z() + k.cy;
    where = cv::Point2f(static_cast<float>(u), static_cast<float>(v));
    const long iu = std::lround(u), iv = std::lround(v);
    if (iu < 0 || iv < 0 || iu >= width_ || iv >= height_) return;
    offset = static_cast<std::int32_t>(iv * width_ + iu);
  };
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      const Eigen::Vector3d ray((u - l.cx) / l.fx, (v - l.cy) / l.fy, 1.0);
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) +
                            static_cast<std::size_t>(u);
      source(to_left * ray, l, map_left_[i], where_left_[i]);
      source(to_right * ray, r, map_right_[i], where_right_[i]);
    }
  }
  key_ = key;
  have_maps_ = true;
  return geometry_;
}

void Rectifier::images(const sdk::StereoFrame& f, cv::Mat& left, cv::Mat& right) {
  if (!geometry_.remapped) {
    left = f.left;
    right = f.right;
    return;
  }
  const auto warp = [&](const cv::Mat& src, const std::vector<std::int32_t>& map, cv::Mat& out) {
    out.create(height_, width_, CV_8UC3);
    std::size_t i = 0;
    for (int v = 0; v < height_; ++v) {
      std::uint8_t* o = out.ptr<std::uint8_t>(v);
      for (int u = 0; u < width_; ++u, ++i, o += 3) {
        const std::int32_t s = map[i];
        if (s < 0) {
          o[0] = o[1] = o[2] = 0;
          continue;
        }
        const std::uint8_t* p = src.ptr<std::uint8_t>(s / width_) + 3 * (s % width_);
        o[0] = p[0];
        o[1] = p[1];
        o[2] = p[2];
      }
    }
  };
  warp(f.left, map_left_, warped_left_);
  warp(f.right, map_right_, warped_right_);
  left = warped_left_;
  right = warped_right_;
}

cv::Rect Rectifier::to_original(const cv::Rect& box, bool right, const cv::Size& size) const {
  const cv::Rect image(0, 0, size.width, size.height);
  if (!geometry_.remapped) return box & image;
  const auto& where = right ? where_right_ : where_left_;
  float u0 = std::numeric_limits<float>::max(), v0 = u0;
  float u1 = std::numeric_limits<float>::lowest(), v1 = u1;
  const auto take = [&](int u, int v) {
    if (u < 0 || v < 0 || u >= width_ || v >= height_) return;
    const cv::Point2f& p = where[static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) +
                                 static_cast<std::size_t>(u)];
    if (!std::isfinite(p.x)) return;
    u0 = std::min(u0, p.x);
    u1 = std::max(u1, p.x);
    v0 = std::min(v0, p.y);
    v1 = std::max(v1, p.y);
  };
  for (int u = box.x; u < box.x + box.width; ++u) {
    take(u, box.y);
    take(u, box.y + box.height - 1);
  }
  for (int v = box.y; v < box.y + box.height; ++v) {
    take(box.x, v);
    take(box.x + box.width - 1, v);
  }
  if (u0 > u1) return {};
  const cv::Rect mapped(
      cv::Point(static_cast<int>(std::floor(u0 + 0.5f)), static_cast<int>(std::floor(v0 + 0.5f))),
      cv::Point(static_cast<int>(std::floor(u1 + 0.5f)) + 1,
                static_cast<int>(std::floor(v1 + 0.5f)) + 1));
  return mapped & image;
}

std::vector<BlobMatch> match_blobs(const Segmentation& left, const Segmentation& right,
                                   const MatchOptions& o) {
  std::vector<BlobMatch> out;
  std::vector<bool> used(right.blobs.size(), false);
  std::vector<RowExtent> le, re;
  std::vector<double> shifts;
  const int last_column = left.width - 1;
  for (std::size_t li = 0; li < left.blobs.size(); ++li) {
    const Blob& l = left.blobs[li];
    const bool l_cut = l.x0 == 0 || l.x1 == last_column;
    int best = -1;
    double best_cost = 0;
    for (std::size_t ri = 0; ri < right.blobs.size(); ++ri) {
      const Blob& r = right.blobs[ri];
      if (used[ri] || r.cls != l.cls) continue;
      const double dy0 = std::abs(l.y0 - r.y0), dy1 = std::abs(l.y1 - r.y1);
      if (dy0 > o.max_row_offset_px || dy1 > o.max_row_offset_px) continue;
      const bool cut = l_cut || r.x0 == 0 || r.x1 == last_column;
      // Edges bound the shift: the right blob lies left of the left one by the disparity.
      const double lo = static_cast<double>(l.x0 - r.x0), hi = static_cast<double>(l.x1 - r.x1);
      const double shift = cut ? std::max(lo, hi) : 0.5 * (lo + hi);
      if (shift < o.min_disparity_px - 1.0 || shift > o.max_disparity_px + 1.0) continue;
      const double ratio = static_cast<double>(std::min(l.area, r.area)) /
                           static_cast<double>(std::max(l.area, r.area));
      if (!cut && ratio < o.min_area_ratio) continue;
      // Nearer partners first among equals: a pair at the same rows is resolved in order.
      const double cost = dy0 + dy1 + 4.0 * std::abs(std::log(ratio)) + 1e-3 * shift;
      if (best < 0 || cost < best_cost) {
        best = static_cast<int>(ri);
        best_cost = cost;
      }
    }
    if (best < 0) continue;
    const Blob& r = right.blobs[static_cast<std::size_t>(best)];
    row_extents(left, l, le);
    row_extents(right, r, re);
    shifts.clear();
    std::size_t j = 0;
    for (const RowExtent& a : le) {
      while (j < re.size() && re[j].y < a.y) ++j;
      if (j == re.size()) break;
      if (re[j].y != a.y) continue;
      const RowExtent& b = re[j];
      if (a.x0 > 0 && b.x0 > 0) shifts.push_back(a.x0 - b.x0);
      if (a.x1 < last_column && b.x1 < last_column) shifts.push_back(a.x1 - b.x1);
    }
    if (shifts.empty()) continue;
    const double m = median(shifts);
    double sum = 0, sum2 = 0;
    int n = 0;
    for (double s : shifts) {
      if (std::abs(s - m) > 1.5) continue;
      sum += s;
      sum2 += s * s;
      ++n;
    }
    const double mean = sum / n;
    const double var = std::max(0.0, sum2 / n - mean * mean);
    if (mean < o.min_disparity_px || mean > o.max_disparity_px) continue;
    used[static_cast<std::size_t>(best)] = true;
    BlobMatch match;
    match.left = static_cast<int>(li);
    match.right = best;
    match.disparity_px = mean;
    match.disparity_sigma_px = std::sqrt(var / n + o.disparity_floor_px * o.disparity_floor_px);
    match.rows = n;
    out.push_back(match);
  }
  return out;
}

Triangulated triangulate(const RectifiedGeometry& g, double u, double v, double d, double sigma_uv,
                         double sigma_d, const Eigen::Isometry3d& to_frame) {
  const double z = g.fx * g.baseline_m / d;
  const double x = (u - g.cx) * z / g.fx;
  const double y = (v - g.cy) * z / g.fy;
  Eigen::Matrix3d j;  // d(x, y, z) / d(u, v, d), pinhole axes of the rectified left camera
  j << z / g.fx, 0, -x / d, 0, z / g.fy, -y / d, 0, 0, -z / d;
  const Eigen::Vector3d s(sigma_uv * sigma_uv, sigma_uv * sigma_uv, sigma_d * sigma_d);
  const Eigen::Matrix3d cov_cv = j * s.asDiagonal() * j.transpose();
  const Eigen::Matrix3d c = to_cv();
  const Eigen::Matrix3d a = to_frame.linear() * g.rectified_to_left * c.transpose();
  Triangulated t;
  t.depth_m = z;
  t.position = to_frame * (g.rectified_to_left * (c.transpose() * Eigen::Vector3d(x, y, z)));
  t.covariance = a * cov_cv * a.transpose();
  t.covariance = 0.5 * (t.covariance + t.covariance.transpose());
  return t;
}

}  // namespace rhr::plugins::colour_blobs
