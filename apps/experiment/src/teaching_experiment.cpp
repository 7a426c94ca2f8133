// The teaching experiments of the seed's §6.2.2 (issue 13 §4): see teaching_experiment.hpp.
//
// The plant has no way (through the SDK) to move an object while it runs, so the two kinds
// of moved target differ in what the robot is told: "moved before" builds the scene with
// the target moved and turned and gives the arm that frame from the start; "moved during"
// builds it the same way but gives the arm the frame where the target stood when it was
// taught, and moves the frame to where the target stands `at_s` into the motion, the way a
// re-detection corrects the estimate of a target that was moved.
#include "rhr/experiment/teaching_experiment.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "rhr/sdk/demonstrator.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/stability.hpp"
#include "rhr/sdk/task_space.hpp"

namespace rhr::experiment {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 1e-3;
const char* const kArmJoints[] = {"r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw",
                                  "r_elbow", "r_wrist"};
constexpr const char* kHand = "r_hand_tip";
constexpr const char* kGripper = "r_gripper";
constexpr const char* kGripSensor = "r_grip_sensor";
constexpr double kGripperOpen = 0.45;  // dls_arm's default open hand

// The spoon: a handle and a bowl, in the spoon's frame (its origin under the handle's
// middle, at its underside). It lies on a rest of two posts under its ends, 2.5 cm above the
// table, so that the fingers can close round the handle (on the table top itself they meet
// the table 1.6 cm above the handle: outside the plant's grasp margin).
constexpr double kHandleLength = 0.08, kHandleWidth = 0.010, kHandleThick = 0.006;
constexpr double kBowlLength = 0.03, kBowlWidth = 0.022, kBowlThick = 0.008;
constexpr double kBowlAt = 0.05;
constexpr double kSpoonMass = 0.03;
constexpr double kRestHeight = 0.025;
// Where the hand closes on the spoon, in its frame: over the handle, 2 mm above its top.
const Eigen::Vector3d kGraspPoint(0.005, 0, kHandleThick + 0.002);

// The spoon's centre of mass in its frame (the parts' volumes, uniform density).
Eigen::Vector3d spoon_centre() {
  const double vh = kHandleLength * kHandleWidth * kHandleThick;
  const double vb = kBowlLength * kBowlWidth * kBowlThick;
  return {vb * kBowlAt / (vh + vb), 0, (vh * kHandleThick / 2 + vb * kBowlThick / 2) / (vh + vb)};
}

Eigen::Isometry3d planar_pose(const Eigen::Vector2d& xy, double z, double yaw) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = Eigen::Vector3d(xy.x(), xy.y(), z);
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return p;
}

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.axis() * aa.angle();
}

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string vec_json(const Eigen::Vector3d& v) {
  return "[" + num(v.x()) + "," + num(v.y()) + "," + num(v.z()) + "]";
}

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      o += ' ';
      continue;
    }
    o += c;
  }
  return o;
}

}  // namespace

Task task_from_name(const std::string& name) {
  if (name == "spoon-in-cup") return Task::SpoonInCup;
  if (name == "reach-grasp-spoon") return Task::ReachGraspSpoon;
  throw std::invalid_argument("unknown task '" + name +
                              "' (the tasks are spoon-in-cup and reach-grasp-spoon)");
}
const char* task_name(Task task) {
  return task == Task::SpoonInCup ? "spoon-in-cup" : "reach-grasp-spoon";
}
Controller controller_from_name(const std::string& name) {
  if (name == "coupled") return Controller::Coupled;
  if (name == "decoupled") return Controller::Decoupled;
  throw std::invalid_argument("unknown controller '" + name +
                              "' (the controllers are coupled and decoupled)");
}
const char* controller_name(Controller c) {
  return c == Controller::Coupled ? "coupled" : "decoupled";
}
const char* perturbation_name(Perturbation::Kind kind) {
  switch (kind) {
    case Perturbation::MovedBefore:
      return "moved-before";
    case Perturbation::MovedDuring:
      return "moved-during";
    case Perturbation::HeldBack:
      return "held-back";
    case Perturbation::None:
      break;
  }
  return "none";
}

Perturbation draw_perturbation(std::uint64_t seed, int index, double max_shift_m,
                               double max_turn_rad, double hold_s) {
  std::mt19937_64 rng(seed * 1000003u + static_cast<std::uint64_t>(index) * 7919u + 101u);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> kind(0, 2);
  Perturbation p;
  p.kind = static_cast<Perturbation::Kind>(1 + kind(rng));
  const double sx = unit(rng), sy = unit(rng), turn = unit(rng), when = unit(rng), f = unit(rng);
  if (p.kind == Perturbation::HeldBack) {
    p.at_s = 0.4 + 0.2 * when;  // 0.2 .. 0.6 s into the motion
    p.hold_s = hold_s;
    // A hand on the robot's, pulling it back towards the body and down, 3.5 .. 5 N.
    p.hold_force_n = (4.25 + 0.75 * f) * Eigen::Vector3d(-0.7, 0.0, -0.7);
  } else {
    p.shift_m = max_shift_m * Eigen::Vector2d(sx, sy);
    p.turn_rad = max_turn_rad * turn;
    if (p.kind == Perturbation::MovedDuring) p.at_s = 0.35 + 0.15 * when;  // 0.2 .. 0.5 s
  }
  return p;
}

std::string LabLayout::scene_yaml() const {
  std::ostringstream y;
  y << "# Written by rhr experiment: the teaching table of arm_table.yaml, a teaspoon and an\n"
       "# open cup (a base and a ring of walls).\n"
       "rhr_scene: 1\nname: teaching_lab\ngravity: [0, 0, -9.81]\n"
       "ground: { colour: [150, 140, 130], friction: 0.8 }\n"
       "robot: { at: [0, 0], yaw_deg: 0 }\n"
       "static:\n"
       "  - { id: table, shape: box, size: [0.22, 0.44, 0.02], at: [0.17, 0, "
    << num(table_top_m - 0.01) << "], colour: [120, 80, 50] }\n";
  // The spoon's rest: a post under the handle's end and one under the bowl.
  const Eigen::Vector2d along(std::cos(spoon_yaw_rad), std::sin(spoon_yaw_rad));
  const struct {
    const char* id;
    double at, length;
  } posts[] = {{"spoon_rest_rear", -0.035, 0.012}, {"spoon_rest_front", 0.055, 0.024}};
  for (const auto& post : posts) {
    const Eigen::Vector2d c = spoon_xy + post.at * along;
    y << "  - { id: " << post.id << ", shape: box, size: [" << num(post.length) << ", 0.03, "
      << num(kRestHeight) << "], at: [" << num(c.x()) << ", " << num(c.y()) << ", "
      << num(table_top_m + kRestHeight / 2) << "], rpy_deg: [0, 0, "
      << num(spoon_yaw_rad * 180 / kPi) << "], colour: [90, 90, 100] }\n";
  }
  y << "objects:\n"
       "  - id: spoon\n    mass: "
    << num(kSpoonMass)
    << "\n    shape: composite\n    colour: [200, 200, 210]\n    parts:\n"
       "      - { shape: box, size: ["
    << num(kHandleLength) << ", " << num(kHandleWidth) << ", " << num(kHandleThick)
    << "], at: [0, 0, " << num(kHandleThick / 2) << "] }\n      - { shape: box, size: ["
    << num(kBowlLength) << ", " << num(kBowlWidth) << ", " << num(kBowlThick) << "], at: ["
    << num(kBowlAt) << ", 0, " << num(kBowlThick / 2) << "] }\n    at: [" << num(spoon_xy.x())
    << ", " << num(spoon_xy.y()) << ", " << num(table_top_m + kRestHeight)
    << "]\n    rpy_deg: [0, 0, " << num(spoon_yaw_rad * 180 / kPi) << "]\n"
    << "    attributes: { colour: silver, shape: spoon }\n";
  if (!with_cup) return y.str();
  y << "  - id: cup\n    mass: 0.08\n    shape: composite\n    colour: [220, 40, 40]\n"
       "    parts:\n";
  const double outer = cup_inner_radius_m + cup_wall_m;
  const double base = 0.005;
  y << "      - { shape: cylinder, size: [" << num(outer) << ", " << num(base) << "], at: [0, 0, "
    << num(base / 2) << "] }\n";
  const int walls = 16;
  const double mid = cup_inner_radius_m + cup_wall_m / 2;
  const double chord = 2 * outer * std::tan(kPi / walls);
  for (int i = 0; i < walls; ++i) {
    const double a = 2 * kPi * i / walls;
    y << "      - { shape: box, size: [" << num(cup_wall_m) << ", " << num(chord) << ", "
      << num(cup_height_m - base) << "], at: [" << num(mid * std::cos(a)) << ", "
      << num(mid * std::sin(a)) << ", " << num(base + (cup_height_m - base) / 2)
      << "], rpy_deg: [0, 0, " << num(a * 180 / kPi) << "] }\n";
  }
  y << "    at: [" << num(cup_xy.x()) << ", " << num(cup_xy.y()) << ", " << num(table_top_m)
    << "]\n    rpy_deg: [0, 0, " << num(cup_yaw_rad * 180 / kPi) << "]\n"
    << "    attributes: { colour: red, shape: cup }\n";
  return y.str();
}

// ---------------------------------------------------------------------------------------

struct TeachingLab::Impl {
  const core::PluginLoader& loader;
  core::ComponentHandle learner_handle;
  sdk::Learner* learner = nullptr;
  std::filesystem::path work_dir;
  bool own_work_dir = false;
  int scenes = 0;

  explicit Impl(const core::PluginLoader& l) : loader(l) {}
  ~Impl() {
    if (own_work_dir) {
      std::error_code ec;
      std::filesystem::remove_all(work_dir, ec);
    }
  }
};

namespace {

// One robot in one freshly built scene: the plant and an arm, stepped together at 1 kHz.
class Rig {
 public:
  Rig(const core::PluginLoader& loader, const std::filesystem::path& scene,
      const ExperimentOptions& o, std::uint64_t seed)
      : plant_h_(loader.create("simbody", sdk::Kind::Plant)),
        arm_h_(loader.create("dls_arm", sdk::Kind::Manipulation)) {
    plant_ = plant_h_.as<sdk::Plant>();
    arm_ = arm_h_.as<sdk::Manipulation>();
    sdk::ComponentContext pc;
    pc.role = "lab";
    pc.name = "plant";
    pc.base_dir = o.models_dir;
    pc.seed = seed;
    sdk::Params pp;
    pp.set("scene", scene.string());
    pp.apply_defaults(plant_h_.info().parameters);
    plant_->configure(pc, pp);
    sdk::ComponentContext ac = pc;
    ac.name = "manipulation";
    sdk::Plant* plant = plant_;
    ac.find_peer = [plant](const std::string& n) -> sdk::Component* {
      return n == "plant" ? plant : nullptr;
    };
    sdk::Params ap;
    ap.apply_defaults(arm_h_.info().parameters);
    arm_->configure(ac, ap);
    gripper_ = plant_->joint_index(kGripper);
    for (int i = 0; i < 300; ++i) tick();  // settle on the soles, the objects on the table
  }

  sdk::Plant& plant() { return *plant_; }
  sdk::Manipulation& arm() { return *arm_; }

  // The hand's gripper driven by the experiment (over the arm's command) from now on.
  void drive_gripper(double target) { gripper_target_ = target; }

  void tick() {
    if (!passive_) {
      auto cmd = arm_->update(plant_->joint_state(), plant_->sensors(), kDt, plant_->joint_names());
      if (!cmd.values.allFinite()) throw std::runtime_error("the arm gave a non-finite command");
      plant_->command(cmd);
    }
    if (gripper_target_) {
      sdk::JointCommand g;
      g.add(gripper_, sdk::JointMode::Position, *gripper_target_);
      plant_->command(g);
    }
    plant_->step(kDt);
  }

  // Runs the arm's request to its end (or max_s); returns the status.
  sdk::MotionStatus run(const sdk::ManipulationRequest& r, double max_s) {
    arm_->request(r);
    for (int i = 0;
         i < static_cast<int>(max_s / kDt) && arm_->status() == sdk::MotionStatus::Running; ++i) {
      tick();
    }
    return arm_->status();
  }

  void go_passive() {
    sdk::JointCommand passive;
    for (const char* j : kArmJoints)
      passive.add(plant_->joint_index(j), sdk::JointMode::Passive, 0);
    plant_->command(passive);
    passive_ = true;
  }

  Eigen::Isometry3d base() const { return plant_->ground_truth().base; }
  Eigen::Isometry3d object(const std::string& id) const {
    return plant_->ground_truth().objects.at(id);
  }
  Eigen::Isometry3d object_in_base(const std::string& id) const {
    return base().inverse() * object(id);
  }
  Eigen::Isometry3d hand_world() const { return plant_->ground_truth_link_pose(kHand); }
  Eigen::Vector3d hand_in_base() const { return (base().inverse() * hand_world()).translation(); }
  bool gripping() const {
    for (const auto& g : plant_->sensors().grips)
      if (g.name == kGripSensor) return g.holding;
    return false;
  }

 private:
  core::ComponentHandle plant_h_, arm_h_;
  sdk::Plant* plant_ = nullptr;
  sdk::Manipulation* arm_ = nullptr;
  std::size_t gripper_ = 0;
  std::optional<double> gripper_target_;
  bool passive_ = false;
};

const char* target_of(Task t) { return t == Task::SpoonInCup ? "cup" : "spoon"; }

// The spoon grasped where it lies (the grasp of the lab robot's own manipulation), lifted.
std::string grasp_spoon(Rig& rig) {
  sdk::ManipulationRequest g;
  g.type = sdk::ManipulationRequest::Grasp;
  g.object = "spoon";
  g.frame = "spoon";
  g.frame_pose = rig.object_in_base("spoon");
  g.target.translation() = kGraspPoint;
  g.position_only = true;
  if (rig.run(g, 12) != sdk::MotionStatus::Completed) {
    return std::string("the grasp of the spoon failed: ") + rig.arm().failure().detail;
  }
  return "";
}

// Reach-grasp-spoon starts with the open hand held ready in front of the body, back from
// and above the spoon (from the arm hanging straight down, a singular posture, the
// reproduction's first turns of the hand are erratic).
const Eigen::Vector3d kReadyWorld(0.08, -0.15, 0.37);

std::string get_ready(Rig& rig, const Eigen::Vector3d& offset) {
  rig.drive_gripper(kGripperOpen);
  // Up in front of the body first, behind the table's edge, then forward over it.
  for (const Eigen::Vector3d& at :
       {Eigen::Vector3d(0.04, -0.15, 0.34), Eigen::Vector3d(kReadyWorld + offset)}) {
    sdk::ManipulationRequest ready;
    ready.type = sdk::ManipulationRequest::Reach;
    ready.position_only = true;
    ready.target.translation() = rig.base().inverse() * at;
    ready.tolerance_m = 0.01;
    ready.duration_s = 0.8;
    if (rig.run(ready, 5) != sdk::MotionStatus::Completed) {
      return std::string("the hand did not get ready: ") + rig.arm().failure().detail;
    }
  }
  for (int i = 0; i < 200; ++i) rig.tick();
  return "";
}

// A policy learned in scaled coordinates y = S x, run in x: ẋ = S⁻¹ f(S x). A Lyapunov
// function V(y) = |y − y*|² of the learned field is V = (x − x*)ᵀ S² (x − x*) in x, so the
// certificate of the stored model carries over.
class ScaledPolicy : public sdk::Policy {
 public:
  ScaledPolicy(std::shared_ptr<const sdk::Policy> inner, Eigen::VectorXd scale)
      : inner_(std::move(inner)), scale_(std::move(scale)) {}
  std::size_t dimension() const override { return inner_->dimension(); }
  Eigen::VectorXd velocity(const Eigen::VectorXd& x) const override {
    return inner_->velocity(x.cwiseProduct(scale_)).cwiseQuotient(scale_);
  }

 private:
  std::shared_ptr<const sdk::Policy> inner_;
  Eigen::VectorXd scale_;
};

PathSample sample_of(double t, const Eigen::Isometry3d& target_world,
                     const Eigen::Isometry3d& hand_world) {
  const Eigen::Isometry3d rel = target_world.inverse() * hand_world;
  PathSample s;
  s.t_s = t;
  s.position = rel.translation();
  s.rotation = rotation_vector(rel.linear());
  return s;
}

}  // namespace

TeachingLab::TeachingLab(const core::PluginLoader& loader, ExperimentOptions options)
    : options_(std::move(options)), impl_(std::make_unique<Impl>(loader)) {
  if (options_.trials < 0) throw std::invalid_argument("trials must be >= 0");
  if (options_.demonstrations < 1) throw std::invalid_argument("demonstrations must be >= 1");
  options_.layout.with_cup = options_.task == Task::SpoonInCup;
  impl_->learner_handle = loader.create("seds_gmm", sdk::Kind::Learner);
  impl_->learner = impl_->learner_handle.as<sdk::Learner>();
  sdk::ComponentContext lc;
  lc.role = "lab";
  lc.name = "learner";
  lc.seed = options_.seed;
  sdk::Params lp;
  lp.set("k", std::int64_t{options_.components});
  lp.set("seed", static_cast<std::int64_t>(options_.seed % 1000000007u));
  lp.apply_defaults(impl_->learner_handle.info().parameters);
  impl_->learner->configure(lc, lp);
  if (options_.work_dir.empty()) {
    static std::atomic<int> counter{0};
    impl_->work_dir =
        std::filesystem::temp_directory_path() /
        ("rhr-experiment-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    impl_->own_work_dir = true;
  } else {
    impl_->work_dir = options_.work_dir;
  }
  std::filesystem::create_directories(impl_->work_dir);
}

TeachingLab::~TeachingLab() = default;

namespace {

std::filesystem::path write_scene(const std::filesystem::path& dir, int& counter,
                                  const LabLayout& layout) {
  const auto path = dir / ("scene-" + std::to_string(counter++ % 4) + ".yaml");
  std::ofstream f(path);
  f << layout.scene_yaml();
  f.close();
  if (!f) throw std::runtime_error("cannot write the scene file " + path.string());
  return path;
}

}  // namespace

Taught TeachingLab::teach() {
  const ExperimentOptions& o = options_;
  Taught out;
  auto th = impl_->loader.create("scripted_teacher", sdk::Kind::Demonstrator);
  auto* teacher = th.as<sdk::Demonstrator>();
  const auto scene = write_scene(impl_->work_dir, impl_->scenes, o.layout);
  const std::string target_id = target_of(o.task);

  std::vector<sdk::JointTrajectory> trajectories;
  std::string urdf;
  Eigen::Isometry3d target_in_base = Eigen::Isometry3d::Identity();
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  for (int d = 0; d < o.demonstrations; ++d) {
    Rig rig(impl_->loader, scene, o, o.seed);
    urdf = rig.plant().robot_description();
    if (d == 0) {
      // The teacher is told the goal in the robot's base frame: where the hand closes on the
      // spoon, or where it holds the spoon inside the cup, its tip at the rim's height.
      target_in_base = rig.object_in_base(target_id);
      goal = o.task == Task::ReachGraspSpoon
                 ? Eigen::Vector3d(target_in_base * kGraspPoint)
                 : Eigen::Vector3d(target_in_base * Eigen::Vector3d(0, 0, o.layout.cup_height_m));
      sdk::ComponentContext tc;
      tc.role = "lab";
      tc.name = "demonstrator";
      tc.seed = o.seed;
      sdk::Params tp;
      tp.set("task", std::string(task_name(o.task)));
      tp.set("demonstrations", std::int64_t{o.demonstrations});
      tp.set("goal_m", std::vector<double>{goal.x(), goal.y(), goal.z()});
      // A firm hand: at the default 300 N/m the arm's weight, which the teacher carries as
      // one constant force, leaves the hand 1.2 cm above the goal.
      tp.set("stiffness_n_m", 1200.0);
      tp.apply_defaults(th.info().parameters);
      teacher->configure(tc, tp);
    }
    if (o.task == Task::SpoonInCup) {
      const std::string why = grasp_spoon(rig);
      if (!why.empty())
        throw std::runtime_error("teaching demonstration " + std::to_string(d) + ": " + why);
    } else {
      const std::string why = get_ready(rig, Eigen::Vector3d::Zero());
      if (!why.empty())
        throw std::runtime_error("teaching demonstration " + std::to_string(d) + ": " + why);
    }
    // The teacher takes the arm: its five joints passive, the hand kept as it is.
    rig.go_passive();
    teacher->begin(d, rig.plant().joint_state());
    sdk::JointRecorder recorder(d);
    std::vector<PathSample> path;
    int n = 0;
    for (double t = 0; t < teacher->duration_s() + 1e-9; t += kDt, ++n) {
      const auto g = teacher->guide(t, rig.plant().joint_state(), rig.hand_in_base());
      for (const auto& w : g.wrenches) rig.plant().apply_wrench(w);
      rig.tick();
      recorder.sample(rig.plant());
      if (n % 10 == 0) path.push_back(sample_of(t, rig.object(target_id), rig.hand_world()));
      if (g.finished) break;
    }
    out.sim_time_s += rig.plant().time_s();
    out.end_errors_m.push_back((rig.hand_in_base() - goal).norm());
    out.demonstrations.push_back(std::move(path));
    trajectories.push_back(recorder.trajectory());
  }

  // Learn, in the target's frame (seed §4.2.3), with the orientation as a rotation vector.
  const auto model = sdk::RobotModel::from_urdf_string(urdf);
  const auto rv = sdk::OrientationCoordinates::RotationVector;
  std::vector<sdk::TaskSpaceParts> parts;
  if (o.controller == Controller::Coupled) {
    parts = {sdk::TaskSpaceParts::Both};
  } else {
    parts = {sdk::TaskSpaceParts::Position, sdk::TaskSpaceParts::Orientation};
  }
  for (const auto part : parts) {
    auto set = sdk::to_task_space(model, kHand, trajectories, target_in_base, part, rv);
    set.frame = target_id;
    const bool scaled = part == sdk::TaskSpaceParts::Both && o.orientation_scale_m != 1.0;
    if (scaled) {
      // The coupled state in common units: the rotation vector in metres (see the option).
      for (auto& d : set.demos) d.position.bottomRows(3) *= o.orientation_scale_m;
      for (std::size_t i = 3; i < 6; ++i) set.state_names[i] += "_m";
    }
    sdk::SkillModel m = impl_->learner->learn(set, {});
    if (scaled) m.metadata["orientation_scale_m_per_rad"] = num(o.orientation_scale_m);
    const auto cert = sdk::certify(m);
    if (!cert.certified) {
      throw std::runtime_error(std::string("the learned ") + std::to_string(m.dimension()) +
                               "-D model of " + task_name(o.task) +
                               " is not certified stable: " + cert.reason);
    }
    m.metadata["task"] = task_name(o.task);
    m.metadata["controller"] = controller_name(o.controller);
    out.models.push_back(std::move(m));
  }
  return out;
}

TrialResult TeachingLab::trial(int index, const std::vector<sdk::SkillModel>& models,
                               const Perturbation& p, const LabLayout& nominal) {
  if (models.empty() || models.size() > 2) {
    throw std::invalid_argument("a trial needs one coupled model or two decoupled ones");
  }
  try {
    return run_trial(index, models, p, nominal);
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    // The simulation itself failed (the plant threw while stepping): a failed trial, named.
    TrialResult r;
    r.trial = index;
    r.perturbation = p;
    r.outcome = std::string("the simulation failed: ") + e.what();
    for (char& c : r.outcome)
      if (c == '\n') c = ' ';
    r.arm_status = "not finished";
    return r;
  }
}

TrialResult TeachingLab::run_trial(int index, const std::vector<sdk::SkillModel>& models,
                                   const Perturbation& p, const LabLayout& nominal) {
  const ExperimentOptions& o = options_;
  const std::string target_id = target_of(o.task);
  const bool coupled = models.size() == 1;
  if (models.empty() || models.size() > 2) {
    throw std::invalid_argument("a trial needs one coupled model or two decoupled ones");
  }
  // The scene: the target moved and turned when the perturbation says so.
  LabLayout layout = nominal;
  layout.with_cup = o.task == Task::SpoonInCup;
  if (p.kind == Perturbation::MovedBefore || p.kind == Perturbation::MovedDuring) {
    if (o.task == Task::SpoonInCup) {
      layout.cup_xy += p.shift_m;
      layout.cup_yaw_rad += p.turn_rad;
    } else {
      layout.spoon_xy += p.shift_m;
      layout.spoon_yaw_rad += p.turn_rad;
    }
  }
  const auto scene = write_scene(impl_->work_dir, impl_->scenes, layout);
  Rig rig(impl_->loader, scene, o, o.seed + static_cast<std::uint64_t>(index));
  TrialResult r;
  r.trial = index;
  r.perturbation = p;
  const auto finish = [&](bool ok, std::string outcome) {
    r.success = ok;
    r.outcome = std::move(outcome);
    r.object_final_world = rig.object("spoon").translation();
    r.target_final_world = rig.object(target_id).translation();
    r.hand_final_world = rig.hand_world().translation();
    r.sim_time_s = rig.plant().time_s();
    return r;
  };

  if (o.task == Task::SpoonInCup) {
    const std::string why = grasp_spoon(rig);
    if (!why.empty()) return finish(false, why);
  } else {
    const std::string why = get_ready(rig, Eigen::Vector3d::Zero());
    if (!why.empty()) return finish(false, why);
  }

  // The target's frame as the robot knows it (ground truth stands for perception here).
  const Eigen::Isometry3d actual = rig.object_in_base(target_id);
  Eigen::Isometry3d told = actual;
  if (p.kind == Perturbation::MovedDuring) {
    // Where the target stood when taught, relative to where it stands now.
    const Eigen::Isometry3d world_nominal =
        o.task == Task::SpoonInCup
            ? planar_pose(nominal.cup_xy, rig.object(target_id).translation().z(),
                          nominal.cup_yaw_rad)
            : planar_pose(nominal.spoon_xy, rig.object(target_id).translation().z(),
                          nominal.spoon_yaw_rad);
    told = rig.base().inverse() * world_nominal;
  }
  sdk::ManipulationRequest req;
  req.type = sdk::ManipulationRequest::Reproduce;
  req.frame = target_id;
  req.frame_pose = told;
  req.orientation = sdk::OrientationCoordinates::RotationVector;
  req.tolerance_m = 0.004;
  // The motion ends on the position: the five-joint arm turns the hand only as far as the
  // position leaves it room (dls_arm README), and ground truth judges the task.
  req.tolerance_rad = kPi;
  req.timeout_s = 6;
  if (coupled) {
    std::shared_ptr<const sdk::Policy> inner = impl_->learner->policy(models[0]);
    req.attractor = models[0].target;
    const auto scale = models[0].metadata.find("orientation_scale_m_per_rad");
    if (scale != models[0].metadata.end()) {
      Eigen::VectorXd s = Eigen::VectorXd::Ones(6);
      s.tail<3>().setConstant(std::stod(scale->second));
      inner = std::make_shared<ScaledPolicy>(inner, s);
      req.attractor = req.attractor.cwiseQuotient(s);
    }
    req.policy = inner;
  } else {
    req.policy = impl_->learner->policy(models[0]);
    req.orientation_policy = impl_->learner->policy(models[1]);
    req.attractor.resize(6);
    req.attractor << models[0].target, models[1].target;
  }
  rig.arm().request(req);
  const double t0 = rig.plant().time_s();
  int n = 0;
  while (rig.arm().status() == sdk::MotionStatus::Running) {
    const double t = rig.plant().time_s() - t0;
    if (p.kind == Perturbation::MovedDuring && t >= p.at_s && told.matrix() != actual.matrix()) {
      told = actual;
      rig.arm().update_frame(target_id, told);
    }
    if (p.kind == Perturbation::HeldBack && t >= p.at_s && t < p.at_s + p.hold_s) {
      sdk::ExternalWrench hold;
      hold.link = kHand;
      hold.wrench.force = rig.base().linear() * p.hold_force_n;
      rig.plant().apply_wrench(hold);
    }
    if (o.record_paths && n % 10 == 0)
      r.path.push_back(sample_of(t, rig.object(target_id), rig.hand_world()));
    ++n;
    rig.tick();
  }
  r.duration_s = rig.plant().time_s() - t0;
  if (rig.arm().status() == sdk::MotionStatus::Completed) {
    r.arm_status = "completed";
  } else {
    r.arm_status = std::string("failed: ") + sdk::to_string(rig.arm().failure().reason) + ": " +
                   rig.arm().failure().detail;
    // A motion that timed out has stopped where it got to: the hand closes (or opens) there
    // all the same and ground truth says whether that was enough; any other failure ends
    // the trial.
    if (rig.arm().failure().reason != sdk::ManipulationFailure::Timeout) {
      return finish(false, "the reproduction " + r.arm_status);
    }
  }

  if (o.task == Task::ReachGraspSpoon) {
    // Close the hand where the reproduction ended, then lift 5 cm.
    const double spoon_z0 = rig.object("spoon").translation().z();
    const double miss = (rig.object("spoon") * kGraspPoint - rig.hand_world().translation()).norm();
    const Eigen::Isometry3d spoon_at_end = rig.object("spoon");
    const Eigen::Vector3d hand_at_end = rig.hand_world().translation();
    rig.drive_gripper(0.0);
    for (int i = 0; i < 600; ++i) rig.tick();
    sdk::ManipulationRequest lift;
    lift.type = sdk::ManipulationRequest::Reach;
    lift.position_only = true;
    lift.target.translation() =
        rig.arm().hand_pose("right").translation() + Eigen::Vector3d(0, 0, 0.05);
    lift.tolerance_m = 0.01;
    lift.duration_s = 0.8;
    rig.run(lift, 4);
    for (int i = 0; i < 300; ++i) rig.tick();
    const double rise = rig.object("spoon").translation().z() - spoon_z0;
    const bool held = rig.gripping();
    const bool ok = held && rise >= 0.03;
    r.score = ok ? 1.0 : 0.5 * std::exp(-std::pow(miss / 0.02, 2));
    const Eigen::Vector3d tip_in_spoon = spoon_at_end.inverse() * hand_at_end;
    return finish(ok, std::string(held ? "held" : "not held") + ", lifted " + num(rise) +
                          " m; the hand closed at " + num(miss) + " m from the grasp point, at (" +
                          num(tip_in_spoon.x()) + ", " + num(tip_in_spoon.y()) + ", " +
                          num(tip_in_spoon.z()) + ") in the spoon's frame");
  }

  // Spoon in cup: open the hand where the reproduction ended, let the spoon settle.
  if (rig.arm().holding("right")) {
    sdk::ManipulationRequest release;
    release.type = sdk::ManipulationRequest::Release;
    release.release_in_place = true;
    rig.run(release, 3);
  } else {
    rig.drive_gripper(kGripperOpen);  // the spoon was lost on the way: open all the same
  }
  for (int i = 0; i < 1000; ++i) rig.tick();
  const Eigen::Isometry3d cup = rig.object("cup");
  const Eigen::Vector3d centre = cup.inverse() * (rig.object("spoon") * spoon_centre());
  const double off_axis = std::hypot(centre.x(), centre.y());
  const double tilt = std::acos(std::clamp(cup.linear()(2, 2), -1.0, 1.0));
  const bool inside =
      off_axis < layout.cup_inner_radius_m && centre.z() < layout.cup_height_m && centre.z() > 0;
  const bool upright = tilt < 20 * kPi / 180;
  const bool ok = inside && upright && !rig.gripping();
  r.score = ok ? 1.0 : 0.5 * std::exp(-std::pow(off_axis / layout.cup_inner_radius_m, 2));
  return finish(ok, std::string(inside ? "inside" : "outside") + " the cup (" + num(off_axis) +
                        " m from its axis, " + num(centre.z()) + " m above its floor), cup " +
                        (upright ? "upright" : "knocked over") + " (" + num(tilt * 180 / kPi) +
                        " deg)");
}

ExperimentResult run_experiment(const core::PluginLoader& loader,
                                const ExperimentOptions& options) {
  const auto w0 = std::chrono::steady_clock::now();
  TeachingLab lab(loader, options);
  ExperimentResult out;
  out.taught = lab.teach();
  out.sim_time_s = out.taught.sim_time_s;
  for (int i = 0; i < options.trials; ++i) {
    TrialResult t = lab.trial(i, out.taught.models, draw_perturbation(options.seed, i));
    out.successes += t.success ? 1 : 0;
    out.sim_time_s += t.sim_time_s;
    if (options.on_trial) options.on_trial(t);
    out.trials.push_back(std::move(t));
  }
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  return out;
}

std::string trial_json(const TrialResult& r, Task task, Controller controller) {
  std::ostringstream j;
  const auto& p = r.perturbation;
  j << "{\"trial\":" << r.trial << ",\"task\":\"" << task_name(task) << "\",\"controller\":\""
    << controller_name(controller) << "\",\"perturbation\":{\"kind\":\""
    << perturbation_name(p.kind) << "\"";
  if (p.kind == Perturbation::MovedBefore || p.kind == Perturbation::MovedDuring) {
    j << ",\"shift_m\":[" << num(p.shift_m.x()) << "," << num(p.shift_m.y())
      << "],\"turn_deg\":" << num(p.turn_rad * 180 / kPi);
  }
  if (p.kind == Perturbation::MovedDuring) j << ",\"at_s\":" << num(p.at_s);
  if (p.kind == Perturbation::HeldBack) {
    j << ",\"at_s\":" << num(p.at_s) << ",\"hold_s\":" << num(p.hold_s)
      << ",\"force_n\":" << vec_json(p.hold_force_n);
  }
  j << "},\"success\":" << (r.success ? "true" : "false")
    << ",\"object_final_world\":" << vec_json(r.object_final_world)
    << ",\"target_final_world\":" << vec_json(r.target_final_world)
    << ",\"hand_final_world\":" << vec_json(r.hand_final_world)
    << ",\"duration_s\":" << num(r.duration_s) << ",\"outcome\":\"" << escape(r.outcome)
    << "\",\"arm\":\"" << escape(r.arm_status) << "\"}";
  return j.str();
}

std::string summary_json(const ExperimentResult& r, Task task, Controller controller) {
  std::ostringstream j;
  const auto n = r.trials.size();
  j << "{\"summary\":true,\"task\":\"" << task_name(task) << "\",\"controller\":\""
    << controller_name(controller) << "\",\"trials\":" << n << ",\"successes\":" << r.successes
    << ",\"success_rate\":"
    << num(n ? static_cast<double>(r.successes) / static_cast<double>(n) : 0)
    << ",\"wall_time_s\":" << num(r.wall_time_s) << ",\"sim_time_s\":" << num(r.sim_time_s) << "}";
  return j.str();
}

}  // namespace rhr::experiment
