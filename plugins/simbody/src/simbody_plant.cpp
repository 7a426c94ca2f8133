// The default plant: a URDF robot and a scene simulated with Simbody's multibody model
// and rhr's implicit contact stepping (world.hpp), with head-camera rendering.

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include <spdlog/spdlog.h>
#include "renderer.hpp"

#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/paths.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/plugin.hpp"
#include "world.hpp"

namespace rhr::plugins::simbody {

class SimbodyPlant : public sdk::Plant {
 public:
  static std::vector<sdk::ParamSpec> parameters() {
    return {
        sdk::ParamSpec::text("model", "hoap3/hoap3.urdf")
            .describe("URDF file: absolute, relative to the graph, or in the model path"),
        sdk::ParamSpec::text("scene", "")
            .describe("scene file (models/scenes/README.md); empty: a flat floor, Earth gravity"),
        sdk::ParamSpec::vector("gravity", {})
            .describe("gravity [x, y, z] m/s^2 overriding the scene's; empty: the scene's"),
        sdk::ParamSpec::vector("initial", {})
            .describe("initial joint angles in joint order (rad); empty: the standing posture"),
        sdk::ParamSpec::real("crouch", 0.25)
            .range(0, 1.2)
            .describe("standing posture: hip pitch -c, knee 2c, ankle pitch -c (rad), others 0"),
        sdk::ParamSpec::real("max_step_s", 0.001)
            .range(1e-5, 0.01)
            .describe("longest integration step; a longer tick is split into equal steps"),
        sdk::ParamSpec::real("rest_speed", 1e-5)
            .range(0, 1e-2)
            .describe("a plant whose every joint and body has moved slower than this (rad/s, "
                      "m/s) for rest_after_s, with constant commands and no wrench, rests: "
                      "a step only advances the time until a command or wrench changes; 0: "
                      "never rest"),
        sdk::ParamSpec::real("rest_after_s", 0.2)
            .range(0.001, 100)
            .describe("how long the plant must be still before it rests"),
        sdk::ParamSpec::real("contact_stiffness", 1e5)
            .range(1e2, 1e7)
            .describe("N/m per robot contact point (sole corners, link box corners)"),
        sdk::ParamSpec::real("contact_damping", 300)
            .range(0, 1e5)
            .describe("tangential damping per contact point, N·s/m"),
        sdk::ParamSpec::real("contact_dissipation", 20)
            .range(0, 1000)
            .describe("Hunt-Crossley normal dissipation, s/m (damping = stiffness·depth·this)"),
        sdk::ParamSpec::real("object_stiffness_per_kg", 4e4)
            .range(1e2, 1e7)
            .describe("N/m per object contact point and kg of the object"),
        sdk::ParamSpec::real("friction", 0.8).range(0, 5).describe("friction of the robot's links"),
        sdk::ParamSpec::real("servo_saturation_rad", 0.01)
            .range(1e-4, 1)
            .describe("position error at which a servo gives its full torque (Kp = effort/this)"),
        sdk::ParamSpec::real("servo_damping_s", 0.03)
            .range(0, 1)
            .describe("servo damping Kd = Kp · this"),
        sdk::ParamSpec::real("speed_scale", 1.0)
            .range(1e-3, 10)
            .describe("fraction of each joint's velocity limit a position servo moves at"),
        sdk::ParamSpec::real("passive_viscous", 0.005)
            .range(0, 10)
            .describe("joint friction in passive mode, N·m·s/rad"),
        sdk::ParamSpec::real("passive_coulomb", 0.002)
            .range(0, 10)
            .describe("dry joint friction in passive mode, N·m"),
        sdk::ParamSpec::texts("contact_frames",
                              {"r_sole_fl", "r_sole_fr", "r_sole_rl", "r_sole_rr", "l_sole_fl",
                               "l_sole_fr", "l_sole_rl", "l_sole_rr"})
            .describe("frames that are contact switches (reported by sensors())"),
        sdk::ParamSpec::texts("grasp_frames", {"r_hand_tip", "l_hand_tip"})
            .describe("grasp point of each hand"),
        sdk::ParamSpec::texts("gripper_joints", {"r_gripper", "l_gripper"})
            .describe("gripper joint of each hand (closed at its lower limit)"),
        sdk::ParamSpec::texts("grip_frames", {"r_grip_sensor", "l_grip_sensor"})
            .describe("grip sensor of each hand"),
        sdk::ParamSpec::texts("cameras", {"r_camera", "l_camera"})
            .describe("camera frames (optical axis +x)"),
        sdk::ParamSpec::integer("camera_width", 320).range(8, 4096).describe("image width, px"),
        sdk::ParamSpec::integer("camera_height", 240).range(8, 4096).describe("image height, px"),
        sdk::ParamSpec::real("camera_fov_deg", 60)
            .range(5, 170)
            .describe("horizontal field of view of each camera"),
        sdk::ParamSpec::boolean("visualize", false)
            .describe("show Simbody's visualizer (needs a display and simbody-visualizer)"),
    };
  }

  /// What configure() refuses, found without building more than the world itself: the
  /// model file (found, a regular file, a URDF the world can simulate), the scene file (its
  /// every value within the bounds of models/scenes/README.md), the frames and joints the
  /// parameters name, `gravity` and `initial`.
  static void validate(const sdk::Params& params, sdk::ValidationContext& v) {
    Setup s;
    try {
      read_model(params, v.component, s);
    } catch (const std::exception& e) {
      v.error("model", e.what());
      return;
    }
    bool ok = true;
    const auto stage = [&](const char* parameter, const auto& fn) {
      try {
        fn();
      } catch (const std::exception& e) {
        v.error(parameter, e.what());
        ok = false;
      }
    };
    stage("scene", [&] { read_scene(params, v.component, s); });
    stage("gravity", [&] { read_gravity(params, s); });
    stage("initial", [&] { read_posture(params, s); });
    const auto frames = [&](const char* parameter, const char* what) {
      for (const auto& f : params.get_strings(parameter)) {
        if (!s.model.has_link(f)) {
          v.error(parameter,
                  s.model_path.string() + ": no link or frame '" + f + "' for the " + what);
          ok = false;
        }
      }
    };
    frames("contact_frames", "contact switch");
    frames("grasp_frames", "grasp point");
    frames("grip_frames", "grip sensor");
    frames("cameras", "camera");
    for (const auto& j : params.get_strings("gripper_joints")) {
      if (!s.model.joint_index(j)) {
        v.error("gripper_joints", s.model_path.string() + ": no joint '" + j + "' for a gripper");
        ok = false;
      }
    }
    const auto hands = params.get_strings("grasp_frames").size();
    if (params.get_strings("gripper_joints").size() != hands ||
        params.get_strings("grip_frames").size() != hands) {
      v.error("grasp_frames",
              "grasp_frames, gripper_joints and grip_frames must have equal lengths");
      ok = false;
    }
    if (!ok) return;
    // The rest the world checks as it is built (what the URDF's links and joints allow).
    stage("model", [&] {
      const World probe(s.description, s.model_path.string(), std::move(s.scene),
                        options_of(params), s.q0);
    });
  }

  void configure(const sdk::ComponentContext& ctx, const sdk::Params& params) override {
    Plant::configure(ctx, params);
    Setup s;
    read_model(params, ctx, s);
    read_scene(params, ctx, s);
    read_gravity(params, s);
    read_posture(params, s);
    description_ = s.description;
    const WorldOptions o = options_of(params);
    max_step_ = params.get_double("max_step_s");
    const auto& model = s.model;
    const auto& model_path = s.model_path;
    Scene scene = std::move(s.scene);
    const Eigen::VectorXd q0 = s.q0;
    world_ = std::make_unique<World>(description_, model_path.string(), std::move(scene), o, q0);
    images_.clear();
    renderer_ = std::make_unique<Renderer>(world_->scene());

    const double fov = params.get_double("camera_fov_deg") * 3.14159265358979323846 / 180;
    cameras_.clear();
    for (const auto& frame : o.camera_frames) {
      sdk::CameraInfo cam;
      cam.name = frame;
      cam.frame = frame;
      cam.width = static_cast<int>(params.get_int("camera_width"));
      cam.height = static_cast<int>(params.get_int("camera_height"));
      cam.fx = cam.fy = 0.5 * cam.width / std::tan(0.5 * fov);
      cam.cx = 0.5 * (cam.width - 1);
      cam.cy = 0.5 * (cam.height - 1);
      cameras_.push_back(cam);
    }
    time_ = 0;
    if (params.get_bool("visualize")) {
      if (std::getenv("DISPLAY") == nullptr) {
        log().warn("visualize: no DISPLAY; running headless");
      } else {
        world_->show();
      }
    }
    log().info("{} joints from {}, scene '{}', gravity {:.3f} m/s^2, {} objects", model.dof(),
               model_path.string(), world_->scene().name, world_->scene().gravity.norm(),
               world_->scene().objects.size());
  }

  std::uint32_t capabilities() const override {
    return kDynamics | kTorqueMode | kPassiveMode | kExternalWrench | kCameras | kSceneObjects |
           kImu | kContacts;
  }
  std::string robot_description() const override { return description_; }
  const std::vector<std::string>& joint_names() const override { return world().joint_names(); }
  std::vector<sdk::JointLimits> joint_limits() const override { return world().joint_limits(); }

  sdk::JointState joint_state() const override {
    auto s = world().joint_state();
    s.time_s = time_;
    return s;
  }

  sdk::CommandReport command(const sdk::JointCommand& command) override {
    return world_->command(command);
  }

  void step(double dt) override {
    if (!std::isfinite(dt) || dt < 0) {
      throw std::invalid_argument("step: dt must be finite and >= 0, got " + std::to_string(dt));
    }
    if (dt == 0) return;
    const auto n = static_cast<long>(std::ceil(dt / max_step_ - 1e-9));
    const double h = dt / static_cast<double>(n);
    for (long i = 0; i < n; ++i) world_->step(h);
    time_ += dt;
  }
  double time_s() const override { return time_; }

  sdk::SensorReadings sensors() const override {
    auto r = world().sensors();
    r.time_s = time_;
    return r;
  }

  std::vector<sdk::CameraInfo> cameras() const override { return cameras_; }

  cv::Mat render(const std::string& camera) const override {
    for (const auto& cam : cameras_) {
      if (cam.name != camera) continue;
      // Nothing has moved since this camera's last image (a resting plant): the same image.
      auto& cached = images_[camera];
      if (!cached.image.empty() && cached.revision == world_->revision()) {
        return cached.image.clone();
      }
      const int skip = world_->frame_body(cam.frame);  // the head carrying the camera
      items_.clear();
      for (const auto& d : world_->drawables()) {
        if (d.body == skip && d.body >= 0) continue;
        items_.push_back(Renderer::Item{&d.shape, world_->body_pose(d.body) * d.shape.pose});
      }
      cv::Mat image;
      renderer_->render(items_, cam, world_->frame_pose(cam.frame), image);
      cached.image = image.clone();
      cached.revision = world_->revision();
      return image;
    }
    throw std::out_of_range("no camera '" + camera + "' on this plant");
  }

  void apply_wrench(const sdk::ExternalWrench& wrench) override { world_->apply_wrench(wrench); }

  sdk::GroundTruth ground_truth() const override {
    auto g = world().ground_truth();
    g.time_s = time_;
    return g;
  }

  Eigen::Isometry3d ground_truth_link_pose(const std::string& link) const override {
    return world().frame_pose(link);
  }

 private:
  const World& world() const {
    if (!world_) throw std::logic_error("simbody plant: used before configure()");
    return *world_;
  }

  // What configure() and validate() read from the parameters and the files they name.
  struct Setup {
    std::filesystem::path model_path;
    std::string description;
    sdk::RobotModel model;
    Scene scene;
    Eigen::VectorXd q0;
  };

  static void read_model(const sdk::Params& params, const sdk::ComponentContext& ctx, Setup& s) {
    s.model_path = sdk::find_data_file(params.get_string("model"), ctx);
    try {
      s.description = sdk::read_data_file(s.model_path, kMaxModelBytes);
    } catch (const sdk::DataFileError& e) {
      throw std::invalid_argument(std::string(e.what()) + " (the robot model)");
    }
    s.model = sdk::RobotModel::from_urdf_string(s.description, s.model_path.string());
  }

  static void read_scene(const sdk::Params& params, const sdk::ComponentContext& ctx, Setup& s) {
    const auto& scene_name = params.get_string("scene");
    if (!scene_name.empty()) s.scene = load_scene(sdk::find_data_file(scene_name, ctx));
  }

  static void read_gravity(const sdk::Params& params, Setup& s) {
    const auto& g = params.get_vector("gravity");
    if (g.empty()) return;
    if (g.size() != 3) throw std::invalid_argument("'gravity' needs 3 numbers [x, y, z]");
    const Eigen::Vector3d v(g[0], g[1], g[2]);
    if (!v.allFinite() || v.norm() > 1000) {
      throw std::invalid_argument("'gravity' must be finite and at most 1000 m/s^2");
    }
    s.scene.gravity = v;
  }

  // The initial joint angles: `initial`, or the standing posture of `crouch`.
  static void read_posture(const sdk::Params& params, Setup& s) {
    const auto& model = s.model;
    s.q0 = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.dof()));
    const auto& initial = params.get_vector("initial");
    if (!initial.empty()) {
      if (initial.size() != model.dof()) {
        throw std::invalid_argument("'initial' has " + std::to_string(initial.size()) +
                                    " angles; the model has " + std::to_string(model.dof()) +
                                    " joints");
      }
      for (std::size_t i = 0; i < initial.size(); ++i) {
        if (!std::isfinite(initial[i])) throw std::invalid_argument("'initial' is not finite");
        s.q0[static_cast<Eigen::Index>(i)] = initial[i];
      }
      return;
    }
    const double c = params.get_double("crouch");
    for (std::size_t j = 0; j < model.dof(); ++j) {
      const auto& n = model.joint_names()[j];
      const auto ends = [&](const std::string& suffix) {
        return n.size() >= suffix.size() &&
               n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0;
      };
      if (ends("hip_pitch") || ends("ankle_pitch")) s.q0[static_cast<Eigen::Index>(j)] = -c;
      if (ends("knee")) s.q0[static_cast<Eigen::Index>(j)] = 2 * c;
    }
  }

  static WorldOptions options_of(const sdk::Params& params) {
    WorldOptions o;
    o.contact_stiffness = params.get_double("contact_stiffness");
    o.contact_damping = params.get_double("contact_damping");
    o.contact_dissipation = params.get_double("contact_dissipation");
    o.object_stiffness_per_kg = params.get_double("object_stiffness_per_kg");
    o.robot_friction = params.get_double("friction");
    o.servo_saturation_rad = params.get_double("servo_saturation_rad");
    o.servo_damping_s = params.get_double("servo_damping_s");
    o.speed_scale = params.get_double("speed_scale");
    o.passive_viscous = params.get_double("passive_viscous");
    o.passive_coulomb = params.get_double("passive_coulomb");
    o.contact_frames = params.get_strings("contact_frames");
    o.grasp_frames = params.get_strings("grasp_frames");
    o.gripper_joints = params.get_strings("gripper_joints");
    o.grip_frames = params.get_strings("grip_frames");
    o.camera_frames = params.get_strings("cameras");
    o.rest_speed = params.get_double("rest_speed");
    o.rest_after_s = params.get_double("rest_after_s");
    return o;
  }

  static constexpr std::uintmax_t kMaxModelBytes = 16u << 20;

  std::string description_;
  std::unique_ptr<World> world_;
  std::unique_ptr<Renderer> renderer_;
  mutable std::vector<Renderer::Item> items_;
  struct CachedImage {
    cv::Mat image;
    unsigned long revision = 0;
  };
  mutable std::map<std::string, CachedImage> images_;
  std::vector<sdk::CameraInfo> cameras_;
  double max_step_ = 0.001;
  double time_ = 0;
};

}  // namespace rhr::plugins::simbody

RHR_REGISTER_COMPONENT(rhr::plugins::simbody::SimbodyPlant, simbody, RHR_PLUGIN_VERSION)
