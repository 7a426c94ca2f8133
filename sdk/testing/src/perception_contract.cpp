// The perception contract (perception.hpp): malformed frames are refused, uniform images
// show nothing, and the same frame always gives the same detections.

#include <opencv2/core.hpp>
#include <stdexcept>

#include "rhr/sdk/perception.hpp"
#include "suite_support.hpp"

namespace rhr::testing {
namespace {

using sdk::Detection;
using sdk::Perception;
using sdk::StereoFrame;

class PerceptionContract : public detail::ContractTest<Perception> {};

sdk::CameraInfo camera(const std::string& name, int width, int height) {
  sdk::CameraInfo c;
  c.name = name;
  c.frame = name + "_optical";
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.9 * width;
  c.cx = 0.5 * width;
  c.cy = 0.5 * height;
  return c;
}

StereoFrame uniform_frame(const cv::Scalar& bgr, int width = 320, int height = 240) {
  StereoFrame f;
  f.time_s = 1.0;
  f.left = cv::Mat(height, width, CV_8UC3, bgr);
  f.right = cv::Mat(height, width, CV_8UC3, bgr);
  f.left_info = camera("left", width, height);
  f.right_info = camera("right", width, height);
  f.baseline_m = 0.1;
  return f;
}

// A scene with texture and a few coloured patches seen with a disparity of 24 px.
StereoFrame textured_frame() {
  StereoFrame f = uniform_frame(cv::Scalar(110, 110, 110));
  cv::RNG rng(12345);
  cv::Mat noise(f.left.size(), CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(40));
  f.left += noise;
  f.right += noise;
  const struct {
    cv::Rect box;
    cv::Scalar bgr;
  } patches[] = {{{100, 80, 40, 30}, {20, 20, 230}},
                 {{200, 150, 30, 30}, {220, 40, 30}},
                 {{60, 170, 24, 40}, {30, 210, 40}}};
  for (const auto& p : patches) {
    f.left(p.box).setTo(p.bgr);
    f.right(p.box - cv::Point(24, 0)).setTo(p.bgr);
  }
  return f;
}

bool same_detections(const std::vector<Detection>& a, const std::vector<Detection>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].label != b[i].label || a[i].box_left != b[i].box_left ||
        a[i].box_right != b[i].box_right || (a[i].position - b[i].position).norm() > 1e-12 ||
        std::abs(a[i].confidence - b[i].confidence) > 1e-12) {
      return false;
    }
  }
  return true;
}

bool identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

TEST_P(PerceptionContract, EmptyFramesAreRefused) {
  Perception& perception = *subject_;
  StereoFrame f = uniform_frame(cv::Scalar::all(128));
  f.left = cv::Mat();
  EXPECT_THROW(perception.detect(f), std::invalid_argument) << "empty left image";
  f = uniform_frame(cv::Scalar::all(128));
  f.right = cv::Mat();
  EXPECT_THROW(perception.detect(f), std::invalid_argument) << "empty right image";
  EXPECT_THROW(perception.detect(StereoFrame{}), std::invalid_argument) << "default frame";
}

TEST_P(PerceptionContract, MismatchedFramesAreRefused) {
  Perception& perception = *subject_;
  StereoFrame f = uniform_frame(cv::Scalar::all(128));
  f.right = cv::Mat(120, 160, CV_8UC3, cv::Scalar::all(128));
  f.right_info = camera("right", 160, 120);
  EXPECT_THROW(perception.detect(f), std::invalid_argument) << "320x240 left, 160x120 right";
  f = uniform_frame(cv::Scalar::all(128));
  f.right = cv::Mat(240, 321, CV_8UC3, cv::Scalar::all(128));
  EXPECT_THROW(perception.detect(f), std::invalid_argument) << "one column more on the right";
}

TEST_P(PerceptionContract, UniformImagesShowNothing) {
  Perception& perception = *subject_;
  const cv::Scalar colours[] = {
      cv::Scalar::all(128),  cv::Scalar::all(0),    cv::Scalar::all(255),   cv::Scalar(0, 0, 255),
      cv::Scalar(0, 255, 0), cv::Scalar(255, 0, 0), cv::Scalar(0, 255, 255)};
  for (const auto& c : colours) {
    for (const cv::Size size : {cv::Size(320, 240), cv::Size(640, 480)}) {
      const auto found = perception.detect(uniform_frame(c, size.width, size.height));
      EXPECT_TRUE(found.empty()) << "uniform BGR (" << c[0] << ", " << c[1] << ", " << c[2]
                                 << ") at " << size.width << "x" << size.height << " gave "
                                 << found.size() << " detection(s), first '"
                                 << (found.empty() ? "" : found.front().label) << "'";
    }
  }
}

TEST_P(PerceptionContract, SameFrameGivesSameDetections) {
  const StereoFrame frame = textured_frame();
  const cv::Mat left = frame.left.clone(), right = frame.right.clone();
  const auto first = subject_->detect(frame);
  const auto again = subject_->detect(frame);
  EXPECT_TRUE(same_detections(first, again)) << "a second call on the same frame differs";
  EXPECT_TRUE(identical(frame.left, left) && identical(frame.right, right))
      << "detect() modified the frame it was given";
  const auto other = fresh();
  ASSERT_NE(other, nullptr);
  EXPECT_TRUE(same_detections(first, other->detect(frame)))
      << "another instance gives other detections for the same frame";
}

TEST_P(PerceptionContract, DetectionsAreWellFormed) {
  const StereoFrame frame = textured_frame();
  const cv::Rect image(0, 0, frame.left.cols, frame.left.rows);
  for (const Detection& d : subject_->detect(frame)) {
    EXPECT_FALSE(d.label.empty());
    EXPECT_GE(d.confidence, 0.0) << d.label;
    EXPECT_LE(d.confidence, 1.0) << d.label;
    EXPECT_TRUE(d.position.allFinite()) << d.label;
    EXPECT_EQ(d.box_left & image, d.box_left) << d.label << ": left box outside the image";
    EXPECT_EQ(d.box_right & image, d.box_right) << d.label << ": right box outside the image";
  }
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(PerceptionContract);
INSTANTIATE_TEST_SUITE_P(Contract, PerceptionContract,
                         ::testing::ValuesIn(subjects(sdk::Kind::Perception)),
                         detail::subject_test_name);

}  // namespace rhr::testing
