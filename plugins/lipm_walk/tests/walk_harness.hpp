#pragma once
// lipm_walk on the real simbody plant, both loaded through the runtime's loader: the plant
// steps at 1 kHz, the walker is updated at 1 kHz as the robot host does, and ground truth
// judges the walk. Fell = the pelvis below 60 % of its standing height, or its roll or
// pitch beyond 45°, at any instant. Shared by the tests and the plot tool.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/types.hpp"

namespace walk_harness {

using rhr::sdk::kPi;
using rhr::sdk::LocomotionRequest;
using rhr::sdk::MotionStatus;

inline rhr::core::PluginLoader& loader() {
  static rhr::core::PluginLoader l = [] {
    rhr::core::SearchPath path;
    path.add(RHR_PLUGIN_DIR, "test");
    return rhr::core::PluginLoader(rhr::core::PluginCatalog::discover(path));
  }();
  return l;
}

inline double yaw_of(const Eigen::Isometry3d& t) {
  return std::atan2(t.linear()(1, 0), t.linear()(0, 0));
}

// A directory of this process for the scenes and maps the tests write, removed at exit.
inline std::filesystem::path scratch_dir() {
  struct Scratch {
    std::filesystem::path path;
    ~Scratch() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Scratch dir{[] {
    const auto d = std::filesystem::temp_directory_path() /
                   ("rhr-lipm-walk-" + std::to_string(static_cast<long>(::getpid())));
    std::filesystem::create_directories(d);
    return d;
  }()};
  return dir.path;
}

// A copy of `scene` (of models/scenes) with the robot standing at (x, y), facing +x.
inline std::string scene_with_robot_at(const std::string& scene, double x, double y) {
  std::ifstream in(RHR_SOURCE_DIR "/models/scenes/" + scene);
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const std::string from = "robot: { at: [0, 0], yaw_deg: 0 }";
  const auto at = s.find(from);
  if (at == std::string::npos) throw std::runtime_error(scene + ": no robot line '" + from + "'");
  char line[128];
  std::snprintf(line, sizeof line, "robot: { at: [%.3f, %.3f], yaw_deg: 0 }", x, y);
  s.replace(at, from.size(), line);
  std::snprintf(line, sizeof line, "%s-at-%.3f-%.3f.yaml", scene.c_str(), x, y);
  const auto file = scratch_dir() / line;
  std::ofstream(file) << s;
  return file.string();
}

// `lab.yaml` with the robot 2 m behind where the scene puts it: the teaching table stands
// 0.15 m in front of the robot's start (x 0.15 … 0.45 m, 0.22 m high), and a robot walking
// forward from there walks into it. Everything else (gravity, ground, friction) is the lab's.
inline std::string open_lab_floor() {
  static const std::string path = scene_with_robot_at("lab.yaml", -2.0, 0.0);
  return path;
}

// A scene name of the tests: lab.yaml (Earth, on its open floor) or moon.yaml; a path as is.
inline std::string scene_file(const std::string& scene) {
  if (scene.empty() || scene.front() == '/') return scene;
  if (scene == "lab.yaml") return open_lab_floor();
  return RHR_SOURCE_DIR "/models/scenes/" + scene;
}

// Signed distance of `p` from the edge of the convex hull of `points` (> 0 inside).
inline double margin_in_hull(std::vector<Eigen::Vector2d> pts, const Eigen::Vector2d& p) {
  if (pts.size() < 3) return -1;
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> hull(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {  // lower hull, counter-clockwise
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {  // upper hull
    while (k >= t && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  hull.resize(k - 1);
  double d = 1e9;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d a = hull[i], b = hull[(i + 1) % hull.size()];
    d = std::min(d, cross(a, b, p) / (b - a).norm());
  }
  return d;
}

class Walk {
 public:
  explicit Walk(const std::string& scene, std::map<std::string, double> walker_params = {},
                std::map<std::string, std::string> walker_texts = {},
                std::map<std::string, double> plant_params = {})
      : plant_handle_(loader().create("simbody", rhr::sdk::Kind::Plant)),
        walker_handle_(loader().create("lipm_walk", rhr::sdk::Kind::Locomotion)) {
    plant_ = plant_handle_.as<rhr::sdk::Plant>();
    walker_ = walker_handle_.as<rhr::sdk::Locomotion>();
    rhr::sdk::ComponentContext pc;
    pc.role = "robot";
    pc.name = "plant";
    pc.base_dir = RHR_SOURCE_DIR "/models";
    rhr::sdk::Params pp;
    pp.apply_defaults(plant_handle_.info().parameters);
    if (!scene.empty()) pp.set("scene", scene_file(scene));
    for (const auto& [k, v] : plant_params) pp.set(k, v);
    plant_->configure(pc, pp);
    rhr::sdk::ComponentContext wc = pc;
    wc.name = "walk";
    wc.find_peer = [this](const std::string& n) -> rhr::sdk::Component* {
      return n == "plant" ? plant_ : nullptr;
    };
    rhr::sdk::Params wp;
    wp.apply_defaults(walker_handle_.info().parameters);
    for (const auto& [k, v] : walker_params) wp.set(k, v);
    for (const auto& [k, v] : walker_texts) wp.set(k, v);
    walker_->configure(wc, wp);
    for (int i = 0; i < 300; ++i) plant_->step(1e-3);  // settle on the soles
    standing_height_ = plant_->ground_truth().base.translation().z();
    start_ = feet_middle();
    weight_n_ = 0;
    for (const auto& c : plant_->sensors().contacts) weight_n_ += c.normal_force_n;
    zmp_force_ = weight_n_;
  }

  // Runs `request` until it ends or `max_s` passes; returns the final status.
  MotionStatus run(const LocomotionRequest& request, double max_s = 120) {
    walker_->request(request);
    return drive(max_s, [&] { return walker_->status() != MotionStatus::Running; });
  }

  template <class Done>
  MotionStatus drive(double max_s, Done done) {
    const auto t0 = std::chrono::steady_clock::now();
    for (double t = 0; t < max_s; t += 1e-3) {
      const auto c0 = std::chrono::steady_clock::now();
      const rhr::sdk::JointCommand cmd =
          walker_->update(plant_->joint_state(), plant_->sensors(), 1e-3, plant_->joint_names());
      control_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
      if (!cmd.values.allFinite()) throw std::runtime_error("a non-finite joint command");
      plant_->command(cmd);
      ++updates_;
      if (push_ && plant_->time_s() >= push_at_) {
        plant_->apply_wrench(*push_);
        push_.reset();
      }
      plant_->step(1e-3);
      observe();
      sim_s_ += 1e-3;
      if (done()) break;
    }
    wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return walker_->status();
  }

  // A wrench on the torso (`base_link`) for `duration_s`, `after_s` from now.
  void push(const Eigen::Vector3d& force, double duration_s, double after_s) {
    rhr::sdk::ExternalWrench w;
    w.link = "base_link";
    w.wrench.force = force;
    w.duration_s = duration_s;
    push_ = w;
    push_at_ = plant_->time_s() + after_s;
  }

  void observe() {
    const Eigen::Isometry3d base = plant_->ground_truth().base;
    const Eigen::Vector3d z = base.linear().col(2);
    const double tilt = std::acos(std::clamp(z.z(), -1.0, 1.0));
    max_tilt_deg_ = std::max(max_tilt_deg_, tilt * 180 / kPi);
    min_height_ratio_ = std::min(min_height_ratio_, base.translation().z() / standing_height_);
    fell_ = fell_ || tilt > kPi / 4 || base.translation().z() < 0.6 * standing_height_;
    if (track_zmp_) track_zmp();
  }

  // The measured ZMP (the sole switches' forces at their ground-truth places, through a
  // 10 ms low-pass as a force sensor's would be) against the support polygon: the hull of
  // the corners of every sole that carries weight. From the first weight shift on: before
  // it the walker moves from the plant's posture to its own.
  void track_zmp() {
    double force = 0;
    Eigen::Vector2d moment = Eigen::Vector2d::Zero();
    std::map<char, double> per_foot;
    std::map<std::string, Eigen::Vector2d> at;
    for (const auto& c : plant_->sensors().contacts) {
      const Eigen::Vector2d p = plant_->ground_truth_link_pose(c.name).translation().head<2>();
      at[c.name] = p;
      if (c.in_contact && c.normal_force_n > 0) {
        per_foot[c.name[0]] += c.normal_force_n;
        force += c.normal_force_n;
        moment += c.normal_force_n * p;
      }
    }
    constexpr double kAlpha = 1e-3 / (0.01 + 1e-3);
    zmp_force_ += kAlpha * (force - zmp_force_);
    zmp_moment_ += kAlpha * (moment - zmp_moment_);
    for (const char foot : {'l', 'r'})
      foot_force_[foot] += kAlpha * (per_foot[foot] - foot_force_[foot]);
    if (sim_s_ < zmp_from_s_ || zmp_force_ < 0.3 * weight_n_) return;
    std::vector<Eigen::Vector2d> corners;
    for (const auto& [name, p] : at) {
      if (foot_force_[name[0]] > 0.02 * weight_n_) corners.push_back(p);
    }
    const double m = margin_in_hull(corners, zmp_moment_ / zmp_force_);
    last_zmp_margin_m_ = m;
    if (std::getenv("LIPM_MARGIN_LOG") && m < 0.003) {
      std::printf("margin %.1f mm at %.3f:", m * 1e3, plant_->time_s());
      for (const auto& c : plant_->sensors().contacts) std::printf(" %.1f", c.normal_force_n);
      std::printf("\n");
    }
    if (m < min_zmp_margin_m_) {
      min_zmp_margin_m_ = m;
      min_zmp_margin_at_s_ = sim_s_;
    }
  }

  // Ground truth of the middle of the soles, in the world (x, y, heading).
  Eigen::Vector3d feet_middle() const {
    const Eigen::Isometry3d l = plant_->ground_truth_link_pose("l_sole");
    const Eigen::Isometry3d r = plant_->ground_truth_link_pose("r_sole");
    const Eigen::Vector3d m = (l.translation() + r.translation()) / 2;
    const double yl = yaw_of(l), yr = yaw_of(r);
    return {m.x(), m.y(), yr + std::remainder(yl - yr, 2 * kPi) / 2};
  }
  // Where the robot is relative to where it started, in the start's frame (the odometry's).
  Eigen::Vector3d moved() const {
    const Eigen::Vector3d now = feet_middle();
    const double c = std::cos(start_.z()), s = std::sin(start_.z());
    const double dx = now.x() - start_.x(), dy = now.y() - start_.y();
    return {c * dx + s * dy, -s * dx + c * dy, std::remainder(now.z() - start_.z(), 2 * kPi)};
  }

  rhr::sdk::Locomotion& walker() { return *walker_; }
  rhr::sdk::Plant& plant() { return *plant_; }
  bool fell() const { return fell_; }
  double max_tilt_deg() const { return max_tilt_deg_; }
  double min_height_ratio() const { return min_height_ratio_; }
  double sim_s() const { return sim_s_; }
  double wall_s() const { return wall_s_; }
  double control_us() const { return updates_ ? 1e6 * control_s_ / updates_ : 0; }
  double min_zmp_margin_m() const { return min_zmp_margin_m_; }
  double min_zmp_margin_at_s() const { return min_zmp_margin_at_s_; }
  double last_zmp_margin_m() const { return last_zmp_margin_m_; }
  bool track_zmp_ = false;

 private:
  rhr::core::ComponentHandle plant_handle_, walker_handle_;
  rhr::sdk::Plant* plant_ = nullptr;
  rhr::sdk::Locomotion* walker_ = nullptr;
  double standing_height_ = 0, weight_n_ = 0;
  Eigen::Vector3d start_;
  bool fell_ = false;
  double max_tilt_deg_ = 0, min_height_ratio_ = 1e9;
  double sim_s_ = 0, wall_s_ = 0, control_s_ = 0;
  double min_zmp_margin_m_ = 1e9, min_zmp_margin_at_s_ = 0, last_zmp_margin_m_ = 0;
  double zmp_force_ = 0, zmp_from_s_ = 1.0;
  Eigen::Vector2d zmp_moment_ = Eigen::Vector2d::Zero();
  std::map<char, double> foot_force_;
  long updates_ = 0;
  std::optional<rhr::sdk::ExternalWrench> push_;
  double push_at_ = 0;
};

inline LocomotionRequest walk(int steps, std::optional<double> length = std::nullopt) {
  LocomotionRequest r;
  r.type = LocomotionRequest::Walk;
  r.steps = steps;
  r.step_length_m = length;
  return r;
}
inline LocomotionRequest turn(double deg) {
  LocomotionRequest r;
  r.type = LocomotionRequest::Turn;
  r.angle_rad = deg * kPi / 180;
  return r;
}
inline LocomotionRequest go_to(double x, double y, std::optional<double> heading_deg) {
  LocomotionRequest r;
  r.type = LocomotionRequest::GoTo;
  r.x = x;
  r.y = y;
  if (heading_deg) r.heading_rad = *heading_deg * kPi / 180;
  return r;
}

inline std::string summary(const Walk& w) {
  const Eigen::Vector3d m = w.moved();
  char b[512];
  std::snprintf(b, sizeof b,
                "moved (%.4f, %.4f, %.2f°), max tilt %.2f°, min height %.3f of standing, ZMP "
                "margin %.1f mm (at %.2f s), %.1f s simulated in %.2f s, walker %.1f µs per update",
                m.x(), m.y(), m.z() * 180 / kPi, w.max_tilt_deg(), w.min_height_ratio(),
                w.min_zmp_margin_m() * 1e3, w.min_zmp_margin_at_s(), w.sim_s(), w.wall_s(),
                w.control_us());
  return b;
}

}  // namespace walk_harness
