// The perception contract (perception.hpp, interface 2.0): a catalogued object rendered
// into a synthetic rectified pair at a known place is found there, named, and nothing
// else is given its name; malformed frames are refused naming the field, uniform images
// show nothing, detections are well formed and carry the frame's time, catalogue entries
// that cannot be recognised are reported, and the same frame always gives the same
// detections.

#include <Eigen/Geometry>
#include <algorithm>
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

// --- A catalogued object at a known place ------------------------------------------------

// The object every perception is asked to find: a red cube of 10 cm ("red" is a colour
// class of every colour-based perception; its pure BGR (0, 0, 255) is red in any HSV cut).
constexpr double kCubeM = 0.10;
sdk::CatalogueObject contract_cube() {
  sdk::CatalogueObject o;
  o.id = "contract_cube";
  o.name = "contract cube";
  o.colour = "red";
  o.size = Eigen::Vector3d::Constant(kCubeM);
  o.shape = "box";
  return o;
}

// Paints the face of a cube of side `side` whose centre is at `centre` (camera frame of
// `info`), facing the camera, as the camera sees it; pixel i's centre is at coordinate i.
void paint_face(cv::Mat& image, const sdk::CameraInfo& info, const Eigen::Vector3d& centre,
                double side, const cv::Scalar& bgr) {
  // Camera frame: optical axis +x, image right -y, image down -z.
  const double u0 = info.cx - info.fx * (centre.y() + side / 2) / centre.x();
  const double u1 = info.cx - info.fx * (centre.y() - side / 2) / centre.x();
  const double v0 = info.cy - info.fy * (centre.z() + side / 2) / centre.x();
  const double v1 = info.cy - info.fy * (centre.z() - side / 2) / centre.x();
  const int c0 = std::max(0, static_cast<int>(std::ceil(u0)));
  const int c1 = std::min(image.cols - 1, static_cast<int>(std::floor(u1)));
  const int r0 = std::max(0, static_cast<int>(std::ceil(v0)));
  const int r1 = std::min(image.rows - 1, static_cast<int>(std::floor(v1)));
  if (c1 >= c0 && r1 >= r0) image(cv::Rect(c0, r0, c1 - c0 + 1, r1 - r0 + 1)).setTo(bgr);
}

// A rectified 640x480 pair with a 10 cm baseline, the left camera at `left_in_base`, a
// textured grey background (at infinity: the same in both images), the contract cube
// with its visible face centred at `cube_base` and, when `distractor` is set, a larger
// blue cube (no catalogued colour) at `distractor_base`.
StereoFrame cube_frame(const Eigen::Isometry3d& left_in_base, const Eigen::Vector3d& cube_base,
                       bool distractor = false,
                       const Eigen::Vector3d& distractor_base = Eigen::Vector3d::Zero()) {
  StereoFrame f = uniform_frame(cv::Scalar(110, 110, 110), 640, 480);
  f.time_s = 7.5;
  f.left_in_base = left_in_base;
  cv::RNG rng(777);
  cv::Mat noise(f.left.size(), CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(30));
  f.left += noise;
  f.right += noise;
  const Eigen::Isometry3d base_to_left = left_in_base.inverse();
  const Eigen::Isometry3d base_to_right = (left_in_base * f.right_in_left).inverse();
  if (distractor) {
    paint_face(f.left, f.left_info, base_to_left * distractor_base, 2 * kCubeM,
               cv::Scalar(255, 0, 0));
    paint_face(f.right, f.right_info, base_to_right * distractor_base, 2 * kCubeM,
               cv::Scalar(255, 0, 0));
  }
  paint_face(f.left, f.left_info, base_to_left * cube_base, kCubeM, cv::Scalar(0, 0, 255));
  paint_face(f.right, f.right_info, base_to_right * cube_base, kCubeM, cv::Scalar(0, 0, 255));
  return f;
}

// The left camera looking ahead from 40 cm above the base origin, pitched down by `pitch`
// and turned left by `yaw` (radians).
Eigen::Isometry3d head(double pitch, double yaw) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.05, 0.05, 0.4);
  pose.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
  return pose;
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

// The job itself: a catalogued object is found where it is. The tolerance is 2 cm plus 5 %
// of the range: a pixel of disparity at 2 m is 7 cm here, so a perception is allowed about
// a pixel; depth x 10, a depth of the wrong sign or positions left in the camera frame are
// metres off.
TEST_P(PerceptionContract, ACataloguedObjectIsFoundWhereItIs) {
  Perception& perception = *subject_;
  const auto problems = perception.set_catalogue({contract_cube()});
  ASSERT_TRUE(problems.empty()) << problems.front();
  struct Case {
    const char* what;
    Eigen::Isometry3d head;
    Eigen::Vector3d cube;
  };
  const Case cases[] = {
      {"ahead, 1.5 m", head(0.0, 0.0), {1.55, 0.05, 0.3}},
      {"left, 1 m, camera pitched down", head(0.35, 0.0), {1.0, 0.3, 0.05}},
      {"right, 2 m, camera turned right", head(0.1, -0.3), {1.9, -0.5, 0.2}},
      {"near, 0.7 m", head(0.2, 0.0), {0.72, 0.05, 0.25}},
  };
  for (const Case& c : cases) {
    const StereoFrame frame = cube_frame(c.head, c.cube);
    const auto found = perception.detect(frame);
    const Detection* cube = nullptr;
    int named = 0;
    for (const Detection& d : found) {
      if (d.object_id == "contract_cube") {
        cube = &d;
        ++named;
      }
    }
    ASSERT_NE(cube, nullptr) << c.what << ": the catalogued cube was not found (" << found.size()
                             << " detection(s), none named contract_cube)";
    EXPECT_EQ(named, 1) << c.what << ": one cube, one detection named for it";
    const double range = (c.cube - c.head.translation()).norm();
    const double error = (cube->position_base - c.cube).norm();
    // In --gtest_output's report: how far off each case is, against its tolerance.
    RecordProperty(std::string("error_m: ") + c.what, std::to_string(error));
    EXPECT_LE(error, 0.02 + 0.05 * range)
        << c.what << ": found at (" << cube->position_base.transpose() << ") in the base frame, "
        << error << " m from where it is (" << c.cube.transpose() << ")";
    EXPECT_NEAR(cube->distance_m, std::hypot(cube->position_base.x(), cube->position_base.y()),
                1e-6)
        << c.what << ": distance_m is the horizontal distance from the base origin";
    EXPECT_NEAR(cube->bearing_rad, std::atan2(cube->position_base.y(), cube->position_base.x()),
                1e-6)
        << c.what << ": bearing_rad is atan2(y, x) in the base frame";
    EXPECT_EQ(cube->colour, "red") << c.what;
    EXPECT_DOUBLE_EQ(cube->time_s, frame.time_s) << c.what;
    // The box holds the face's centre as each camera sees it.
    const Eigen::Vector3d in_left = c.head.inverse() * c.cube;
    const cv::Point centre(
        static_cast<int>(
            std::lround(frame.left_info.cx - frame.left_info.fx * in_left.y() / in_left.x())),
        static_cast<int>(
            std::lround(frame.left_info.cy - frame.left_info.fy * in_left.z() / in_left.x())));
    EXPECT_TRUE(cube->box_left.contains(centre))
        << c.what << ": the left box does not hold the cube's image at " << centre;
  }
}

// Another colour's object is not the catalogued one, even when it is larger and nearer.
TEST_P(PerceptionContract, AnObjectOfAnotherColourIsNotTakenForTheCatalogued) {
  Perception& perception = *subject_;
  ASSERT_TRUE(perception.set_catalogue({contract_cube()}).empty());
  const Eigen::Vector3d cube(1.6, -0.25, 0.25), blue(1.1, 0.2, 0.25);
  const StereoFrame frame = cube_frame(head(0.1, 0.0), cube, true, blue);
  const auto found = perception.detect(frame);
  int named = 0;
  for (const Detection& d : found) {
    if (d.object_id != "contract_cube") continue;
    ++named;
    EXPECT_LE((d.position_base - cube).norm(), 0.02 + 0.05 * 1.6)
        << "the detection named contract_cube is at (" << d.position_base.transpose()
        << "), not at the red cube (" << cube.transpose() << ")";
    EXPECT_EQ(d.colour, "red");
  }
  EXPECT_EQ(named, 1) << "exactly one detection is named for the one red cube";
}

// The cube seen with the images swapped would lie behind the cameras: it is not reported
// in front of them.
TEST_P(PerceptionContract, SwappedImagesDoNotPutTheObjectInFront) {
  Perception& perception = *subject_;
  ASSERT_TRUE(perception.set_catalogue({contract_cube()}).empty());
  const Eigen::Vector3d cube(1.55, 0.05, 0.3);
  StereoFrame frame = cube_frame(head(0.0, 0.0), cube);
  std::swap(frame.left, frame.right);
  for (const Detection& d : perception.detect(frame)) {
    if (d.object_id != "contract_cube") continue;
    EXPECT_GT((d.position_base - cube).norm(), 0.5)
        << "with left and right swapped the cube was still found in front, at ("
        << d.position_base.transpose() << "): the images' roles are not checked";
  }
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(PerceptionContract);
INSTANTIATE_TEST_SUITE_P(Contract, PerceptionContract,
                         ::testing::ValuesIn(subjects(sdk::Kind::Perception)),
                         detail::subject_test_name);

}  // namespace rhr::testing
