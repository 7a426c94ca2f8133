// Perception: colour_blobs' segmentation (BGR → classes → runs → blobs) of the 320x240 Moon
// frame the simbody plant renders from the start pose, beside OpenCV's cvtColor + 3 ×
// inRange + connectedComponentsWithStats (peers/opencv_segmentation.cpp) on the same frame
// with the same three classes (the peer's own HSV bounds); how many pixels the two label
// alike, at each table resolution; the table's build time and memory; and the whole
// pipeline (both images, stereo, recognition) per stereo pair.
//   rhr_bench_perception [--peer PATH]
#include <opencv2/imgproc.hpp>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "bench_report.hpp"
#include "colour_classes.hpp"
#include "colour_table.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/scene_objects.hpp"
#include "rhr/sdk/stereo_capture.hpp"
#include "segmentation.hpp"

namespace {

namespace cb = rhr::plugins::colour_blobs;

// The peer's three classes, OpenCV HSV (hue 0..180), inclusive bounds.
struct CvRange {
  const char* name;
  int lo[3], hi[3];
};
constexpr CvRange kRanges[] = {{"red", {0, 120, 80}, {10, 255, 255}},
                               {"green", {50, 120, 80}, {70, 255, 255}},
                               {"blue", {110, 120, 80}, {130, 255, 255}}};

// The same prisms in colour-file terms: an OpenCV hue h holds degrees [2h − 1, 2h + 1)
// (OpenCV rounds degrees / 2; 359.x becomes 180, not 0).
std::string colour_text() {
  std::string t = "rhr_colours: 1\nclasses:\n";
  for (const auto& r : kRanges) {
    t += "  - { name: " + std::string(r.name) + ", hue: [" +
         std::to_string(std::max(0, 2 * r.lo[0] - 1)) + ", " + std::to_string(2 * r.hi[0] + 1) +
         "], saturation: [" + std::to_string(r.lo[1]) + ", " + std::to_string(r.hi[1]) +
         "], value: [" + std::to_string(r.lo[2]) + ", " + std::to_string(r.hi[2]) + "] }\n";
  }
  return t;
}

std::string peer_ranges() {
  std::string s;
  for (const auto& r : kRanges) {
    if (!s.empty()) s += ';';
    s += std::to_string(r.lo[0]) + "," + std::to_string(r.lo[1]) + "," + std::to_string(r.lo[2]) +
         "," + std::to_string(r.hi[0]) + "," + std::to_string(r.hi[1]) + "," +
         std::to_string(r.hi[2]);
  }
  return s;
}

void write_ppm(const std::filesystem::path& path, const cv::Mat& bgr) {
  std::ofstream out(path, std::ios::binary);
  out << "P6\n" << bgr.cols << ' ' << bgr.rows << "\n255\n";
  for (int v = 0; v < bgr.rows; ++v) {
    for (int u = 0; u < bgr.cols; ++u) {
      const auto& p = bgr.at<cv::Vec3b>(v, u);
      const char rgb[3] = {static_cast<char>(p[2]), static_cast<char>(p[1]),
                           static_cast<char>(p[0])};
      out.write(rgb, 3);
    }
  }
}

// Runs the peer and returns the number after "key": in its output, or NaN.
double peer_figure(const std::string& command, const std::string& key) {
  FILE* p = ::popen(command.c_str(), "r");
  if (!p) return std::nan("");
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  ::pclose(p);
  const auto at = out.rfind("\"" + key + "\":");
  if (at == std::string::npos) return std::nan("");
  return std::strtod(out.c_str() + at + key.size() + 3, nullptr);
}

// OpenCV's label of every pixel: the first of the three ranges that admits it, 1-based.
cv::Mat opencv_labels(const cv::Mat& bgr) {
  cv::Mat hsv, mask;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  cv::Mat labels(bgr.size(), CV_8UC1, cv::Scalar(0));
  for (int k = 2; k >= 0; --k) {
    const auto& r = kRanges[k];
    cv::inRange(hsv, cv::Scalar(r.lo[0], r.lo[1], r.lo[2]), cv::Scalar(r.hi[0], r.hi[1], r.hi[2]),
                mask);
    labels.setTo(k + 1, mask);
  }
  return labels;
}

}  // namespace

int main(int argc, char** argv) {
  std::string peer = RHR_BENCH_SEGMENTATION_PEER;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--peer") == 0) peer = argv[i + 1];
  }
  // The Moon start pose: the plant settled standing for 0.5 s.
  rhr::core::SearchPath path;
  path.add(RHR_PLUGIN_DIR, "bench");
  rhr::core::PluginLoader loader(rhr::core::PluginCatalog::discover(path));
  auto plant_handle = loader.create("simbody", rhr::sdk::Kind::Plant);
  auto* plant = plant_handle.as<rhr::sdk::Plant>();
  rhr::sdk::ComponentContext ctx;
  ctx.role = "bench";
  ctx.name = "plant";
  ctx.base_dir = RHR_SOURCE_DIR "/models";
  rhr::sdk::Params params;
  params.set("scene", std::string("scenes/moon.yaml"));
  params.apply_defaults(plant_handle.info().parameters);
  plant->configure(ctx, params);
  for (int i = 0; i < 250; ++i) plant->step(0.002);
  const auto model = rhr::sdk::RobotModel::from_urdf_string(plant->robot_description(), "robot");
  const auto pair = rhr::sdk::find_stereo_pair(plant->cameras(), model, plant->joint_names(),
                                               plant->sensors().encoders);
  const rhr::sdk::StereoFrame frame = rhr::sdk::capture_stereo_frame(*plant, model, pair);
  const cv::Mat& image = frame.left;

  const auto frame_file = std::filesystem::temp_directory_path() /
                          ("rhr_bench_moon_" + std::to_string(::getpid()) + ".ppm");
  write_ppm(frame_file, image);
  const double peer_fps = peer_figure(
      "'" + peer + "' --frame '" + frame_file.string() + "' --ranges '" + peer_ranges() + "'",
      "frames_per_s");
  std::filesystem::remove(frame_file);
  const std::string peer_name = "opencv-seg (cvtColor + 3 inRange + connectedComponentsWithStats)";
  rhr::bench::emit("perception_segmentation_moon_320x240_3classes_peer", "frames_per_s",
                   std::isfinite(peer_fps) ? peer_fps : 0.0, "frames/s", peer_name + " itself", 0);

  const auto classes = cb::parse_colour_text(colour_text(), "bench classes");
  const cv::Mat theirs = opencv_labels(image);
  // Every colour equally likely: where the table's quantisation shows.
  cv::Mat noise(480, 640, CV_8UC3);
  cv::RNG(11).fill(noise, cv::RNG::UNIFORM, 0, 256);
  const cv::Mat theirs_noise = opencv_labels(noise);
  cb::Segmentation seg;
  for (int bits = 8; bits >= 5; --bits) {
    std::unique_ptr<cb::ColourTable> table;
    const double build_s = rhr::bench::median_seconds(
        [&] { table = std::make_unique<cb::ColourTable>(classes, bits); }, 3);
    const std::string b = std::to_string(bits) + "bit";
    rhr::bench::emit("perception_lut_build_" + b, "build_time", build_s * 1e3, "ms", "none", 0);
    rhr::bench::emit("perception_lut_build_" + b, "memory", table->memory_bytes() / 1024.0, "KiB",
                     "none", 0);
    // Timed as the peer times itself: one run of 3,000 frames, total time.
    constexpr int kFrames = 3000;
    const double run_s = rhr::bench::median_seconds(
        [&] {
          for (int i = 0; i < kFrames; ++i) cb::segment(image, *table, 20, seg);
        },
        1);
    rhr::bench::emit("perception_segmentation_moon_320x240_3classes_" + b, "frames_per_s",
                     kFrames / run_s, "frames/s", peer_name, peer_fps);
    // Labels: every pixel, and the pixels either labels coloured.
    const cv::Mat ours = cb::classify_image(image, *table);
    const double all = static_cast<double>(image.total());
    const double differ = cv::countNonZero(ours != theirs);
    const double coloured = cv::countNonZero((ours > 0) | (theirs > 0));
    rhr::bench::emit("perception_labels_moon_" + b, "agreement", 100.0 * (1 - differ / all), "%",
                     "opencv cvtColor + inRange", 0);
    rhr::bench::emit("perception_labels_moon_" + b, "agreement_on_coloured",
                     coloured > 0 ? 100.0 * (1 - differ / coloured) : 100.0, "%",
                     "opencv cvtColor + inRange", 0);
    const double noise_differ = cv::countNonZero(cb::classify_image(noise, *table) != theirs_noise);
    rhr::bench::emit("perception_labels_uniform_random_bgr_" + b, "agreement",
                     100.0 * (1 - noise_differ / static_cast<double>(noise.total())), "%",
                     "opencv cvtColor + inRange", 0);
  }

  // The whole pipeline on the stereo pair, with the shipped colour file and the scene's
  // objects as the catalogue.
  auto vision_handle = loader.create("colour_blobs", rhr::sdk::Kind::Perception);
  auto* vision = vision_handle.as<rhr::sdk::Perception>();
  rhr::sdk::Params vp;
  vp.apply_defaults(vision_handle.info().parameters);
  ctx.name = "vision";
  ctx.base_dir = RHR_SOURCE_DIR;
  vision->configure(ctx, vp);
  std::vector<rhr::sdk::CatalogueObject> catalogue;
  for (const auto& o : rhr::sdk::read_scene_objects(RHR_SOURCE_DIR "/models/scenes/moon.yaml")) {
    if (o.dynamic) catalogue.push_back(rhr::sdk::CatalogueObject::from_record(o.record));
  }
  vision->set_catalogue(catalogue);
  std::size_t detections = 0;
  constexpr int kPairs = 100;
  const double pairs_s = rhr::bench::median_seconds(
      [&] {
        for (int i = 0; i < kPairs; ++i) detections = vision->detect(frame).size();
      },
      9);
  rhr::bench::emit("perception_pipeline_moon_stereo_7classes", "pairs_per_s", kPairs / pairs_s,
                   "pairs/s", "opencv-seg per image, x2 images", peer_fps / 2);
  rhr::bench::emit("perception_pipeline_moon_stereo_7classes", "time_per_pair",
                   1e6 * pairs_s / kPairs, "us", "none", 0);
  rhr::bench::emit("perception_pipeline_moon_stereo_7classes", "detections",
                   static_cast<double>(detections), "count", "none", 0);
  return 0;
}
