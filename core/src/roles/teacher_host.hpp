#pragma once
// Private to core: the host of a teacher role (seed §5.2–5.3). It owns the role's
// demonstrator, learner and optional manipulation, and works on a plant: its own, or that
// of the robot role it teaches (`teaches:`) when that robot runs in this process. With a
// store of interface 1.3 it serves the robots' skill requests: N kinaesthetic
// demonstrations on its plant, a skill learned from them in the object's frame, one
// reproduction checked from its own encoders, then the skill uploaded and the request
// closed in one store transaction.

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/task_space.hpp"
#include "role_host.hpp"

namespace rhr::core {

class TeacherHost final : public RoleHost {
 public:
  /// How often an idle teacher looks for open requests, s of clock time.
  static constexpr double kPollPeriodS = 0.2;
  /// How long the arm is held where its way back ends before the next motion, s.
  static constexpr double kReturnS = 0.4;
  /// The way back runs at this share of the recorded speed, so that the servos keep up.
  static constexpr double kRetraceSpeed = 0.5;
  /// Back when every joint of the arm is this near where the way back ends, rad ...
  static constexpr double kSettledRad = 0.02;
  /// ... or after this much longer, s.
  static constexpr double kSettleLimitS = 3;
  /// The local reproduction succeeds when the hand ends this near the skill's goal, m.
  static constexpr double kSuccessM = 0.02;
  /// The local reproduction's time limit, s.
  static constexpr double kReproductionTimeoutS = 15;

  TeacherHost(const RoleSpec& spec, HostServices services);
  ~TeacherHost() override;

  /// Finds the plant of the taught robot when the role has none of its own.
  void bind(const std::vector<RoleHost*>& hosts) override;
  void start(const std::map<std::string, std::unique_ptr<Link>>& links) override;
  void report(RunReport& out) const override;

  /// The plant demonstrations are recorded on: the role's own or the taught robot's; null
  /// when the taught robot runs in another process.
  sdk::Plant* plant() const { return plant_; }

  /// One teaching as it went, for the log and the run report.
  struct Lesson {
    std::int64_t request = 0;
    std::string object, task, reason;
    int demonstrations = 0;    ///< recorded for this request
    std::int64_t version = 0;  ///< uploaded; 0: failed
    std::string outcome;       ///< "uploaded v2", or why it failed
    double start_s = 0, end_s = -1;
  };
  const std::vector<Lesson>& lessons() const { return lessons_; }

 private:
  enum class Phase { Idle, Returning, Demonstrating, Reproducing };
  void tick(const sdk::TickContext& tc);
  void look_for_requests(double t_s);
  bool can_serve(const sdk::SkillRequest& request, Eigen::Isometry3d* target) const;
  void begin_lesson(const sdk::SkillRequest& request, const Eigen::Isometry3d& target, double t_s);
  void hold_rest(double t_s, Phase then);
  void begin_demonstration(double t_s);
  void end_demonstration(double t_s);
  void learn(double t_s);
  void end_reproduction(double t_s);
  void upload(double t_s);
  void fail(double t_s, const std::string& why);
  // Commands the arm's joints: Position to `q` (plant-ordered), or Passive (q null).
  void set_arm(sdk::JointMode mode, const Eigen::VectorXd* q);
  // Takes the arm back along the last motion's recording; true once back and settled.
  bool retrace(double t_s);
  Eigen::Vector3d hand_in_base() const;

  sdk::Plant* plant_ = nullptr;
  std::optional<sdk::RobotModel> model_;
  std::string link_ = "r_hand_tip";
  std::string demonstrated_task_;                  // the demonstrator's `task` parameter; "": any
  std::vector<std::size_t> arm_;                   // the joints on the chain to link_
  std::optional<sdk::JointTrajectory> last_path_;  // the last motion, to go back along
  Phase phase_ = Phase::Idle;
  Phase after_return_ = Phase::Demonstrating;
  double phase_start_s_ = 0;
  double next_poll_s_ = 0;
  std::set<std::int64_t> failed_;  // requests this host could not serve; left open
  std::map<std::string, Eigen::Vector3d> lab_objects_;  // base frame, as set up at start
  // The lesson in progress.
  sdk::SkillRequest request_;
  Eigen::Isometry3d target_ = Eigen::Isometry3d::Identity();
  int next_demo_ = 0;
  std::optional<sdk::JointRecorder> recorder_;
  std::vector<sdk::JointTrajectory> round_;
  sdk::SkillModel skill_;
  double reproduction_error_m_ = -1;
  // Earlier rounds per (object, task): a refinement adds to them.
  std::map<std::pair<std::string, std::string>, std::vector<sdk::JointTrajectory>> taught_;
  int next_trajectory_id_ = 0;
  std::vector<Lesson> lessons_;
};

}  // namespace rhr::core
