#pragma once
// Stereo geometry: rectification of a pair that is not rectified, correspondence of blobs
// along rectified rows (the seed's 1-D search), sub-pixel disparity, and triangulation
// with the position's covariance.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "rhr/sdk/perception.hpp"
#include "segmentation.hpp"

namespace rhr::plugins::colour_blobs {

/// The rectified pair as triangulation sees it. Rectified cameras share orientation and
/// intrinsics (the left camera's), and the right one sits `baseline_m` to the image right.
struct RectifiedGeometry {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double baseline_m = 0;
  /// Rotation from the rectified left camera to the left camera (both in CameraInfo's
  /// convention: +x optical axis, −y image right, −z image down). Identity when the frame
  /// came rectified.
  Eigen::Matrix3d rectified_to_left = Eigen::Matrix3d::Identity();
  bool remapped = false;  ///< the images were warped
};

/// Checks a frame's pair and, when it is not rectified, warps both images so that it is.
/// The warp (nearest neighbour, so no colour is invented at a boundary) is built once per
/// geometry and reused while the extrinsics and intrinsics stay the same.
class Rectifier {
 public:
  /// A pair whose cameras differ by less than this rotation, baseline direction and
  /// intrinsics moves no pixel by more than `tolerance_px` and is used as it is.
  explicit Rectifier(double tolerance_px = 0.1) : tolerance_px_(tolerance_px) {}

  /// The geometry for `frame`; `enabled` false takes any pair as rectified.
  const RectifiedGeometry& prepare(const sdk::StereoFrame& frame, bool enabled);
  /// The images to segment: the frame's own, or the warped ones.
  void images(const sdk::StereoFrame& frame, cv::Mat& left, cv::Mat& right);
  /// A box of the rectified left (right) image in the original left (right) image,
  /// clipped to it.
  cv::Rect to_original(const cv::Rect& box, bool right, const cv::Size& size) const;

 private:
  struct Key {
    Eigen::Matrix<double, 16, 1> values;
    bool operator==(const Key& o) const { return values == o.values; }
  };
  double tolerance_px_;
  RectifiedGeometry geometry_;
  bool have_maps_ = false;
  Key key_;
  // For each rectified pixel, the source pixel's offset in the original image (-1: none),
  // and the source's sub-pixel position for mapping boxes back.
  std::vector<std::int32_t> map_left_, map_right_;
  std::vector<cv::Point2f> where_left_, where_right_;
  cv::Mat warped_left_, warped_right_;
  int width_ = 0, height_ = 0;
};

/// Tuning of the correspondence.
struct MatchOptions {
  double max_row_offset_px = 3;   ///< top and bottom rows of two matched blobs differ by less
  double min_disparity_px = 0.5;  ///< smaller: too far (or at infinity) to triangulate
  double max_disparity_px = 200;
  double min_area_ratio = 0.4;      ///< of the smaller to the larger blob
  double disparity_floor_px = 0.2;  ///< σ added to the measured spread of the rows
};

/// A left blob and its partner in the right image, with the disparity measured row by row.
struct BlobMatch {
  int left = -1, right = -1;  ///< indices into the segmentations' blobs
  double disparity_px = 0;
  double disparity_sigma_px = 0;
  int rows = 0;  ///< rows that gave an edge
};

/// Pairs each left blob with the right blob of its class on the same rows, largest first,
/// and measures the disparity of each pair from the edges of its runs row by row: the
/// median of the rows' left-edge and right-edge shifts, then the mean of the edges within
/// 1.5 px of it (sub-pixel), and its standard error. Edges on the image border are not
/// used (the blob may go on beyond it).
std::vector<BlobMatch> match_blobs(const Segmentation& left, const Segmentation& right,
                                   const MatchOptions& options);

/// A point and its covariance, from a rectified pixel and a disparity.
struct Triangulated {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< in the frame `to_frame` gives
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double depth_m = 0;  ///< along the rectified optical axis
};

/// Triangulates (u, v, disparity) with standard deviations (σ_uv, σ_d) and carries the
/// point and its covariance into the frame given by `to_frame` (a pose of the left camera,
/// e.g. StereoFrame::left_in_base).
Triangulated triangulate(const RectifiedGeometry& g, double u, double v, double disparity,
                         double sigma_uv, double sigma_d, const Eigen::Isometry3d& to_frame);

}  // namespace rhr::plugins::colour_blobs
