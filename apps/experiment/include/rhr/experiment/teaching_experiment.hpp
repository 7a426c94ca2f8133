#pragma once
// The seed's teaching experiments (§6.2.2, issue 13 §4) in the Simbody lab: a demonstrator
// teaches the lab robot's passive arm, a learner learns a certified skill, and each trial
// builds the scene afresh and reproduces the skill with a manipulation component under a
// perturbation drawn from the seed; ground truth judges success. Every part is a plugin
// loaded by name through the runtime's loader (simbody, scripted_teacher, seds_gmm,
// dls_arm by default), so the loop is the one a teacher role and a robot role run.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/skill.hpp"
#include "rhr/sdk/task_space.hpp"

namespace rhr::experiment {

enum class Task {
  SpoonInCup,       ///< carry the held spoon over the cup's rim and let it go inside
  ReachGraspSpoon,  ///< reach the spoon on the table, close the hand on it and lift it
};
enum class Controller {
  Coupled,    ///< one 6-D policy over position and orientation (seed §4.3)
  Decoupled,  ///< a 3-D position policy and a 3-D orientation policy side by side
};

/// "spoon-in-cup", "reach-grasp-spoon"; std::invalid_argument for another name.
Task task_from_name(const std::string& name);
const char* task_name(Task task);
/// "coupled", "decoupled"; std::invalid_argument for another name.
Controller controller_from_name(const std::string& name);
const char* controller_name(Controller controller);

/// One trial's perturbation (seed §6.2.2).
struct Perturbation {
  enum Kind {
    None,         ///< the scene as taught
    MovedBefore,  ///< the target moved and turned before the start
    MovedDuring,  ///< the target's frame jumps once during the motion
    HeldBack,     ///< the hand held back for hold_s during the motion
  } kind = None;
  Eigen::Vector2d shift_m = Eigen::Vector2d::Zero();  ///< MovedBefore, MovedDuring
  double turn_rad = 0;                                ///< about the vertical
  double at_s = 0;    ///< MovedDuring: when the frame jumps; HeldBack: when the hold starts
  double hold_s = 0;  ///< HeldBack
  Eigen::Vector3d hold_force_n = Eigen::Vector3d::Zero();  ///< HeldBack, base frame
};
const char* perturbation_name(Perturbation::Kind kind);

/// Draws trial `index`'s perturbation from `seed`: one of the three kinds with equal odds,
/// moves within ±max_shift_m per axis, turns within ±max_turn_rad, holds of hold_s.
Perturbation draw_perturbation(std::uint64_t seed, int index, double max_shift_m = 0.05,
                               double max_turn_rad = 30 * 3.14159265358979323846 / 180,
                               double hold_s = 0.5);

/// Where the lab's objects stand and how big they are. The default is the teaching table of
/// models/scenes/arm_table.yaml with a spoon on a rest and a wide, open cup (an open
/// composite, so that something can be put into it).
struct LabLayout {
  Eigen::Vector2d spoon_xy = Eigen::Vector2d(0.11, -0.16);  ///< world, on its rest
  double spoon_yaw_rad = 0;
  bool with_cup = true;  ///< reach-grasp-spoon leaves the cup out
  Eigen::Vector2d cup_xy = Eigen::Vector2d(0.17, -0.03);
  double cup_yaw_rad = 0;
  double cup_inner_radius_m = 0.055;
  double cup_wall_m = 0.005;
  double cup_height_m = 0.05;
  double table_top_m = 0.30;
  /// The scene file's text for this layout (the table, the spoon, the cup).
  std::string scene_yaml() const;
};

/// One sample of the hand in the target's frame: position and rotation vector.
struct PathSample {
  double t_s = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();
};

struct TrialResult {
  int trial = 0;
  Perturbation perturbation;
  bool success = false;
  /// A reward in [0, 1] for refinement: 1 for a success, else less the farther it missed
  /// (the spoon from the cup's axis, the hand from the grasp point), 0 when the arm failed.
  double score = 0;
  std::string outcome;     ///< what ground truth showed, or why the trial failed
  std::string arm_status;  ///< the reproduction's end: completed, failed: reason
  Eigen::Vector3d object_final_world = Eigen::Vector3d::Zero();  ///< the spoon
  Eigen::Vector3d target_final_world = Eigen::Vector3d::Zero();  ///< the target frame's origin
  Eigen::Vector3d hand_final_world = Eigen::Vector3d::Zero();
  double duration_s = 0;         ///< simulated time of the reproduction
  double sim_time_s = 0;         ///< simulated time of the whole trial
  std::vector<PathSample> path;  ///< the reproduction in the target's final frame, 100 Hz
};

/// What the teacher showed and what the learner made of it.
struct Taught {
  std::vector<std::vector<PathSample>> demonstrations;  ///< in the target's frame, 100 Hz
  std::vector<double> end_errors_m;  ///< each demonstration's end from the teacher's goal
  /// Coupled: one 6-D model (position, rotation vector). Decoupled: position (3-D) then
  /// orientation (3-D rotation vector).
  std::vector<sdk::SkillModel> models;
  double sim_time_s = 0;
};

struct ExperimentOptions {
  Task task = Task::ReachGraspSpoon;
  Controller controller = Controller::Coupled;
  int trials = 10;
  std::uint64_t seed = 1;
  int demonstrations = 5;
  int components = 3;  ///< Gaussians per model
  /// The coupled model learns the rotation vector in metres, times this (m per rad), so
  /// that SEDS's one scale for the whole state does not make the position a tenth of the
  /// orientation; 1: radians as they are.
  double orientation_scale_m = 0.1;
  LabLayout layout;
  /// Where relative model paths (the robot's URDF) resolve; empty: the data search path.
  std::filesystem::path models_dir;
  /// Where the trials' scene files are written; empty: a fresh temporary directory.
  std::filesystem::path work_dir;
  bool record_paths = false;                         ///< keep each trial's path (for plots)
  std::function<void(const TrialResult&)> on_trial;  ///< after each trial
};

struct ExperimentResult {
  Taught taught;
  std::vector<TrialResult> trials;
  int successes = 0;
  double wall_time_s = 0;
  double sim_time_s = 0;  ///< teaching and every trial
};

/// The lab: makes plants, the teacher, the learner and the arm from the loader's plugins.
class TeachingLab {
 public:
  TeachingLab(const core::PluginLoader& loader, ExperimentOptions options);
  ~TeachingLab();
  TeachingLab(const TeachingLab&) = delete;
  TeachingLab& operator=(const TeachingLab&) = delete;

  const ExperimentOptions& options() const { return options_; }
  /// The demonstrations and the learned, certified models. Throws std::runtime_error when a
  /// model is not certified (with certify()'s reason).
  Taught teach();
  /// One trial of `models` (as teach() returns them) under `perturbation`, in `layout`. A
  /// simulation that throws while the trial runs makes a failed trial saying so.
  TrialResult trial(int index, const std::vector<sdk::SkillModel>& models,
                    const Perturbation& perturbation, const LabLayout& layout);
  TrialResult trial(int index, const std::vector<sdk::SkillModel>& models,
                    const Perturbation& perturbation) {
    return trial(index, models, perturbation, options_.layout);
  }

 private:
  TrialResult run_trial(int index, const std::vector<sdk::SkillModel>& models,
                        const Perturbation& perturbation, const LabLayout& layout);
  struct Impl;
  ExperimentOptions options_;
  std::unique_ptr<Impl> impl_;
};

/// The whole experiment: teach, learn, then options.trials trials.
ExperimentResult run_experiment(const core::PluginLoader& loader, const ExperimentOptions& options);

/// A trial as the JSON line.
std::string trial_json(const TrialResult& r, Task task, Controller controller);
/// The summary JSON line.
std::string summary_json(const ExperimentResult& r, Task task, Controller controller);

}  // namespace rhr::experiment
