// The video link (docs/rcp.md, "Video"): its messages, read back exactly and refused with
// the field named when malformed, and the graph's `video:` keys with their checks.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rhr/core/graph/graph.hpp"
#include "video_link.hpp"

namespace {

namespace video = rhr::core::video;

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(VideoLink, RequestsReadBack) {
  rhr::sdk::VideoSettings s;
  s.rate_hz = 12.5;
  s.encoding = "png";
  s.quality = 40;
  EXPECT_EQ(video::format_request(s), "VIDEO 12.500 png 40");
  EXPECT_EQ(video::parse_request(video::format_request(s)), s);
  EXPECT_EQ(video::format_request(std::nullopt), "VIDEO OFF");
  EXPECT_EQ(video::parse_request("VIDEO OFF"), std::nullopt);
}

TEST(VideoLink, BadRequestsNameTheField) {
  EXPECT_TRUE(contains(error_of([] { video::parse_request("VIDEO 0 jpeg 50"); }), "rate_hz"));
  EXPECT_TRUE(contains(error_of([] { video::parse_request("VIDEO -1 jpeg 50"); }), "rate_hz"));
  EXPECT_TRUE(contains(error_of([] { video::parse_request("VIDEO nan jpeg 50"); }), "rate_hz"));
  EXPECT_TRUE(contains(error_of([] { video::parse_request("VIDEO 61 jpeg 50"); }), "rate_hz"));
  EXPECT_TRUE(contains(error_of([] { video::parse_request("VIDEO 10 gif 50"); }), "encoding"));
  EXPECT_TRUE(contains(error_of([] { video::parse_request("VIDEO 10 jpeg 0"); }), "quality"));
  EXPECT_TRUE(contains(error_of([] { video::parse_request("VIDEO 10 jpeg 50.5"); }), "quality"));
  EXPECT_TRUE(contains(error_of([] { video::parse_request("VIDEO 10 jpeg 50 x"); }), "unexpected"));
  EXPECT_TRUE(contains(error_of([] { video::parse_request("PLAY"); }), "expected 'VIDEO"));
  EXPECT_TRUE(contains(error_of([] { video::parse_request(std::string(300, 'V')); }), "at most"));
}

TEST(VideoLink, FramesCarryStampsDetectionsAndBytes) {
  rhr::sdk::VideoFrame f;
  f.camera = "left";
  f.encoding = "jpeg";
  f.data = std::string("\xff\xd8\n\n\x00 binary \xff\xd9", 15);
  f.width = 320;
  f.height = 240;
  f.sequence = 42;
  f.capture_s = 12.345678;
  f.encode_s = 0.0021;
  f.capture_unix_s = 1797465600.125;
  f.detections.push_back({"antenna", "blue", 150, 60, 12, 40, 1.6, -0.15, 0.93});
  f.detections.push_back({"", "yellow", 0, 0, 3, 3, 11.2, 0.0, 0.5});
  const auto g = video::parse_frame(video::format_frame(f));
  EXPECT_EQ(g.camera, "left");
  EXPECT_EQ(g.encoding, "jpeg");
  EXPECT_EQ(g.data, f.data) << "image bytes with line breaks inside come back whole";
  EXPECT_EQ(g.width, 320);
  EXPECT_EQ(g.height, 240);
  EXPECT_EQ(g.sequence, 42u);
  EXPECT_DOUBLE_EQ(g.capture_s, 12.345678);
  EXPECT_DOUBLE_EQ(g.encode_s, 0.0021);
  EXPECT_DOUBLE_EQ(g.capture_unix_s, 1797465600.125);
  ASSERT_EQ(g.detections.size(), 2u);
  EXPECT_EQ(g.detections[0].object_id, "antenna");
  EXPECT_EQ(g.detections[0].x, 150);
  EXPECT_EQ(g.detections[0].height, 40);
  EXPECT_NEAR(g.detections[0].bearing_rad, -0.15, 1e-9);
  EXPECT_EQ(g.detections[1].object_id, "") << "an unknown blob has no id";
  EXPECT_EQ(g.detections[1].colour, "yellow");
}

TEST(VideoLink, MalformedFramesAreRefusedWithWhy) {
  EXPECT_TRUE(contains(error_of([] { video::parse_frame(""); }), "no frame header"));
  EXPECT_TRUE(contains(error_of([] { video::parse_frame("JUNK 1 left jpeg 1 1 0 0 0 0\nx"); }),
                       "not a FRAME"));
  EXPECT_TRUE(
      contains(error_of([] { video::parse_frame("FRAME 1 left jpeg 0 1 0 0 0 0\nx"); }), "width"));
  EXPECT_TRUE(contains(error_of([] { video::parse_frame("FRAME 1 left jpeg 1 1 inf 0 0 0\nx"); }),
                       "capture_s"));
  EXPECT_TRUE(contains(error_of([] {
                         video::parse_frame(
                             "FRAME 1 left jpeg 1 1 0 0 0 2\nDETECTION a b 1 1 1 1 1 1 1\nx");
                       }),
                       "detection"));
  EXPECT_TRUE(contains(error_of([] { video::parse_frame("FRAME 1 left jpeg 1 1 0 0 0 0\n"); }),
                       "no image bytes"));
  EXPECT_TRUE(contains(error_of([] { video::parse_frame("FRAME 1 left jpeg 1 1 0 0 0 99999\nx"); }),
                       "detections"));
}

std::string graph_with(const std::string& robot_serves, const std::string& op_connects,
                       const std::string& robot_extra = "      perception: { plugin: eyes }\n") {
  return "rhr: 1\nname: v\nlinks:\n  rcp: { plugin: inproc }\n  cams: { plugin: inproc }\n"
         "roles:\n  robot:\n    kind: robot\n    components:\n      plant: { plugin: kinematic "
         "}\n" +
         robot_extra + "    serves: " + robot_serves +
         "\n  operator:\n    kind: operator\n    connects: " + op_connects +
         "\n    components:\n      console: { plugin: web_console }\n";
}

std::string errors(const std::string& text) {
  try {
    rhr::core::parse_graph_text(text, "v.yaml");
  } catch (const rhr::core::GraphError& e) {
    return e.what();
  }
  return "";
}

TEST(VideoLinkGraph, ServesAndConnectsVideoBesideRcp) {
  const auto g = rhr::core::parse_graph_text(
      graph_with("{ rcp: rcp, video: cams }", "{ rcp: rcp, video: cams }"), "v.yaml");
  EXPECT_EQ(g.role("robot")->serves_video, "cams");
  EXPECT_EQ(g.role("operator")->connects_video, "cams");
  EXPECT_EQ(g.role("operator")->connects_rcp, "rcp");
}

TEST(VideoLinkGraph, BadVideoEntriesAreNamed) {
  EXPECT_TRUE(contains(errors(graph_with("{ rcp: rcp, video: cams }", "{ rcp: rcp }", "")),
                       "serving video needs a perception component"));
  EXPECT_TRUE(contains(errors(graph_with("{ rcp: rcp, video: rcp }", "{ rcp: rcp }")),
                       "the video link must be another link"));
  EXPECT_TRUE(contains(errors(graph_with("{ video: cams }", "{ rcp: rcp }")), "add 'rcp:'"));
  EXPECT_TRUE(contains(errors(graph_with("{ rcp: rcp }", "{ rcp: rcp, video: cams }")),
                       "no robot role serves video on link 'cams'"));
  EXPECT_TRUE(
      contains(errors(graph_with("{ rcp: rcp, video: nowhere }", "{ rcp: rcp }")), "nowhere"));
  EXPECT_TRUE(contains(errors(graph_with("{ rcp: rcp, vidoe: cams }", "{ rcp: rcp }")), "vidoe"));
}

}  // namespace
