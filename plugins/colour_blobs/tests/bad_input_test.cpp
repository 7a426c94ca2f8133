// Bad input to colour_blobs (issue §7): malformed frames, colour files and catalogues give a
// clear error naming the field, or no detection; never a crash and never a NaN.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "ray_cast.hpp"
#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr_test/temp_dir.hpp"
#include "vision_under_test.hpp"

namespace {

using colour_blobs_test::cast_pair;
using colour_blobs_test::head_left;
using colour_blobs_test::head_right_in_left;
using colour_blobs_test::PerceptionUnderTest;
using rhr::sdk::StereoFrame;

const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

StereoFrame good_frame() {
  return cast_pair({{{1.0, 0.1, 0.4}, 0.05, cv::Vec3b(30, 30, 230)}}, head_left(),
                   head_right_in_left());
}

// The message of the invalid_argument `fn` throws, or "(nothing thrown)".
template <class Fn>
std::string refusal(Fn&& fn) {
  try {
    fn();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

void expect_well_formed(const std::vector<rhr::sdk::Detection>& found, const StereoFrame& f) {
  const cv::Rect image(0, 0, f.left.cols, f.left.rows);
  for (const auto& d : found) {
    EXPECT_TRUE(d.position_base.allFinite());
    EXPECT_TRUE(d.covariance.allFinite());
    EXPECT_TRUE(std::isfinite(d.distance_m) && std::isfinite(d.bearing_rad));
    EXPECT_GE(d.confidence, 0);
    EXPECT_LE(d.confidence, 1);
    EXPECT_EQ(d.box_left & image, d.box_left);
    EXPECT_EQ(d.box_right & image, d.box_right);
  }
}

TEST(BadFrames, AreRefusedNamingTheField) {
  PerceptionUnderTest vision;
  auto& p = *vision.perception;
  ASSERT_FALSE(p.detect(good_frame()).empty()) << "the good frame shows the ball";
  struct Case {
    const char* what;
    void (*spoil)(StereoFrame&);
    const char* field;
  };
  const Case cases[] = {
      {"empty left", [](StereoFrame& f) { f.left = cv::Mat(); }, "left"},
      {"empty right", [](StereoFrame& f) { f.right = cv::Mat(); }, "right"},
      {"smaller right",
       [](StereoFrame& f) { f.right = cv::Mat(120, 160, CV_8UC3, cv::Scalar::all(9)); }, "right"},
      {"grey left", [](StereoFrame& f) { f.left = cv::Mat(240, 320, CV_8UC1, cv::Scalar(1)); },
       "left: expected CV_8UC3"},
      {"16-bit right",
       [](StereoFrame& f) { f.right = cv::Mat(240, 320, CV_16UC3, cv::Scalar::all(1)); },
       "right: expected CV_8UC3"},
      {"info disagrees", [](StereoFrame& f) { f.left_info.width = 640; },
       "left_info: says 640x240"},
      {"zero focal length", [](StereoFrame& f) { f.right_info.fx = 0; }, "right_info: focal"},
      {"NaN focal length", [](StereoFrame& f) { f.left_info.fy = kNan; }, "left_info: focal"},
      {"NaN principal point", [](StereoFrame& f) { f.left_info.cx = kNan; },
       "left_info: the principal"},
      {"zero baseline", [](StereoFrame& f) { f.right_in_left = Eigen::Isometry3d::Identity(); },
       "right_in_left: the baseline"},
      {"infinite baseline", [](StereoFrame& f) { f.right_in_left.translation().y() = -kInf; },
       "right_in_left"},
      {"NaN extrinsics", [](StereoFrame& f) { f.right_in_left.linear()(0, 1) = kNan; },
       "right_in_left: not finite"},
      {"NaN camera pose", [](StereoFrame& f) { f.left_in_base.translation().z() = kNan; },
       "left_in_base: not finite"},
      {"NaN ground",
       [](StereoFrame& f) {
         f.ground.known = true;
         f.ground.base_height_m = kNan;
       },
       "ground"},
      {"NaN time", [](StereoFrame& f) { f.time_s = kNan; }, "time_s"},
  };
  for (const auto& c : cases) {
    StereoFrame f = good_frame();
    c.spoil(f);
    const std::string e = refusal([&] { p.detect(f); });
    EXPECT_TRUE(contains(e, c.field)) << c.what << ": " << e;
  }
  EXPECT_TRUE(contains(refusal([&] { p.detect(StereoFrame{}); }), "left"));
  // Still working after all that.
  EXPECT_FALSE(p.detect(good_frame()).empty());
}

TEST(BadFrames, SaturatedAndNoisyFramesGiveNoNaN) {
  PerceptionUnderTest vision;
  auto& p = *vision.perception;
  StereoFrame f = good_frame();
  for (const cv::Scalar& c : {cv::Scalar::all(255), cv::Scalar::all(0), cv::Scalar(0, 0, 255),
                              cv::Scalar(255, 0, 0), cv::Scalar(0, 255, 255)}) {
    f.left = cv::Mat(240, 320, CV_8UC3, c);
    f.right = cv::Mat(240, 320, CV_8UC3, c);
    EXPECT_TRUE(p.detect(f).empty()) << "uniform " << c;
  }
  cv::RNG rng(3);
  for (int i = 0; i < 5; ++i) {
    f.left.create(240, 320, CV_8UC3);
    f.right.create(240, 320, CV_8UC3);
    rng.fill(f.left, cv::RNG::UNIFORM, 0, 256);
    rng.fill(f.right, cv::RNG::UNIFORM, 0, 256);
    expect_well_formed(p.detect(f), f);
  }
  // The same image in both (zero disparity everywhere): nothing can be triangulated.
  f = good_frame();
  f.right = f.left.clone();
  expect_well_formed(p.detect(f), f);
}

TEST(BadColourFiles, AreRefusedAtConfigureNamingTheField) {
  rhr_test::TempDir dir("colour_blobs");
  const std::string head = "rhr_colours: 1\nclasses:\n";
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {head + "  - { name: red, saturation: [200, 100] }\n", "saturation: inverted range"},
      {head + "  - { name: red, value: [] }\n", "value: empty range"},
      {head + "  - { name: red, hue: [10, 10] }\n", "hue: empty hue range"},
      {head + "  - { name: red, hue: [0, 20], shade: 3 }\n", "unknown key 'shade'"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const auto file = dir.write("c" + std::to_string(i++) + ".yaml", c.text);
    rhr::sdk::Params p;
    p.set("colours", file.string());
    const std::string e = refusal([&] { PerceptionUnderTest v(p); });
    EXPECT_TRUE(contains(e, c.expect)) << e;
    EXPECT_TRUE(contains(e, file.string() + ":3:")) << "names the file and line: " << e;
  }
  rhr::sdk::Params missing;
  missing.set("colours", std::string("no/such/colours.yaml"));
  EXPECT_TRUE(contains(refusal([&] { PerceptionUnderTest v(missing); }), "colours:"));
  // Red through 0, written either way, finds the same ball.
  for (const char* red : {"[340, 20]", "[-20, 20]"}) {
    const auto file = dir.write(
        std::string("red") + (red[1] == '-' ? "b" : "a") + ".yaml",
        head + "  - { name: red, hue: " + red + ", saturation: [100, 255], value: [50, 255] }\n");
    rhr::sdk::Params p;
    p.set("colours", file.string());
    PerceptionUnderTest v(p);
    const auto found = v.perception->detect(good_frame());
    ASSERT_EQ(found.size(), 1u) << red;
    EXPECT_EQ(found[0].colour, "red");
  }
}

TEST(BadParameters, UnknownClassesAndResolutionsAreRefused) {
  rhr::sdk::Params p;
  p.set("classes", std::vector<std::string>{"red", "magenta"});
  const std::string e = refusal([&] { PerceptionUnderTest v(p); });
  EXPECT_TRUE(contains(e, "classes: unknown colour class 'magenta'")) << e;
  for (std::int64_t bits : {4, 9}) {
    rhr::sdk::Params q;
    q.set("lut_bits", bits);
    EXPECT_TRUE(contains(refusal([&] { PerceptionUnderTest v(q); }), "lut_bits")) << bits;
  }
}

TEST(BadCatalogues, EntriesThatCannotBeRecognisedAreReportedAndSkipped) {
  PerceptionUnderTest vision;
  auto& p = *vision.perception;
  rhr::sdk::CatalogueObject ok;
  ok.id = "ball";
  ok.colour = "red";
  ok.size = Eigen::Vector3d::Constant(0.1);
  auto no_colour = ok;
  no_colour.id = "ghost";
  no_colour.colour.clear();
  auto unknown = ok;
  unknown.id = "mauve_thing";
  unknown.colour = "mauve";
  auto bad_part = ok;
  bad_part.id = "odd";
  bad_part.part_colours = {"white", "ultraviolet"};
  auto nan_size = ok;
  nan_size.id = "nan";
  nan_size.size.x() = kNan;
  auto nameless = ok;
  nameless.id.clear();
  const auto problems = p.set_catalogue({ok, no_colour, unknown, bad_part, nan_size, nameless, ok});
  ASSERT_EQ(problems.size(), 6u);
  EXPECT_TRUE(contains(problems[0], "object 'ghost': colour: none given")) << problems[0];
  EXPECT_TRUE(contains(problems[1], "object 'mauve_thing': colour: unknown class 'mauve'"))
      << problems[1];
  EXPECT_TRUE(contains(problems[2], "part_colours: unknown class 'ultraviolet'")) << problems[2];
  EXPECT_TRUE(contains(problems[3], "object 'nan': size")) << problems[3];
  EXPECT_TRUE(contains(problems[4], "id is empty")) << problems[4];
  EXPECT_TRUE(contains(problems[5], "object 'ball': id: listed twice")) << problems[5];
  // The good entry is still recognised.
  const auto found = p.detect(good_frame());
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].object_id, "ball");
}

TEST(BadCatalogues, RecordsWithMalformedSizesNameTheAttribute) {
  rhr::sdk::ObjectRecord r;
  r.id = "cup";
  r.attributes = {{"colour", "red"}, {"size", "0.1 0.1 0.2"}, {"part_colours", "white, silver"}};
  const auto o = rhr::sdk::CatalogueObject::from_record(r);
  EXPECT_EQ(o.colour, "red");
  EXPECT_EQ(o.size, Eigen::Vector3d(0.1, 0.1, 0.2));
  EXPECT_EQ(o.part_colours, (std::vector<std::string>{"white", "silver"}));
  r.attributes["size"] = "0.05";
  EXPECT_EQ(rhr::sdk::CatalogueObject::from_record(r).size, Eigen::Vector3d::Constant(0.05));
  for (const char* bad : {"big", "0.1 0.2", "0.1 -0.2 0.3", "nan", "0.1 0.1 0.1 0.1", "1e999"}) {
    r.attributes["size"] = bad;
    const std::string e = refusal([&] { rhr::sdk::CatalogueObject::from_record(r); });
    EXPECT_TRUE(contains(e, "object 'cup': attribute size")) << bad << ": " << e;
  }
  r.attributes.erase("size");
  r.attributes.erase("colour");
  EXPECT_TRUE(rhr::sdk::CatalogueObject::from_record(r).colour.empty());
}

}  // namespace
