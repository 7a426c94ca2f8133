// The perception contract (perception.hpp, interface 2.0): malformed frames are refused
// naming the field, uniform images show nothing, detections are well formed and carry the
// frame's time, catalogue entries that cannot be recognised are reported, and the same
// frame always gives the same detections.

#include <cmath>
#include <limits>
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
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

StereoFrame uniform_frame(const cv::Scalar& bgr, int width = 320, int height = 240) {
  StereoFrame f;
  f.time_s = 1.0;
  f.left = cv::Mat(height, width, CV_8UC3, bgr);
  f.right = cv::Mat(height, width, CV_8UC3, bgr);
  f.left_info = camera("left", width, height);
  f.right_info = camera("right", width, height);
  f.right_in_left.translation() = Eigen::Vector3d(0, -0.1, 0);
  f.left_in_base.translation() = Eigen::Vector3d(0.05, 0.05, 0.4);
  f.ground.known = true;
  f.ground.base_height_m = 0.3;
  return f;
}

// A scene with texture and a few saturated patches seen with a disparity of 24 px.
StereoFrame textured_frame() {
  StereoFrame f = uniform_frame(cv::Scalar(110, 110, 110));
  f.time_s = 4.25;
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
    if (a[i].object_id != b[i].object_id || a[i].colour != b[i].colour ||
        a[i].box_left != b[i].box_left || a[i].box_right != b[i].box_right ||
        (a[i].position_base - b[i].position_base).norm() > 1e-12 ||
        (a[i].covariance - b[i].covariance).norm() > 1e-12 ||
        std::abs(a[i].confidence - b[i].confidence) > 1e-12) {
      return false;
    }
  }
  return true;
}

bool identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// The message of the std::invalid_argument that detect() throws, or why there is none.
std::string refusal(Perception& perception, const StereoFrame& frame) {
  try {
    perception.detect(frame);
  } catch (const std::invalid_argument& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("(threw another exception: ") + e.what() + ")";
  }
  return "(accepted)";
}

#define EXPECT_REFUSED_NAMING(frame, field)                                         \
  do {                                                                              \
    const std::string why = refusal(perception, frame);                             \
    EXPECT_NE(why.find(field), std::string::npos)                                   \
        << "expected std::invalid_argument naming '" << field << "', got: " << why; \
  } while (0)

TEST_P(PerceptionContract, EmptyFramesAreRefused) {
  Perception& perception = *subject_;
  StereoFrame f = uniform_frame(cv::Scalar::all(128));
  f.left = cv::Mat();
  EXPECT_REFUSED_NAMING(f, "left");
  f = uniform_frame(cv::Scalar::all(128));
  f.right = cv::Mat();
  EXPECT_REFUSED_NAMING(f, "right");
  EXPECT_THROW(perception.detect(StereoFrame{}), std::invalid_argument) << "default frame";
}

TEST_P(PerceptionContract, MismatchedFramesAreRefused) {
  Perception& perception = *subject_;
  StereoFrame f = uniform_frame(cv::Scalar::all(128));
  f.right = cv::Mat(120, 160, CV_8UC3, cv::Scalar::all(128));
  f.right_info = camera("right", 160, 120);
  EXPECT_REFUSED_NAMING(f, "right");
  f = uniform_frame(cv::Scalar::all(128));
  f.right = cv::Mat(240, 321, CV_8UC3, cv::Scalar::all(128));
  EXPECT_THROW(perception.detect(f), std::invalid_argument) << "one column more on the right";
  f = uniform_frame(cv::Scalar::all(128));
  f.left = cv::Mat(240, 320, CV_8UC1, cv::Scalar(128));
  EXPECT_REFUSED_NAMING(f, "left");
  f = uniform_frame(cv::Scalar::all(128));
  f.right = cv::Mat(240, 320, CV_16UC3, cv::Scalar::all(128));
  EXPECT_REFUSED_NAMING(f, "right");
  f = uniform_frame(cv::Scalar::all(128));
  f.left_info.width = 640;
  EXPECT_REFUSED_NAMING(f, "left_info");
}

TEST_P(PerceptionContract, BadGeometryIsRefused) {
  Perception& perception = *subject_;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  StereoFrame f = uniform_frame(cv::Scalar::all(128));
  f.right_in_left = Eigen::Isometry3d::Identity();
  EXPECT_REFUSED_NAMING(f, "right_in_left");
  f = uniform_frame(cv::Scalar::all(128));
  f.right_in_left.translation().y() = nan;
  EXPECT_REFUSED_NAMING(f, "right_in_left");
  f = uniform_frame(cv::Scalar::all(128));
  f.right_in_left.translation().y() = -std::numeric_limits<double>::infinity();
  EXPECT_REFUSED_NAMING(f, "right_in_left");
  f = uniform_frame(cv::Scalar::all(128));
  f.left_info.fx = 0;
  EXPECT_REFUSED_NAMING(f, "left_info");
  f = uniform_frame(cv::Scalar::all(128));
  f.right_info.fy = nan;
  EXPECT_REFUSED_NAMING(f, "right_info");
  f = uniform_frame(cv::Scalar::all(128));
  f.left_in_base.translation().x() = nan;
  EXPECT_REFUSED_NAMING(f, "left_in_base");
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
                                 << found.size() << " detection(s), first of colour '"
                                 << (found.empty() ? "" : found.front().colour) << "'";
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
    const std::string who = d.object_id.empty() ? "unmatched " + d.colour : d.object_id;
    EXPECT_FALSE(d.colour.empty()) << who;
    EXPECT_GE(d.confidence, 0.0) << who;
    EXPECT_LE(d.confidence, 1.0) << who;
    EXPECT_TRUE(d.position_base.allFinite()) << who;
    EXPECT_TRUE(d.covariance.allFinite()) << who;
    EXPECT_LT((d.covariance - d.covariance.transpose()).norm(), 1e-12) << who << ": asymmetric";
    EXPECT_GE(d.covariance.diagonal().minCoeff(), 0.0) << who;
    EXPECT_TRUE(std::isfinite(d.distance_m) && std::isfinite(d.bearing_rad)) << who;
    EXPECT_DOUBLE_EQ(d.time_s, frame.time_s) << who << ": not the frame's capture time";
    EXPECT_EQ(d.box_left & image, d.box_left) << who << ": left box outside the image";
    EXPECT_EQ(d.box_right & image, d.box_right) << who << ": right box outside the image";
  }
}

TEST_P(PerceptionContract, CatalogueEntriesThatCannotBeRecognisedAreReported) {
  sdk::CatalogueObject nameless_colour;
  nameless_colour.id = "contract_ghost";
  nameless_colour.size = Eigen::Vector3d::Constant(0.1);
  sdk::CatalogueObject odd = nameless_colour;
  odd.id = "contract_odd";
  odd.colour = "no_such_colour_class";
  std::vector<std::string> problems;
  ASSERT_NO_THROW(problems = subject_->set_catalogue({nameless_colour, odd}));
  ASSERT_EQ(problems.size(), 2u) << "one message per object that cannot be recognised";
  EXPECT_NE(problems[0].find("contract_ghost"), std::string::npos) << problems[0];
  EXPECT_NE(problems[0].find("colour"), std::string::npos) << problems[0];
  EXPECT_NE(problems[1].find("contract_odd"), std::string::npos) << problems[1];
  for (const Detection& d : subject_->detect(textured_frame())) {
    EXPECT_NE(d.object_id, "contract_ghost");
    EXPECT_NE(d.object_id, "contract_odd");
  }
  EXPECT_TRUE(subject_->set_catalogue({}).empty()) << "an empty catalogue is no problem";
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(PerceptionContract);
INSTANTIATE_TEST_SUITE_P(Contract, PerceptionContract,
                         ::testing::ValuesIn(subjects(sdk::Kind::Perception)),
                         detail::subject_test_name);

}  // namespace rhr::testing
