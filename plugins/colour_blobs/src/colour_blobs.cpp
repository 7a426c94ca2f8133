#include "colour_blobs.hpp"

#include <spdlog/spdlog.h>
#include <cstring>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>
#include <stdexcept>

#include "rhr/sdk/paths.hpp"
#include "rhr/sdk/plugin.hpp"

namespace rhr::plugins::colour_blobs {
namespace {

bool finite(const Eigen::Isometry3d& x) { return x.matrix().allFinite(); }

void check_camera(const sdk::CameraInfo& c, const cv::Mat& image, const std::string& field) {
  if (!(c.fx > 0) || !(c.fy > 0) || !std::isfinite(c.fx) || !std::isfinite(c.fy)) {
    throw std::invalid_argument(field + ": focal lengths must be positive and finite (fx " +
                                std::to_string(c.fx) + ", fy " + std::to_string(c.fy) + ")");
  }
  if (!std::isfinite(c.cx) || !std::isfinite(c.cy)) {
    throw std::invalid_argument(field + ": the principal point must be finite");
  }
  if (c.width != image.cols || c.height != image.rows) {
    throw std::invalid_argument(field + ": says " + std::to_string(c.width) + "x" +
                                std::to_string(c.height) + " but the image is " +
                                std::to_string(image.cols) + "x" + std::to_string(image.rows));
  }
}

// Deterministic order: catalogued objects in catalogue order, then the rest left to right.
bool before(const sdk::Detection& a, std::size_t ia, const sdk::Detection& b, std::size_t ib) {
  if (a.object_id.empty() != b.object_id.empty()) return !a.object_id.empty();
  if (ia != ib) return ia < ib;
  if (a.box_left.x != b.box_left.x) return a.box_left.x < b.box_left.x;
  return a.box_left.y < b.box_left.y;
}

}  // namespace

std::vector<sdk::ParamSpec> ColourBlobsPerception::parameters() {
  using sdk::ParamSpec;
  return {
      ParamSpec::text("colours", "config/colours.yaml")
          .describe("colour file (HSV prisms); relative paths are looked up like models"),
      ParamSpec::texts("classes", {})
          .describe("colour classes of the file to use, in order of precedence; empty: all"),
      ParamSpec::integer("lut_bits", 7)
          .range(ColourTable::kMinBits, ColourTable::kMaxBits)
          .describe("look-up table resolution, bits per channel (memory 2^(3·bits) bytes)"),
      ParamSpec::integer("min_area_px", 20).at_least(1).in("px").describe("smallest blob kept"),
      ParamSpec::real("merge_gap_px", 4)
          .range(0.0, 100.0)
          .in("px")
          .describe("largest gap between blobs merged into one object"),
      ParamSpec::real("max_row_offset_px", 3)
          .range(0.0, 50.0)
          .in("px")
          .describe("largest difference of top or bottom rows of a stereo pair of blobs"),
      ParamSpec::real("min_disparity_px", 0.5)
          .range(0.05, 100.0)
          .in("px")
          .describe("smallest disparity triangulated (bounds the range)"),
      ParamSpec::real("disparity_floor_px", 0.2)
          .range(0.0, 10.0)
          .in("px")
          .describe("disparity σ added to the spread of the rows (edge quantisation)"),
      ParamSpec::real("pixel_sigma_px", 0.5)
          .range(0.0, 10.0)
          .in("px")
          .describe("σ of a blob centroid's image coordinates"),
      ParamSpec::real("size_slack", 1.3)
          .range(1.0, 5.0)
          .describe("how much larger than its catalogued size an object may look"),
      ParamSpec::real("max_unmatched_size_m", 1.0)
          .range(0.0, 100.0)
          .in("m")
          .describe("largest region reported that matches no catalogued object"),
      ParamSpec::real("max_height_m", 2.5)
          .range(0.0, 100.0)
          .in("m")
          .describe("highest an object may be above the ground"),
      ParamSpec::boolean("report_unmatched", true)
          .describe("report coloured regions that match no catalogued object (empty id)"),
      ParamSpec::boolean("rectify", true)
          .describe("rectify a pair that is not rectified; false: take every pair as rectified"),
  };
}

void ColourBlobsPerception::configure(const sdk::ComponentContext& context,
                                      const sdk::Params& params) {
  Perception::configure(context, params);
  const std::string& name = params.get_string("colours");
  std::filesystem::path file;
  try {
    file = sdk::find_data_file(name, context);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("colours: ") + e.what());
  }
  const auto all = read_colour_file(file);
  auto classes = select_classes(all, params.get_strings("classes"), "classes");
  table_ = std::make_shared<const ColourTable>(std::move(classes),
                                               static_cast<int>(params.get_int("lut_bits")));
  min_area_ = params.get_int("min_area_px");
  rectify_ = params.get_bool("rectify");
  match_.max_row_offset_px = params.get_double("max_row_offset_px");
  match_.min_disparity_px = params.get_double("min_disparity_px");
  match_.disparity_floor_px = params.get_double("disparity_floor_px");
  recognition_.merge_gap_px = params.get_double("merge_gap_px");
  recognition_.pixel_sigma_px = params.get_double("pixel_sigma_px");
  recognition_.size_slack = params.get_double("size_slack");
  recognition_.max_unmatched_size_m = params.get_double("max_unmatched_size_m");
  recognition_.max_height_m = params.get_double("max_height_m");
  recognition_.report_unmatched = params.get_bool("report_unmatched");
  log().info("{} colour classes from {}, {}-bit table ({} KiB)", table_->classes().size(),
             file.string(), table_->bits(), table_->memory_bytes() / 1024);
  have_last_ = false;
  if (!catalogue_.empty()) set_catalogue(std::vector<sdk::CatalogueObject>(catalogue_));
}

std::vector<std::string> ColourBlobsPerception::set_catalogue(
    const std::vector<sdk::CatalogueObject>& objects) {
  std::vector<std::string> problems;
  have_last_ = false;  // the same frame may now show other objects
  catalogue_.clear();
  objects_.clear();
  const auto class_of = [&](const std::string& name) -> int {
    if (!table_) return -1;
    const auto& cs = table_->classes();
    for (std::size_t k = 0; k < cs.size(); ++k) {
      if (cs[k].name == name) return static_cast<int>(k + 1);
    }
    return -1;
  };
  std::string known;
  if (table_) {
    for (const auto& c : table_->classes()) known += (known.empty() ? "" : ", ") + c.name;
  }
  std::set<std::string> ids;
  for (const auto& o : objects) {
    const std::string who = "object '" + o.id + "'";
    if (o.id.empty()) {
      problems.push_back("an object with no id (name '" + o.name + "'): id is empty");
      continue;
    }
    if (!ids.insert(o.id).second) {
      problems.push_back(who + ": id: listed twice; the first is used");
      continue;
    }
    if (o.colour.empty()) {
      problems.push_back(who + ": colour: none given, so it cannot be recognised by colour");
      continue;
    }
    const int cls = class_of(o.colour);
    if (cls < 0) {
      problems.push_back(who + ": colour: unknown class '" + o.colour + "' (the colour file has " +
                         known + ")");
      continue;
    }
    if (!o.size.allFinite() || (o.size.array() < 0).any()) {
      problems.push_back(who + ": size: must be finite and not negative");
      continue;
    }
    ObjectModel m;
    m.id = o.id;
    m.cls = static_cast<std::uint8_t>(cls);
    m.size = o.size;
    bool parts_ok = true;
    for (const auto& p : o.part_colours) {
      const int pc = class_of(p);
      if (pc < 0) {
        problems.push_back(who + ": part_colours: unknown class '" + p + "' (the colour file has " +
                           known + ")");
        parts_ok = false;
        break;
      }
      m.part_classes.push_back(static_cast<std::uint8_t>(pc));
    }
    if (!parts_ok) continue;
    catalogue_.push_back(o);
    objects_.push_back(std::move(m));
  }
  for (const auto& p : problems) log().warn("catalogue: {}", p);
  return problems;
}

void ColourBlobsPerception::check_frame(const sdk::StereoFrame& f) {
  if (f.left.empty()) throw std::invalid_argument("left: the image is empty");
  if (f.right.empty()) throw std::invalid_argument("right: the image is empty");
  if (f.left.type() != CV_8UC3) throw std::invalid_argument("left: expected CV_8UC3 BGR pixels");
  if (f.right.type() != CV_8UC3) throw std::invalid_argument("right: expected CV_8UC3 BGR pixels");
  if (f.left.size() != f.right.size()) {
    throw std::invalid_argument("right: " + std::to_string(f.right.cols) + "x" +
                                std::to_string(f.right.rows) + " differs from left " +
                                std::to_string(f.left.cols) + "x" + std::to_string(f.left.rows));
  }
  check_camera(f.left_info, f.left, "left_info");
  check_camera(f.right_info, f.right, "right_info");
  if (!finite(f.right_in_left)) throw std::invalid_argument("right_in_left: not finite");
  if (!finite(f.left_in_base)) throw std::invalid_argument("left_in_base: not finite");
  const double b = f.baseline_m();
  if (!(b > 0) || !std::isfinite(b)) {
    throw std::invalid_argument("right_in_left: the baseline must be positive and finite, got " +
                                std::to_string(b) + " m");
  }
  if (f.ground.known && (!f.ground.up.allFinite() || !std::isfinite(f.ground.base_height_m) ||
                         std::abs(f.ground.up.norm() - 1) > 1e-3)) {
    throw std::invalid_argument("ground: up must be a finite unit vector, base_height_m finite");
  }
  if (!std::isfinite(f.time_s)) throw std::invalid_argument("time_s: not finite");
}

namespace {

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  const auto row = static_cast<std::size_t>(a.cols) * a.elemSize();
  for (int r = 0; r < a.rows; ++r) {
    if (std::memcmp(a.ptr(r), b.ptr(r), row) != 0) return false;
  }
  return true;
}

bool same_camera(const sdk::CameraInfo& a, const sdk::CameraInfo& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy;
}

}  // namespace

bool ColourBlobsPerception::same_as_last(const sdk::StereoFrame& f) const {
  return have_last_ && same_camera(f.left_info, last_.left_info) &&
         same_camera(f.right_info, last_.right_info) &&
         f.right_in_left.matrix() == last_.right_in_left.matrix() &&
         f.left_in_base.matrix() == last_.left_in_base.matrix() &&
         f.ground.known == last_.ground.known && f.ground.up == last_.ground.up &&
         f.ground.base_height_m == last_.ground.base_height_m && same_pixels(f.left, last_.left) &&
         same_pixels(f.right, last_.right);
}

std::vector<sdk::Detection> ColourBlobsPerception::detect(const sdk::StereoFrame& frame) {
  if (!table_) throw std::logic_error("colour_blobs: detect() before configure()");
  check_frame(frame);
  if (same_as_last(frame)) {
    std::vector<sdk::Detection> again = last_detections_;
    for (auto& d : again) d.time_s = frame.time_s;
    return again;
  }
  have_last_ = false;
  const RectifiedGeometry& geometry = rectifier_.prepare(frame, rectify_);
  cv::Mat left, right;
  rectifier_.images(frame, left, right);
  segment(left, *table_, min_area_, left_);
  segment(right, *table_, min_area_, right_);
  match_.max_disparity_px = static_cast<double>(left.cols);

  std::vector<Located> located;
  for (const BlobMatch& m : match_blobs(left_, right_, match_)) {
    located.push_back(locate(left_, right_, m, geometry, frame.left_in_base, recognition_));
  }
  const auto groups =
      merge_objects(std::move(located), objects_, geometry, frame.left_in_base, recognition_);

  // Every (group, object) pair that passes the checks, best first; each object and each
  // group is taken once.
  struct Pairing {
    std::size_t group, object;
    double score;
  };
  std::vector<Pairing> pairings;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    for (std::size_t k = 0; k < objects_.size(); ++k) {
      if (objects_[k].cls != groups[g].cls) continue;
      const Verdict v = check(groups[g], &objects_[k], frame.ground, recognition_);
      if (v.accepted) {
        pairings.push_back({g, k, v.score});
      } else {
        log().debug("blob at ({:.0f}, {:.0f}) is not {}: {}", groups[g].u, groups[g].v,
                    objects_[k].id, v.why);
      }
    }
  }
  std::stable_sort(pairings.begin(), pairings.end(),
                   [](const Pairing& a, const Pairing& b) { return a.score > b.score; });
  std::vector<int> object_of(groups.size(), -1);
  std::vector<bool> taken(objects_.size(), false);
  std::vector<double> score_of(groups.size(), 0);
  for (const Pairing& p : pairings) {
    if (taken[p.object] || object_of[p.group] >= 0) continue;
    taken[p.object] = true;
    object_of[p.group] = static_cast<int>(p.object);
    score_of[p.group] = p.score;
  }

  std::vector<std::pair<sdk::Detection, std::size_t>> out;
  const auto& classes = table_->classes();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const Located& group = groups[g];
    double score = score_of[g];
    if (object_of[g] < 0) {
      if (!recognition_.report_unmatched) continue;
      const Verdict v = check(group, nullptr, frame.ground, recognition_);
      if (!v.accepted) {
        log().debug("blob at ({:.0f}, {:.0f}) dropped: {}", group.u, group.v, v.why);
        continue;
      }
      score = v.score;
    }
    sdk::Detection d;
    if (object_of[g] >= 0) d.object_id = objects_[static_cast<std::size_t>(object_of[g])].id;
    d.colour = classes[static_cast<std::size_t>(group.cls - 1)].name;
    d.box_left = rectifier_.to_original(group.box_left, false, frame.left.size());
    d.box_right = rectifier_.to_original(group.box_right, true, frame.right.size());
    d.position_base = group.point.position;
    d.covariance = group.point.covariance;
    d.distance_m = std::hypot(d.position_base.x(), d.position_base.y());
    d.bearing_rad = std::atan2(d.position_base.y(), d.position_base.x());
    const double agreement =
        std::min(group.area_left, group.area_right) / std::max(group.area_left, group.area_right);
    // Far away, a disparity of a pixel or two leaves the depth uncertain: trust it less.
    const double depth_certainty =
        std::max(0.0, 1.0 - group.disparity_sigma_px / group.disparity_px);
    d.confidence = std::clamp(
        (object_of[g] >= 0 ? 0.5 + 0.5 * score : 0.5 * score) * agreement * depth_certainty, 0.0,
        1.0);
    d.time_s = frame.time_s;
    if (!d.position_base.allFinite() || !d.covariance.allFinite() || d.box_left.empty() ||
        d.box_right.empty()) {
      continue;
    }
    out.emplace_back(std::move(d), object_of[g] >= 0 ? static_cast<std::size_t>(object_of[g]) : 0);
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return before(a.first, a.second, b.first, b.second);
  });
  std::vector<sdk::Detection> detections;
  detections.reserve(out.size());
  for (auto& [d, index] : out) detections.push_back(std::move(d));
  log().debug("{} detection(s) at t={:.3f}", detections.size(), frame.time_s);
  last_ = frame;
  last_.left = frame.left.clone();
  last_.right = frame.right.clone();
  last_detections_ = detections;
  have_last_ = true;
  return detections;
}

}  // namespace rhr::plugins::colour_blobs

RHR_REGISTER_COMPONENT(rhr::plugins::colour_blobs::ColourBlobsPerception, colour_blobs,
                       RHR_PLUGIN_VERSION)
