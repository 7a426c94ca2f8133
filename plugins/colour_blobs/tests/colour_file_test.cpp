// The colour file and the look-up table: what each shipped class admits, how ranges are
// written (red through 0 either way), every malformed file refused with its line, and the
// table agreeing with a direct HSV test of every colour up to its quantisation.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <string>

#include "colour_classes.hpp"
#include "colour_table.hpp"

namespace {

using rhr::plugins::colour_blobs::bgr_to_hsv;
using rhr::plugins::colour_blobs::ColourClass;
using rhr::plugins::colour_blobs::ColourError;
using rhr::plugins::colour_blobs::ColourTable;
using rhr::plugins::colour_blobs::parse_colour_text;
using rhr::plugins::colour_blobs::read_colour_file;
using rhr::plugins::colour_blobs::select_classes;

const std::string kColours = RHR_TEST_SOURCE_DIR "/config/colours.yaml";

std::string error_of(const std::string& text) {
  try {
    parse_colour_text(text, "test.yaml");
  } catch (const ColourError& e) {
    return e.what();
  }
  return "(no error)";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// The class name the table gives an RGB colour shaded by k, as the plant's renderer does.
std::string class_of(const ColourTable& t, int r, int g, int b, double k = 1.0) {
  const auto c = [k](int v) { return static_cast<std::uint8_t>(std::min(255.0, v * k)); };
  const std::uint8_t cls = t.classify(c(b), c(g), c(r));
  return cls ? t.classes()[cls - 1u].name : std::string("none");
}

TEST(ColourFile, TheShippedFileHasTheClassesTheIssueNames) {
  const auto classes = read_colour_file(kColours);
  std::vector<std::string> names;
  for (const auto& c : classes) names.push_back(c.name);
  for (const char* n : {"red", "orange", "yellow", "green", "blue", "white", "silver"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  }
}

TEST(ColourFile, EachClassCoversItsSaturatedColourLitAndShaded) {
  const ColourTable t(read_colour_file(kColours), 7);
  struct Case {
    const char* cls;
    int r, g, b;
  };
  // Saturated colours of each hue, and the scenes' own object colours.
  const Case cases[] = {{"red", 255, 0, 0},      {"red", 220, 40, 40},     {"orange", 255, 128, 0},
                        {"orange", 255, 165, 0}, {"yellow", 255, 255, 0},  {"yellow", 200, 180, 40},
                        {"green", 0, 255, 0},    {"green", 40, 200, 60},   {"blue", 0, 0, 255},
                        {"blue", 30, 60, 220},   {"silver", 200, 200, 210}};
  // The renderer's shading runs from 0.45 (faces turned from the light) to 1.
  for (const auto& c : cases) {
    for (double k : {1.0, 0.8, 0.6, 0.45}) {
      EXPECT_EQ(class_of(t, c.r, c.g, c.b, k), c.cls)
          << "RGB (" << c.r << ", " << c.g << ", " << c.b << ") shaded by " << k;
    }
  }
  for (double k : {1.0, 0.9}) EXPECT_EQ(class_of(t, 255, 255, 255, k), "white") << k;
  EXPECT_EQ(class_of(t, 230, 230, 240, 1.0), "white") << "the antenna's ball, lit";
}

TEST(ColourFile, TheScenesBackgroundsAreInNoClass) {
  const ColourTable t(read_colour_file(kColours), 7);
  struct Case {
    const char* what;
    int r, g, b;
  };
  const Case backgrounds[] = {
      {"Moon floor", 120, 120, 120},
      {"Moon sky", 12, 14, 18},
      {"crater floor", 66, 66, 66},
      {"crater wall", 42, 42, 42},
      {"left cliff", 95, 92, 90},
      {"right cliff", 90, 88, 86},
      {"end wall", 85, 85, 85},
      {"rock", 105, 100, 95},
      {"table rock", 110, 104, 98},
      {"lab floor", 150, 140, 130},
      {"lab table", 120, 80, 50},
      {"lab wall", 210, 210, 200},
      {"black", 0, 0, 0},
  };
  for (const auto& c : backgrounds) {
    for (double k : {1.0, 0.7, 0.45}) {
      EXPECT_EQ(class_of(t, c.r, c.g, c.b, k), "none") << c.what << " shaded by " << k;
    }
  }
}

TEST(ColourFile, RedThroughZeroMayBeWrittenEitherWay) {
  const auto a =
      parse_colour_text("rhr_colours: 1\nclasses:\n  - { name: red, hue: [340, 20] }\n", "a.yaml");
  const auto b =
      parse_colour_text("rhr_colours: 1\nclasses:\n  - { name: red, hue: [-20, 20] }\n", "b.yaml");
  for (const auto* set : {&a, &b}) {
    const ColourClass& red = set->front();
    EXPECT_DOUBLE_EQ(red.hue_lo_deg, 340);
    EXPECT_DOUBLE_EQ(red.hue_width_deg, 40);
    EXPECT_TRUE(red.contains(350, 200, 200));
    EXPECT_TRUE(red.contains(0, 200, 200));
    EXPECT_TRUE(red.contains(19.9, 200, 200));
    EXPECT_FALSE(red.contains(20, 200, 200)) << "hue ranges are half-open";
    EXPECT_FALSE(red.contains(180, 200, 200));
    EXPECT_FALSE(red.contains(339, 200, 200));
  }
  const auto any = parse_colour_text("rhr_colours: 1\nclasses:\n  - { name: w, hue: any }\n", "c");
  EXPECT_TRUE(any.front().contains(123, 0, 0));
}

TEST(ColourFile, MalformedFilesNameTheLineAndTheField) {
  const std::string head = "rhr_colours: 1\nclasses:\n";
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {head + "  - { name: red, saturation: [200, 100] }\n",
       "test.yaml:3:30: classes[0] (red).saturation: inverted range [200, 100]"},
      {head + "  - { name: red, value: [] }\n", "classes[0] (red).value: empty range"},
      {head + "  - { name: red, hue: [30, 30] }\n", "classes[0] (red).hue: empty hue range"},
      {head + "  - { name: red, hue: [0, 400] }\n", "hue bounds are degrees"},
      {head + "  - { name: red, hue: [0, 10, 20] }\n", "expected [lo, hi], found 3 numbers"},
      {head + "  - { name: red, saturation: [0, 300] }\n", "whole numbers in 0..255"},
      {head + "  - { name: red, saturation: [0, .nan] }\n", "must be finite"},
      {head + "  - { name: red, colour: [1, 2, 3] }\n",
       "test.yaml:3:18: classes[0]: unknown key 'colour'"},
      {head + "  - { name: Red }\n", "'Red' is not a class name"},
      {head + "  - { name: red }\n  - { name: red }\n", "class 'red' is defined twice"},
      {head + "  - { hue: [0, 10] }\n", "classes[0].name: missing"},
      {"rhr_colours: 2\nclasses: [{ name: red }]\n", "rhr_colours: unknown version"},
      {"classes: [{ name: red }]\n", "rhr_colours: missing"},
      {"rhr_colours: 1\nclasses: []\n", "classes: expected a non-empty list"},
      {"rhr_colours: 1\nclasses: [ { name: red\n", "test.yaml:3:1: not valid YAML"},
      {"- just\n- a list\n", "(file): expected a mapping"},
  };
  for (const auto& c : cases) {
    const std::string e = error_of(c.text);
    EXPECT_TRUE(contains(e, c.expect)) << "file:\n" << c.text << "error: " << e;
  }
  std::string many = head;
  for (int i = 0; i < 33; ++i) many += "  - { name: c" + std::to_string(i) + " }\n";
  EXPECT_TRUE(contains(error_of(many), "at most 32 classes")) << error_of(many);
  EXPECT_THROW(read_colour_file("/nonexistent/colours.yaml"), ColourError);
}

TEST(ColourFile, SelectingClassesNamesTheUnknownOne) {
  const auto all = read_colour_file(kColours);
  const auto three = select_classes(all, {"blue", "red", "green"}, "classes");
  ASSERT_EQ(three.size(), 3u);
  EXPECT_EQ(three[0].name, "blue");
  EXPECT_EQ(select_classes(all, {}, "classes").size(), all.size());
  try {
    select_classes(all, {"red", "purple"}, "classes");
    ADD_FAILURE() << "purple was accepted";
  } catch (const ColourError& e) {
    EXPECT_TRUE(contains(e.what(), "classes: unknown colour class 'purple'")) << e.what();
    EXPECT_TRUE(contains(e.what(), "silver")) << "lists the file's classes: " << e.what();
  }
  EXPECT_THROW(select_classes(all, {"red", "red"}, "classes"), ColourError);
}

TEST(ColourTable, ResolutionSetsMemoryAndIsBounded) {
  const auto classes = read_colour_file(kColours);
  for (int bits = 5; bits <= 8; ++bits) {
    const ColourTable t(classes, bits);
    EXPECT_EQ(t.memory_bytes(), std::size_t{1} << (3 * bits)) << bits;
  }
  EXPECT_THROW(ColourTable(classes, 4), std::invalid_argument);
  EXPECT_THROW(ColourTable(classes, 9), std::invalid_argument);
  EXPECT_THROW(ColourTable({}, 7), std::invalid_argument);
}

// At 8 bits the table is exact: every colour gets the class of its own HSV (the first
// class admitting it). At fewer bits only colours near a prism's boundary may differ.
TEST(ColourTable, AgreesWithTheHsvPrismsUpToItsQuantisation) {
  const auto classes = read_colour_file(kColours);
  const auto direct = [&](int b, int g, int r) {
    double h, s, v;
    bgr_to_hsv(b, g, r, h, s, v);
    for (std::size_t k = 0; k < classes.size(); ++k) {
      if (classes[k].contains(h, std::round(s), std::round(v))) return static_cast<int>(k + 1);
    }
    return 0;
  };
  for (int bits : {8, 7, 6, 5}) {
    const ColourTable t(classes, bits);
    long differ = 0, total = 0;
    for (int b = 0; b < 256; b += 3) {
      for (int g = 0; g < 256; g += 3) {
        for (int r = 0; r < 256; r += 3, ++total) {
          if (t.classify(static_cast<std::uint8_t>(b), static_cast<std::uint8_t>(g),
                         static_cast<std::uint8_t>(r)) != direct(b, g, r)) {
            ++differ;
          }
        }
      }
    }
    const double fraction = static_cast<double>(differ) / static_cast<double>(total);
    if (bits == 8) {
      EXPECT_LT(fraction, 1e-3) << "hue bins are a quarter degree: " << differ << " differ";
    } else {
      EXPECT_LT(fraction, 0.01 * (9 - bits)) << bits << " bits: " << differ << " of " << total;
    }
  }
}

TEST(ColourTable, HsvMatchesOpenCv) {
  // OpenCV's 8-bit BGR→HSV rounds hue/2, saturation and value; ours does not round.
  cv::Mat bgr(1, 4096, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(bgr, cv::RNG::UNIFORM, 0, 256);
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  for (int i = 0; i < bgr.cols; ++i) {
    const auto p = bgr.at<cv::Vec3b>(0, i);
    const auto q = hsv.at<cv::Vec3b>(0, i);
    double h, s, v;
    bgr_to_hsv(p[0], p[1], p[2], h, s, v);
    EXPECT_NEAR(v, q[2], 0.5) << i;
    EXPECT_NEAR(s, q[1], 1.0) << i;
    if (s > 8) {
      double dh = std::abs(h / 2 - q[0]);
      dh = std::min(dh, 180 - dh);
      EXPECT_LE(dh, 1.0) << "pixel " << i << " hue " << h << " vs OpenCV " << int(q[0]);
    }
  }
}

}  // namespace
