#pragma once
// Pixels → runs → blobs, CMVision's way (Bruce, Balch and Veloso 2000): each row is
// classified through the colour table and cut into runs of one class as it is read; runs
// of one class that touch in consecutive rows (8-connected) are joined by union-find; each
// set of runs is a blob with its area, centroid and bounding box.

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <vector>

#include "colour_table.hpp"

namespace rhr::plugins::colour_blobs {

/// Pixels x0..x1 (inclusive) of row y, all of class `cls`.
struct Run {
  std::int32_t y = 0, x0 = 0, x1 = 0;
  std::uint8_t cls = 0;
  std::int32_t parent = 0;  ///< union-find link; a root points to itself
  std::int32_t next = -1;   ///< the blob's next run (row order), -1 at its last
};

/// A connected region of one class.
struct Blob {
  std::uint8_t cls = 0;   ///< class number (1-based into the table's classes)
  std::int64_t area = 0;  ///< pixel count
  double sum_x = 0, sum_y = 0;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  ///< bounding box, inclusive
  std::int32_t first_run = -1;         ///< first of its runs, linked by Run::next

  cv::Point2d centroid() const {
    return {sum_x / static_cast<double>(area), sum_y / static_cast<double>(area)};
  }
  cv::Rect box() const { return {x0, y0, x1 - x0 + 1, y1 - y0 + 1}; }
};

/// The outcome for one image; reused from frame to frame to keep its memory.
struct Segmentation {
  int width = 0, height = 0;
  std::vector<Run> runs;    ///< every classified run, row by row
  std::vector<Blob> blobs;  ///< blobs of at least the minimum area, largest first
};

/// Classifies a CV_8UC3 BGR image and finds its blobs of at least `min_area` pixels.
/// The image must be non-empty, continuous rows are not required.
void segment(const cv::Mat& bgr, const ColourTable& table, std::int64_t min_area,
             Segmentation& out);

/// The class number of every pixel (a CV_8UC1 image), for checking and overlays.
cv::Mat classify_image(const cv::Mat& bgr, const ColourTable& table);

}  // namespace rhr::plugins::colour_blobs
