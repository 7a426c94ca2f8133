// Accuracy against the plant's ground truth (issue §5): scripted views of moon.yaml and
// lab.yaml and of generated scenes with objects at 0.3–3 m across the field of view.
// Counts, per view, every catalogued object fully in both images whose visible image is at
// least 60 px (pixels that are a shade of the object's own colours, inside its projected
// box: the renderer's truth, not the classifier's), whether it was found, the 3-D error,
// and the false positives: a detection named for an object but far from it, or an
// unnamed one that lies inside no solid of the scene. Prints the table of the README.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <cstdio>
#include <map>
#include <sstream>

#include "rhr_test/temp_dir.hpp"
#include "scene_rig.hpp"

namespace {

using colour_blobs_test::Rig;
using rhr::sdk::Detection;
using rhr::sdk::SceneObject;

// Exact colours of each object's solids, read from the scene text (the SDK's reader keeps
// attributes, not render colours).
struct Paint {
  std::vector<cv::Vec3b> bgr;
};

bool is_shade(const cv::Vec3b& p, const cv::Vec3b& c) {
  const int cmax = std::max({c[0], c[1], c[2]});
  const int pmax = std::max({p[0], p[1], p[2]});
  if (cmax == 0 || pmax == 0) return false;
  const double k = static_cast<double>(pmax) / cmax;
  if (k < 0.4 || k > 1.01) return false;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(p[i] - c[i] * k) > 1.6) return false;
  }
  return true;
}

struct Projected {
  bool inside = false;  ///< every corner in front of the camera and inside the image
  cv::Rect box;
};

Projected project_box(const rhr::sdk::CameraInfo& cam, const Eigen::Isometry3d& camera_world,
                      const SceneObject& o, const Eigen::Isometry3d& object_world) {
  Projected out;
  out.inside = true;
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  // The world-aligned box of the object's size around its centre.
  const Eigen::Vector3d c = object_world * o.centre;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d s(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5);
    const Eigen::Vector3d p = camera_world.inverse() * (c + o.size.cwiseProduct(s));
    if (p.x() <= 0.01) {
      out.inside = false;
      return out;
    }
    const double u = cam.cx - cam.fx * p.y() / p.x(), v = cam.cy - cam.fy * p.z() / p.x();
    u0 = std::min(u0, u);
    u1 = std::max(u1, u);
    v0 = std::min(v0, v);
    v1 = std::max(v1, v);
  }
  out.inside = u0 >= 0 && v0 >= 0 && u1 <= cam.width - 1 && v1 <= cam.height - 1;
  out.box =
      cv::Rect(
          cv::Point(static_cast<int>(std::floor(u0)) - 2, static_cast<int>(std::floor(v0)) - 2),
          cv::Point(static_cast<int>(std::ceil(u1)) + 3, static_cast<int>(std::ceil(v1)) + 3)) &
      cv::Rect(0, 0, cam.width, cam.height);
  return out;
}

int visible_pixels(const cv::Mat& image, const cv::Rect& box, const Paint& paint) {
  int n = 0;
  for (int v = box.y; v < box.y + box.height; ++v) {
    for (int u = box.x; u < box.x + box.width; ++u) {
      const auto& p = image.at<cv::Vec3b>(v, u);
      for (const auto& c : paint.bgr) {
        if (is_shade(p, c)) {
          ++n;
          break;
        }
      }
    }
  }
  return n;
}

// Reads each object's colours (its own and its parts') from the scene file.
std::map<std::string, Paint> paints(const std::string& scene_path) {
  const YAML::Node root = YAML::LoadFile(scene_path);
  std::map<std::string, Paint> out;
  const auto bgr = [](const YAML::Node& n) {
    return cv::Vec3b(static_cast<std::uint8_t>(n[2].as<int>()),
                     static_cast<std::uint8_t>(n[1].as<int>()),
                     static_cast<std::uint8_t>(n[0].as<int>()));
  };
  for (const auto& o : root["objects"]) {
    Paint p;
    const cv::Vec3b own = o["colour"] ? bgr(o["colour"]) : cv::Vec3b(128, 128, 128);
    p.bgr.push_back(own);
    if (o["parts"]) {
      for (const auto& part : o["parts"]) {
        if (part["colour"]) p.bgr.push_back(bgr(part["colour"]));
      }
    }
    out[o["id"].as<std::string>()] = p;
  }
  return out;
}

struct Tally {
  int eligible = 0, found = 0, within = 0, false_positives = 0, views = 0;
  double error_sum = 0, error_max = 0, relative_max = 0;
};

struct View {
  double pan_deg, tilt_deg;
};

struct Measured {
  std::map<std::string, Tally> bands;  // by distance band
  Tally all;
  std::vector<std::string> misses;
};

std::string band_of(double d) {
  if (d < 1.0) return "< 1 m";
  if (d < 2.0) return "1-2 m";
  return "2-3.2 m";
}

// True when `p` lies within `margin` of some solid of the scene (its world-aligned box).
bool near_some_solid(const Rig& rig, const Eigen::Vector3d& p, double margin) {
  const auto truth = rig.plant->ground_truth();
  for (const auto& o : rig.scene) {
    const Eigen::Isometry3d x = o.dynamic ? truth.objects.at(o.record.id) : o.pose;
    const Eigen::Vector3d outside = ((p - x * o.centre).cwiseAbs() - 0.5 * o.size).cwiseMax(0.0);
    if (outside.norm() <= margin) return true;
  }
  return false;
}

// Three standard deviations of a detection along its most uncertain direction.
double three_sigma(const Detection& d) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(d.covariance);
  return 3 * std::sqrt(std::max(0.0, eig.eigenvalues().maxCoeff()));
}

void measure(Rig& rig, const std::string& scene_path, const std::vector<View>& views, Measured& m,
             const std::string& label) {
  const auto paint = paints(scene_path);
  for (const View& view : views) {
    rig.settle(view.pan_deg, view.tilt_deg);
    const auto frame = rig.capture();
    const auto found = rig.perception().detect(frame);
    const auto truth = rig.plant->ground_truth();
    const Eigen::Isometry3d left_world = rig.plant->ground_truth_link_pose(rig.pair.left.frame);
    const Eigen::Isometry3d right_world = rig.plant->ground_truth_link_pose(rig.pair.right.frame);
    std::vector<bool> explained(found.size(), false);
    for (const auto& o : rig.scene) {
      if (!o.dynamic) continue;
      const Eigen::Isometry3d x = truth.objects.at(o.record.id);
      const auto pl = project_box(rig.pair.left, left_world, o, x);
      const auto pr = project_box(rig.pair.right, right_world, o, x);
      const Eigen::Vector3d centre = x * o.centre;
      const double distance = (centre - left_world.translation()).norm();
      const double tolerance = 0.02 + 0.03 * distance + 0.5 * o.size.norm();
      const Detection* hit = nullptr;
      for (std::size_t i = 0; i < found.size(); ++i) {
        if (found[i].object_id != o.record.id) continue;
        hit = &found[i];
        const double error = (rig.world(found[i]) - centre).norm();
        // Named for this object but nowhere near it: a false positive.
        explained[i] = error <= tolerance;
      }
      if (!pl.inside || !pr.inside) continue;
      const int pixels = visible_pixels(frame.left, pl.box, paint.at(o.record.id));
      if (pixels < 60) continue;
      Tally& t = m.bands[band_of(distance)];
      for (Tally* tt : {&t, &m.all}) {
        ++tt->eligible;
        if (!hit) continue;
        ++tt->found;
        const double error = (rig.world(*hit) - centre).norm();
        tt->error_sum += error;
        tt->error_max = std::max(tt->error_max, error);
        tt->relative_max = std::max(tt->relative_max, error / tolerance);
        tt->within += error <= tolerance;
      }
      if (!hit) {
        std::ostringstream os;
        os << label << " pan " << view.pan_deg << " tilt " << view.tilt_deg << ": " << o.record.id
           << " (" << pixels << " px at " << distance << " m) not found";
        m.misses.push_back(os.str());
      }
    }
    for (std::size_t i = 0; i < found.size(); ++i) {
      if (found[i].object_id.empty()) {
        // Something of a colour class that is really there (within what its covariance
        // says), though no catalogued object: the yellow antenna site, for one.
        const double d = found[i].position_base.norm();
        explained[i] =
            near_some_solid(rig, rig.world(found[i]), 0.02 + 0.03 * d + three_sigma(found[i]));
      }
      if (!explained[i]) {
        ++m.all.false_positives;
        ++m.bands[band_of(found[i].position_base.norm())].false_positives;
        std::ostringstream os;
        os << label << " pan " << view.pan_deg << " tilt " << view.tilt_deg << ": false positive '"
           << found[i].object_id << "' (" << found[i].colour << ") at "
           << rig.world(found[i]).transpose();
        m.misses.push_back(os.str());
      }
    }
    ++m.all.views;
  }
}

void print(const std::string& title, const Measured& m) {
  std::printf(
      "\n%s\n\n| distance | objects ≥ 60 px | found | within tolerance | mean error | max error | "
      "max error / tolerance | false positives |\n|---|---|---|---|---|---|---|---|\n",
      title.c_str());
  const auto row = [](const std::string& name, const Tally& t) {
    std::printf("| %s | %d | %d (%.1f %%) | %d | %.1f mm | %.1f mm | %.2f | %d |\n", name.c_str(),
                t.eligible, t.found, t.eligible ? 100.0 * t.found / t.eligible : 0.0, t.within,
                t.found ? 1000 * t.error_sum / t.found : 0.0, 1000 * t.error_max, t.relative_max,
                t.false_positives);
  };
  for (const auto& [band, t] : m.bands) row(band, t);
  row("all (" + std::to_string(m.all.views) + " views)", m.all);
  for (const auto& s : m.misses) std::printf("  %s\n", s.c_str());
  std::fflush(stdout);
}

void expect_targets(const Measured& m) {
  ASSERT_GT(m.all.eligible, 0);
  EXPECT_GE(m.all.found, 0.95 * m.all.eligible) << "detection rate below 95 %";
  EXPECT_GE(m.all.within, 0.95 * m.all.found) << "position errors beyond 2 cm + 3 % + radius";
}

TEST(Accuracy, MoonScriptedViews) {
  const std::string scene = "models/scenes/moon.yaml";
  Rig rig(scene);
  Measured m;
  std::vector<View> views;
  for (double pan : {-30.0, -15.0, 0.0, 15.0, 30.0}) {
    for (double tilt : {-30.0, -15.0, 0.0}) views.push_back({pan, tilt});
  }
  measure(rig, colour_blobs_test::kSource + "/" + scene, views, m, "moon");
  print("moon.yaml, robot at its start pose", m);
  expect_targets(m);
  EXPECT_EQ(m.all.false_positives, 0);
}

TEST(Accuracy, LabScriptedViews) {
  const std::string scene = "models/scenes/lab.yaml";
  Rig rig(scene);
  Measured m;
  std::vector<View> views;
  for (double pan : {-20.0, -10.0, 0.0, 10.0, 20.0}) {
    for (double tilt : {-45.0, -38.0, -30.0}) views.push_back({pan, tilt});
  }
  measure(rig, colour_blobs_test::kSource + "/" + scene, views, m, "lab");
  print("lab.yaml, robot at the table", m);
  expect_targets(m);
  EXPECT_EQ(m.all.false_positives, 0);
}

// Five objects on a ring at one distance, of each colour and shape, sized to stay visible.
std::string ring_scene(double distance, int variant) {
  const char* colours[][2] = {{"red", "[220, 30, 30]"},
                              {"orange", "[255, 140, 0]"},
                              {"yellow", "[230, 210, 20]"},
                              {"green", "[40, 200, 60]"},
                              {"blue", "[30, 60, 220]"}};
  const double bearings[] = {-24, -12, 0, 12, 24};
  std::ostringstream s;
  s << "rhr_scene: 1\nname: ring\ngravity: [0, 0, -1.62]\nground: { colour: [120, 120, 120] }\n"
       "objects:\n";
  const double size = 0.045 + 0.03 * distance;
  for (int i = 0; i < 5; ++i) {
    const int k = (i + variant) % 5;
    const double b = bearings[i] * rhr::sdk::kPi / 180;
    const double x = distance * std::cos(b), y = distance * std::sin(b);
    s << "  - { id: o" << i << ", mass: 0.1, colour: " << colours[k][1]
      << ", attributes: { colour: " << colours[k][0] << " }, ";
    switch ((i + variant) % 3) {
      case 0:
        s << "shape: box, size: [" << size << ", " << size << ", " << size << "], at: [" << x
          << ", " << y << ", " << size / 2 << "], rpy_deg: [0, 0, " << 17 * i << "] }\n";
        break;
      case 1:
        s << "shape: sphere, size: [" << size / 2 << "], at: [" << x << ", " << y << ", "
          << size / 2 << "] }\n";
        break;
      default:
        s << "shape: cylinder, size: [" << size / 2 << ", " << size << "], at: [" << x << ", " << y
          << ", " << size / 2 << "] }\n";
    }
  }
  return s.str();
}

TEST(Accuracy, GeneratedScenesFromThirtyCentimetresToThreeMetres) {
  rhr_test::TempDir dir("colour_blobs_accuracy");
  Measured m;
  const double distances[] = {0.3, 0.45, 0.7, 1.0, 1.4, 1.9, 2.4, 3.0};
  for (std::size_t i = 0; i < std::size(distances); ++i) {
    const double d = distances[i];
    const auto file =
        dir.write("ring" + std::to_string(i) + ".yaml", ring_scene(d, static_cast<int>(i)));
    Rig rig(file.string());
    // Look at the ring: the cameras are about 0.45 m above the floor.
    const double tilt = std::clamp(-std::atan2(0.42, d) * 180 / rhr::sdk::kPi, -45.0, 10.0);
    std::vector<View> views;
    for (double pan : {-8.0, 0.0, 8.0}) views.push_back({pan, tilt});
    measure(rig, file.string(), views, m, "ring " + std::to_string(d) + " m");
  }
  print("generated scenes: five objects on a ring, 0.3-3 m, bearings -24..24 deg", m);
  expect_targets(m);
  EXPECT_EQ(m.all.false_positives, 0);
}

}  // namespace
