// dls_arm on the real simbody plant, both loaded through the runtime's loader: the plant
// steps at 1 kHz and the arm is updated at 1 kHz, as the robot host does; ground truth
// judges where the hand went and what it holds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/plant.hpp"

namespace {

using rhr::sdk::ManipulationFailure;
using rhr::sdk::ManipulationRequest;
using rhr::sdk::MotionStatus;
constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

rhr::core::PluginLoader& loader() {
  static rhr::core::PluginLoader l = [] {
    rhr::core::SearchPath path;
    path.add(RHR_PLUGIN_DIR, "test");
    return rhr::core::PluginLoader(rhr::core::PluginCatalog::discover(path));
  }();
  return l;
}

// The robot standing in a scene, its arms driven by dls_arm (and its legs, optionally, by
// lipm_walk standing still).
class Rig {
 public:
  explicit Rig(const std::string& scene = "", bool walker = false)
      : plant_handle_(loader().create("simbody", rhr::sdk::Kind::Plant)),
        arm_handle_(loader().create("dls_arm", rhr::sdk::Kind::Manipulation)) {
    plant_ = plant_handle_.as<rhr::sdk::Plant>();
    arm_ = arm_handle_.as<rhr::sdk::Manipulation>();
    rhr::sdk::ComponentContext pc;
    pc.role = "robot";
    pc.name = "plant";
    pc.base_dir = RHR_SOURCE_DIR "/models";
    rhr::sdk::Params pp;
    pp.apply_defaults(plant_handle_.info().parameters);
    if (!scene.empty()) pp.set("scene", std::string(RHR_SOURCE_DIR "/models/scenes/") + scene);
    plant_->configure(pc, pp);
    rhr::sdk::ComponentContext ac = pc;
    ac.name = "manipulation";
    ac.find_peer = [this](const std::string& n) -> rhr::sdk::Component* {
      return n == "plant" ? plant_ : nullptr;
    };
    rhr::sdk::Params ap;
    ap.apply_defaults(arm_handle_.info().parameters);
    arm_->configure(ac, ap);
    if (walker) {
      walker_handle_.emplace(loader().create("lipm_walk", rhr::sdk::Kind::Locomotion));
      walker_ = walker_handle_->as<rhr::sdk::Locomotion>();
      rhr::sdk::Params wp;
      wp.apply_defaults(walker_handle_->info().parameters);
      ac.name = "locomotion";
      walker_->configure(ac, wp);
    }
    for (int i = 0; i < 300; ++i) tick();  // settle on the soles
    standing_height_ = plant_->ground_truth().base.translation().z();
  }

  // One millisecond: the arm's (and walker's) command, then the plant's step.
  void tick() {
    const auto state = plant_->joint_state();
    const auto sensors = plant_->sensors();
    if (walker_) plant_->command(walker_->update(state, sensors, 1e-3, plant_->joint_names()));
    const auto cmd = arm_->update(state, sensors, 1e-3, plant_->joint_names());
    EXPECT_TRUE(cmd.values.allFinite()) << "a non-finite joint command";
    plant_->command(cmd);
    plant_->step(1e-3);
    worst_tilt_ = std::max(worst_tilt_, tilt());
    lowest_ = std::min(lowest_, plant_->ground_truth().base.translation().z());
  }

  MotionStatus run(const ManipulationRequest& r, double max_s = 20) {
    arm_->request(r);
    for (int i = 0; i < static_cast<int>(max_s / 1e-3) && arm_->status() == MotionStatus::Running;
         ++i) {
      tick();
    }
    return arm_->status();
  }

  // The base's tilt from upright, rad.
  double tilt() const {
    const Eigen::Vector3d up = plant_->ground_truth().base.linear().col(2);
    return std::acos(std::clamp(up.z(), -1.0, 1.0));
  }
  // A world point in the base frame (ground truth).
  Eigen::Vector3d in_base(const Eigen::Vector3d& world) const {
    return plant_->ground_truth().base.inverse() * world;
  }
  Eigen::Vector3d hand_world(const std::string& arm = "right") const {
    return plant_->ground_truth_link_pose(arm == "right" ? "r_hand_tip" : "l_hand_tip")
        .translation();
  }
  Eigen::Vector3d object_world(const std::string& id) const {
    return plant_->ground_truth().objects.at(id).translation();
  }

  rhr::sdk::Plant& plant() { return *plant_; }
  rhr::sdk::Manipulation& arm() { return *arm_; }
  double standing_height() const { return standing_height_; }
  double worst_tilt() const { return worst_tilt_; }
  double lowest() const { return lowest_; }

 private:
  rhr::core::ComponentHandle plant_handle_, arm_handle_;
  std::optional<rhr::core::ComponentHandle> walker_handle_;
  rhr::sdk::Plant* plant_ = nullptr;
  rhr::sdk::Manipulation* arm_ = nullptr;
  rhr::sdk::Locomotion* walker_ = nullptr;
  double standing_height_ = 0;
  double worst_tilt_ = 0;
  double lowest_ = 1e9;
};

ManipulationRequest reach(const Eigen::Vector3d& p, const std::string& arm = "right") {
  ManipulationRequest r;
  r.type = ManipulationRequest::Reach;
  r.arm = arm;
  r.target.translation() = p;
  r.position_only = true;
  return r;
}

TEST(DlsArmProbe, Geometry) {
  Rig rig("");
  const auto base = rig.plant().ground_truth().base;
  std::cout << "base " << base.translation().transpose() << "\nhand r "
            << rig.hand_world().transpose() << "\nhand in base "
            << rig.arm().hand_pose("right").translation().transpose() << "\nshoulder "
            << rig.plant().ground_truth_link_pose("r_shoulder_pitch_link").translation().transpose()
            << std::endl;
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.12, -0.11, 0.0), Eigen::Vector3d(0.15, -0.10, -0.05),
        Eigen::Vector3d(0.2, -0.11, 0.1)}) {
    const auto r = rig.arm().reachable("right", Eigen::Isometry3d(Eigen::Translation3d(p)), true);
    std::cout << p.transpose() << " reach err " << r.position_error_m << std::endl;
    const auto s = rig.run(reach(p));
    std::cout << rhr::sdk::to_string(s) << " " << rig.arm().failure().detail << " hand "
              << rig.in_base(rig.hand_world()).transpose() << " tilt " << rig.worst_tilt()
              << std::endl;
  }
}

}  // namespace
