#pragma once
// From located blobs to detections: blobs of one object are merged (the antenna's blue
// base and rod and its white ball), and each group is checked against the catalogue —
// apparent size against distance, aspect, height above the ground — so that a region of
// the floor's or the sky's colour is never taken for an object.

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

#include "rhr/sdk/perception.hpp"
#include "stereo.hpp"

namespace rhr::plugins::colour_blobs {

/// A catalogued object as recognition uses it.
struct ObjectModel {
  std::string id;
  std::uint8_t cls = 0;                    ///< its colour's class number
  std::vector<std::uint8_t> part_classes;  ///< other classes its parts show
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  bool sized() const { return size.minCoeff() > 0; }
  double diagonal() const { return size.norm(); }
};

/// One stereo-matched blob, or a group of them merged into one object.
struct Located {
  std::uint8_t cls = 0;               ///< the class of its largest member
  std::vector<std::uint8_t> classes;  ///< classes of all members
  cv::Rect box_left, box_right;       ///< rectified images
  double u = 0, v = 0;                ///< area-weighted centroid, rectified left image
  double area_left = 0, area_right = 0;
  double disparity_px = 0, disparity_sigma_px = 0;
  bool cut = false;                  ///< touches an image border: its extent is a lower bound
  Triangulated point;                ///< in the base frame
  double width_m = 0, height_m = 0;  ///< the left box at the point's depth
  double metres_per_px = 0;          ///< at the point's depth
};

/// Tuning of the recognition.
struct RecognitionOptions {
  double pixel_sigma_px = 0.5;        ///< σ of a centroid coordinate
  double merge_gap_px = 4;            ///< largest gap between the boxes of merged blobs
  double size_slack = 1.3;            ///< an image may be this much larger than the object
  double max_unmatched_size_m = 1.0;  ///< a blob that matches nothing, larger: not reported
  double max_height_m = 2.5;          ///< above the ground
  bool report_unmatched = true;
};

/// Builds a Located for a match of left blob `match.left` and right blob `match.right`.
Located locate(const Segmentation& left, const Segmentation& right, const BlobMatch& match,
               const RectifiedGeometry& geometry, const Eigen::Isometry3d& left_in_base,
               const RecognitionOptions& options);

/// Merges located blobs that belong to one catalogued object: a blob of an object's colour
/// absorbs the blobs next to it (boxes within merge_gap_px, depths within the object's
/// size) of its own class, of the object's part classes, or of a class no catalogued
/// object has, as long as the group still fits the object's size.
std::vector<Located> merge_objects(std::vector<Located> located,
                                   const std::vector<ObjectModel>& objects,
                                   const RectifiedGeometry& geometry,
                                   const Eigen::Isometry3d& left_in_base,
                                   const RecognitionOptions& options);

/// The verdict of the sanity checks for one group and one object (or for no object).
struct Verdict {
  bool accepted = false;
  double score = 0;  ///< [0, 1]: how well the apparent size fits
  std::string why;   ///< the failed check, for the log
};

/// Apparent size against distance, aspect and height above the ground, for `object`; with
/// no object (nullptr), the checks any reported region must pass.
Verdict check(const Located& group, const ObjectModel* object, const sdk::GroundPlane& ground,
              const RecognitionOptions& options);

}  // namespace rhr::plugins::colour_blobs
