#pragma once
// A robot in a scene for the perception tests: the simbody plant loaded as a plugin from
// the build's plugin directory, colour_blobs loaded by name (linked into the test), the
// scene's objects as the catalogue, and the plant's ground truth to check against.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/scene_objects.hpp"
#include "rhr/sdk/stereo_capture.hpp"
#include "vision_under_test.hpp"

namespace colour_blobs_test {

struct Rig {
  rhr::core::PluginLoader plugins{[] {
    rhr::core::SearchPath p;
    p.add(RHR_TEST_PLUGIN_DIR, "test");
    return rhr::core::PluginCatalog::discover(p);
  }()};
  rhr::core::ComponentHandle plant_handle;
  rhr::sdk::Plant* plant = nullptr;
  std::unique_ptr<PerceptionUnderTest> vision;
  rhr::sdk::RobotModel model =
      rhr::sdk::RobotModel::from_urdf_string("<robot name='x'><link name='a'/></robot>");
  rhr::sdk::StereoPair pair;
  std::vector<rhr::sdk::SceneObject> scene;
  std::vector<rhr::sdk::CatalogueObject> catalogue;

  /// `scene_file` relative to the source tree or absolute; `plant_params` override the
  /// simbody plant's defaults.
  explicit Rig(const std::string& scene_file, rhr::sdk::Params plant_params = {},
               rhr::sdk::Params vision_params = {}) {
    const std::string scene_path =
        scene_file.empty() || scene_file[0] == '/' ? scene_file : kSource + "/" + scene_file;
    plant_handle = plugins.create("simbody", rhr::sdk::Kind::Plant);
    plant = plant_handle.as<rhr::sdk::Plant>();
    plant_params.set("scene", scene_path);
    plant_params.apply_defaults(plant_handle.info().parameters);
    auto ctx = context("plant");
    ctx.base_dir = kSource + "/models";
    plant->configure(ctx, plant_params);
    model = rhr::sdk::RobotModel::from_urdf_string(plant->robot_description(), "robot");
    pair = rhr::sdk::find_stereo_pair(plant->cameras(), model, plant->joint_names(),
                                      plant->sensors().encoders);
    scene = rhr::sdk::read_scene_objects(scene_path);
    for (const auto& o : scene) {
      if (o.dynamic) catalogue.push_back(rhr::sdk::CatalogueObject::from_record(o.record));
    }
    vision = std::make_unique<PerceptionUnderTest>(std::move(vision_params));
    const auto problems = vision->perception->set_catalogue(catalogue);
    EXPECT_TRUE(problems.empty()) << problems.front();
  }

  rhr::sdk::Perception& perception() { return *vision->perception; }

  /// Holds the standing posture with the head at (pan, tilt) degrees and steps the plant
  /// for `seconds`.
  void hold(double pan_deg, double tilt_deg, double seconds) {
    const auto names = plant->joint_names();
    const auto q0 = plant->joint_state().position;
    rhr::sdk::JointCommand c;
    for (std::size_t i = 0; i < names.size(); ++i) {
      double target = standing_[i];
      if (names[i] == "head_pan") target = pan_deg * rhr::sdk::kPi / 180;
      if (names[i] == "head_tilt") target = tilt_deg * rhr::sdk::kPi / 180;
      c.add(i, rhr::sdk::JointMode::Position, target);
    }
    plant->command(c);
    const long steps = std::lround(seconds / 0.002);
    for (long i = 0; i < steps; ++i) plant->step(0.002);
    (void)q0;
  }

  /// Settles standing (0.5 s) with the head at (pan, tilt).
  void settle(double pan_deg = 0, double tilt_deg = 0) {
    if (standing_.size() == 0) {
      const auto q = plant->joint_state().position;
      standing_.assign(q.data(), q.data() + q.size());
    }
    hold(pan_deg, tilt_deg, 0.5);
  }

  rhr::sdk::StereoFrame capture() const {
    return rhr::sdk::capture_stereo_frame(*plant, model, pair);
  }

  /// A scene entry by id, or nullptr.
  const rhr::sdk::SceneObject* find(const std::string& id) const {
    for (const auto& o : scene) {
      if (o.record.id == id) return &o;
    }
    return nullptr;
  }

  /// The world position of an object's bounding-box centre now (dynamic objects move).
  Eigen::Vector3d centre_world(const rhr::sdk::SceneObject& o) const {
    if (!o.dynamic) return o.pose * o.centre;
    const auto truth = plant->ground_truth();
    return truth.objects.at(o.record.id) * o.centre;
  }

  /// A detection's position carried into the world by the plant's ground-truth base.
  Eigen::Vector3d world(const rhr::sdk::Detection& d) const {
    return plant->ground_truth().base * d.position_base;
  }

  /// The base's ground-truth world pose.
  Eigen::Isometry3d base() const { return plant->ground_truth().base; }

 private:
  std::vector<double> standing_;
};

}  // namespace colour_blobs_test
