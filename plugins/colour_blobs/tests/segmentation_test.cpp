// Runs and blobs against OpenCV's own connected components: the same regions, with the
// same areas, boxes and centroids, on images drawn to be hard (touching shapes, diagonals,
// concave shapes, noise); the minimum area; and runs that are exactly the rows' pixels.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <tuple>

#include "colour_classes.hpp"
#include "colour_table.hpp"
#include "segmentation.hpp"

namespace {

using namespace rhr::plugins::colour_blobs;
// GoogleTest's fixtures have a Run() of their own.
using RunOf = rhr::plugins::colour_blobs::Run;

std::vector<ColourClass> three_classes() {
  return parse_colour_text(
      "rhr_colours: 1\nclasses:\n"
      "  - { name: red, hue: [-20, 20], saturation: [100, 255], value: [60, 255] }\n"
      "  - { name: green, hue: [90, 150], saturation: [100, 255], value: [60, 255] }\n"
      "  - { name: blue, hue: [210, 270], saturation: [100, 255], value: [60, 255] }\n",
      "three");
}

cv::Mat shapes(std::uint64_t seed, int width = 320, int height = 240) {
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(110, 110, 110));
  cv::RNG rng(seed);
  const cv::Scalar colours[] = {{0, 0, 230}, {0, 220, 0}, {230, 30, 20}};
  for (int i = 0; i < 40; ++i) {
    const cv::Scalar& c = colours[rng.uniform(0, 3)];
    const cv::Point p(rng.uniform(0, width), rng.uniform(0, height));
    switch (rng.uniform(0, 4)) {
      case 0:
        cv::circle(img, p, rng.uniform(1, 25), c, cv::FILLED);
        break;
      case 1:
        cv::rectangle(img, p, p + cv::Point(rng.uniform(1, 40), rng.uniform(1, 40)), c, cv::FILLED);
        break;
      case 2:
        cv::line(img, p, cv::Point(rng.uniform(0, width), rng.uniform(0, height)), c, 1,
                 cv::LINE_8);
        break;
      default:
        cv::ellipse(img, p, cv::Size(rng.uniform(3, 30), rng.uniform(3, 30)), rng.uniform(0, 180),
                    0, 270, c, cv::FILLED);
    }
  }
  // Salt: isolated pixels of each colour.
  for (int i = 0; i < 300; ++i) {
    img.at<cv::Vec3b>(rng.uniform(0, height), rng.uniform(0, width)) = cv::Vec3b(
        static_cast<std::uint8_t>(colours[i % 3][0]), static_cast<std::uint8_t>(colours[i % 3][1]),
        static_cast<std::uint8_t>(colours[i % 3][2]));
  }
  return img;
}

struct Region {
  int cls;
  long area;
  int x, y, w, h;
  double cx, cy;
  bool operator<(const Region& o) const {
    return std::tie(cls, y, x, area, w, h) < std::tie(o.cls, o.y, o.x, o.area, o.w, o.h);
  }
};

TEST(Segmentation, BlobsAreOpenCvsEightConnectedComponentsOfEachClass) {
  const ColourTable table(three_classes(), 8);
  Segmentation seg;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const cv::Mat img = shapes(seed);
    segment(img, table, 1, seg);
    std::vector<Region> ours, theirs;
    for (const Blob& b : seg.blobs) {
      const auto c = b.centroid();
      ours.push_back({b.cls, static_cast<long>(b.area), b.x0, b.y0, b.x1 - b.x0 + 1,
                      b.y1 - b.y0 + 1, c.x, c.y});
    }
    const cv::Mat labels = classify_image(img, table);
    for (int cls = 1; cls <= 3; ++cls) {
      cv::Mat mask = labels == cls, cc, stats, centroids;
      const int n = cv::connectedComponentsWithStats(mask, cc, stats, centroids, 8, CV_32S);
      for (int i = 1; i < n; ++i) {
        theirs.push_back({cls, stats.at<int>(i, cv::CC_STAT_AREA),
                          stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                          stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT),
                          centroids.at<double>(i, 0), centroids.at<double>(i, 1)});
      }
    }
    std::sort(ours.begin(), ours.end());
    std::sort(theirs.begin(), theirs.end());
    ASSERT_EQ(ours.size(), theirs.size()) << "seed " << seed;
    for (std::size_t i = 0; i < ours.size(); ++i) {
      EXPECT_EQ(ours[i].area, theirs[i].area) << "seed " << seed << " region " << i;
      EXPECT_EQ(ours[i].x, theirs[i].x);
      EXPECT_EQ(ours[i].w, theirs[i].w);
      EXPECT_EQ(ours[i].h, theirs[i].h);
      EXPECT_NEAR(ours[i].cx, theirs[i].cx, 1e-9);
      EXPECT_NEAR(ours[i].cy, theirs[i].cy, 1e-9);
    }
  }
}

TEST(Segmentation, RunsCoverExactlyTheClassifiedPixels) {
  const ColourTable table(three_classes(), 7);
  const cv::Mat img = shapes(99, 97, 61);  // odd sizes
  Segmentation seg;
  segment(img, table, 1, seg);
  const cv::Mat labels = classify_image(img, table);
  cv::Mat painted(img.rows, img.cols, CV_8UC1, cv::Scalar(0));
  int previous_y = 0;
  for (const RunOf& r : seg.runs) {
    EXPECT_GE(r.y, previous_y) << "runs come row by row";
    previous_y = r.y;
    ASSERT_LE(r.x0, r.x1);
    for (int x = r.x0; x <= r.x1; ++x) {
      EXPECT_EQ(painted.at<std::uint8_t>(r.y, x), 0) << "two runs over one pixel";
      painted.at<std::uint8_t>(r.y, x) = r.cls;
    }
  }
  EXPECT_EQ(cv::countNonZero(painted != labels), 0);
  // Each blob's runs, followed through their links, add up to its area.
  for (const Blob& b : seg.blobs) {
    long area = 0;
    for (std::int32_t i = b.first_run; i >= 0; i = seg.runs[static_cast<std::size_t>(i)].next) {
      const RunOf& r = seg.runs[static_cast<std::size_t>(i)];
      EXPECT_EQ(r.cls, b.cls);
      area += r.x1 - r.x0 + 1;
    }
    EXPECT_EQ(area, b.area);
  }
}

TEST(Segmentation, MinimumAreaAndOrder) {
  const ColourTable table(three_classes(), 7);
  cv::Mat img(40, 60, CV_8UC3, cv::Scalar(100, 100, 100));
  cv::rectangle(img, cv::Rect(2, 2, 10, 10), cv::Scalar(0, 0, 230), cv::FILLED);    // 100 px
  cv::rectangle(img, cv::Rect(30, 5, 4, 5), cv::Scalar(0, 0, 230), cv::FILLED);     // 20 px
  cv::rectangle(img, cv::Rect(40, 20, 15, 15), cv::Scalar(0, 220, 0), cv::FILLED);  // 225 px
  img.at<cv::Vec3b>(30, 5) = cv::Vec3b(230, 30, 20);                                // 1 px
  Segmentation seg;
  segment(img, table, 20, seg);
  ASSERT_EQ(seg.blobs.size(), 3u);
  EXPECT_EQ(seg.blobs[0].area, 225);
  EXPECT_EQ(seg.blobs[1].area, 100);
  EXPECT_EQ(seg.blobs[2].area, 20);
  EXPECT_EQ(seg.blobs[0].box(), cv::Rect(40, 20, 15, 15));
  EXPECT_NEAR(seg.blobs[1].centroid().x, 6.5, 1e-12);
  EXPECT_NEAR(seg.blobs[1].centroid().y, 6.5, 1e-12);
  segment(img, table, 21, seg);
  EXPECT_EQ(seg.blobs.size(), 2u);
}

TEST(Segmentation, UniformAndExtremeImagesHaveNoBlobs) {
  const ColourTable table(read_colour_file(RHR_TEST_SOURCE_DIR "/config/colours.yaml"), 7);
  Segmentation seg;
  for (const cv::Scalar& c : {cv::Scalar::all(0), cv::Scalar::all(120), cv::Scalar(18, 14, 12)}) {
    segment(cv::Mat(240, 320, CV_8UC3, c), table, 20, seg);
    EXPECT_TRUE(seg.blobs.empty());
  }
  // A saturated frame is one blob of its class, filling the image.
  segment(cv::Mat(24, 32, CV_8UC3, cv::Scalar(0, 0, 255)), table, 20, seg);
  ASSERT_EQ(seg.blobs.size(), 1u);
  EXPECT_EQ(seg.blobs[0].area, 24 * 32);
  EXPECT_THROW(segment(cv::Mat(), table, 20, seg), std::invalid_argument);
  EXPECT_THROW(segment(cv::Mat(4, 4, CV_8UC1), table, 20, seg), std::invalid_argument);
}

}  // namespace
