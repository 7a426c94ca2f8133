#pragma once
// Writes an 8-bit BGR image as a PNG file: stored (uncompressed) deflate blocks, so no
// image or compression library enters `rhr` (whose start-up every command pays).

#include <filesystem>
#include <opencv2/core/mat.hpp>

namespace rhr::apps {

/// Writes `bgr` (CV_8UC3) to `path`; std::runtime_error naming the path when it cannot.
void write_png(const std::filesystem::path& path, const cv::Mat& bgr);

}  // namespace rhr::apps
