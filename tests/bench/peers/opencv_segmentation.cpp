// Benchmark peer: OpenCV's colour segmentation of one 320x240 frame, the work a perception
// component does per camera image: BGR to HSV, then for each of three colours inRange and
// connectedComponentsWithStats. By default the frame holds a red and a blue square and a
// green disc on grey, with noise; --frame segments another (a binary PPM, P6, 8-bit), and
// --ranges sets the three colours as OpenCV HSV bounds "hlo,slo,vlo,hhi,shi,vhi;...". The
// frame is segmented 3,000 times.
//   rhr_peer_opencv_segmentation [--frame FILE.ppm] [--ranges R;G;B]
// Prints one JSON line: {"peer":"opencv-seg","frames_per_s","us_per_frame","blobs_per_frame"}.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

namespace {

constexpr int kFrames = 3000;

struct HsvRange {
  cv::Scalar low, high;
};

// OpenCV's hue runs 0..180: red near 0, green near 60, blue near 120.
std::array<HsvRange, 3> kColours = {{{{0, 120, 80}, {10, 255, 255}},
                                     {{50, 120, 80}, {70, 255, 255}},
                                     {{110, 120, 80}, {130, 255, 255}}}};

// A binary PPM (P6, maxval 255) as a BGR image; empty when the file is not one.
cv::Mat read_ppm(const char* path) {
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  int width = 0, height = 0, maxval = 0;
  in >> magic >> width >> height >> maxval;
  in.get();
  if (!in || magic != "P6" || maxval != 255 || width <= 0 || height <= 0) return {};
  cv::Mat rgb(height, width, CV_8UC3);
  in.read(reinterpret_cast<char*>(rgb.data), static_cast<std::streamsize>(rgb.total() * 3));
  if (!in) return {};
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

bool parse_ranges(const char* text) {
  std::stringstream ss(text);
  std::string one;
  for (auto& colour : kColours) {
    if (!std::getline(ss, one, ';')) return false;
    double v[6];
    if (std::sscanf(one.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4],
                    &v[5]) != 6) {
      return false;
    }
    colour = {{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
  }
  return true;
}

cv::Mat noisy_scene() {
  cv::Mat frame(240, 320, CV_8UC3, cv::Scalar(128, 128, 128));
  cv::rectangle(frame, cv::Point(40, 60), cv::Point(90, 120), cv::Scalar(0, 0, 255), cv::FILLED);
  cv::circle(frame, cv::Point(200, 150), 25, cv::Scalar(0, 255, 0), cv::FILLED);
  cv::rectangle(frame, cv::Point(250, 30), cv::Point(300, 80), cv::Scalar(255, 0, 0), cv::FILLED);
  // Drawn from N(0, 8) into 8-bit pixels, where negative draws become 0: the noise only
  // brightens.
  cv::Mat noise(frame.size(), frame.type());
  cv::RNG rng(1);
  rng.fill(noise, cv::RNG::NORMAL, 0, 8);
  frame += noise;
  return frame;
}

}  // namespace

int main(int argc, char** argv) {
  cv::Mat frame = noisy_scene();
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--frame") == 0 && i + 1 < argc) {
      frame = read_ppm(argv[++i]);
      if (frame.empty()) {
        std::fprintf(stderr, "opencv_segmentation: %s is not a binary 8-bit PPM\n", argv[i]);
        return 2;
      }
    } else if (std::strcmp(argv[i], "--ranges") == 0 && i + 1 < argc) {
      if (!parse_ranges(argv[++i])) {
        std::fprintf(stderr, "opencv_segmentation: --ranges wants three h,s,v,h,s,v groups\n");
        return 2;
      }
    } else {
      std::fprintf(stderr, "usage: opencv_segmentation [--frame FILE.ppm] [--ranges R;G;B]\n");
      return 2;
    }
  }
  cv::Mat hsv, mask, labels, stats, centroids;
  long blobs = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kFrames; ++i) {
    cv::cvtColor(frame, hsv, cv::COLOR_BGR2HSV);
    for (const HsvRange& colour : kColours) {
      cv::inRange(hsv, colour.low, colour.high, mask);
      // Label 0 is the background.
      blobs += cv::connectedComponentsWithStats(mask, labels, stats, centroids) - 1;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "{\"peer\":\"opencv-seg\",\"frames_per_s\":%.6g,\"us_per_frame\":%.6g,"
      "\"blobs_per_frame\":%.6g}\n",
      kFrames / seconds, 1e6 * seconds / kFrames, static_cast<double>(blobs) / kFrames);
  return 0;
}
