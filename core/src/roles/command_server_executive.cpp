// The robot's executive (seed §5.1–5.2, issue 14 §1): GOTO, GRAB and DROP OBJECT and RUN
// BEHAVIOUR as tasks that drive the walker, the arm and the head together from what
// perception sees. A task is a list of object steps (one for a single command); each step
// runs through phases (search, walk, look, grasp, place), re-reads the world model as it
// goes and reports its progress as `NOTIFY STATE PROGRESS` lines (docs/rcp.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "command_server_detail.hpp"
#include "rhr/core/roles/command_server.hpp"
#include "rhr/sdk/kinematics.hpp"

namespace rhr::core {

using namespace cs;

namespace {

using rhr::sdk::kPi;

// Where GOTO OBJECT puts the object, in the base frame of the robot at the stand-off: far
// enough ahead that the toes keep clear of what the object stands on (a rock of up to
// 0.3 m), in front of the right hand. GRAB then steps in to the hand's work spot.
constexpr double kStandoffM = 0.22;
constexpr double kHandY = -0.07;
constexpr double kWorkX = 0.14;
constexpr double kToeClearanceM = 0.12;  // the toes 3.3 cm ahead of the base, and a margin
// Where the hand puts an object down, base frame: straight ahead of the right shoulder,
// whose roll cannot bring a raised hand inwards.
constexpr double kPlaceX = 0.15;
constexpr double kPlaceY = -0.11;
constexpr double kFrontFaceShare = 1.0;
constexpr double kArriveM = 0.035;  // the object within this of its spot: there
// A goal seen to move by more than kReplanM + kReplanShare × the distance left (or to turn
// by kReplanRad) is walked to anew, at most every kReplanPeriodS: each new request starts
// the walker's plan again, and perception's error grows with the distance (2 cm at 1.6 m).
constexpr double kReplanM = 0.05;
constexpr double kReplanShare = 0.1;
constexpr double kReplanRad = 5.0 * kPi / 180.0;
constexpr double kReplanPeriodS = 3.0;
constexpr double kReplanNearM = 0.3;  // nearer than this, the look at the stand-off corrects
// Off: a plan replaced mid-stride round a crater's corner felled the robot carrying the
// antenna (twice, by the third crater); the looks at the end of each leg re-detect.
constexpr bool kReplanWhileWalking = false;
constexpr double kFarM = 0.8;   // farther than this, the heading follows the object
constexpr double kLookS = 0.8;  // standing still at the approach, looking
// GOTO from afar walks first to an approach point this far before the object, where the
// whole of it is in the cameras' view, and measures it there.
constexpr double kApproachM = 0.6;
constexpr double kApproachSlackM = 0.15;
constexpr double kLegM = 3.0;
constexpr int kRetreatSteps = 2;  // backwards after a grasp or a placing
// What an object was taken from or put on is walked round at its radius plus this much
// (the robot's half width and a margin); a detour leg ends kDetourMarginM beyond that.
constexpr double kBodyClearanceM = 0.18;
constexpr double kSupportRadiusM = 0.15;  // a rock under a picked object, unknown in size
constexpr double kDetourMarginM = 0.08;
constexpr int kMaxDetours = 3;
constexpr std::size_t kMaxObstacles = 16;
constexpr double kRetreatStepM = 0.1;
constexpr int kMaxLegs = 20;
constexpr int kRetries = 4;                 // shorter legs after a keep-out refused one
constexpr double kSearchTurnRad = kPi / 3;  // the cameras' horizontal field of view
constexpr int kSearchTurns = 6;
constexpr double kProgressPeriodS = 1.0;
constexpr double kGraspBelowTopM = 0.02;  // a grasp closes this far below the object's top
constexpr double kPlaceClearanceM = 0.02;
constexpr double kPlaceMarginM = 0.01;
constexpr double kHeadRateRadS = 1.0;
// The head starts to turn once the walker has run this many updates: a head servo's first
// jolt is felt by the IMU, whose first reading the walker takes as the torso's attitude.
constexpr std::uint64_t kHeadAfterWalkerUpdates = 200;
// The head's pan and tilt axes in the base frame (HOAP-3: neck and tilt joint).
const Eigen::Vector3d kHeadPivot(-0.02, 0, 0.228);

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

Eigen::Vector2d rotate(double theta, const Eigen::Vector2d& v) {
  const double c = std::cos(theta), s = std::sin(theta);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

// A store record's `size`: "x y z" or one number, m; zero when absent or unreadable.
Eigen::Vector3d size_of(const std::optional<sdk::ObjectRecord>& record) {
  if (!record) return Eigen::Vector3d::Zero();
  const auto it = record->attributes.find("size");
  if (it == record->attributes.end()) return Eigen::Vector3d::Zero();
  std::istringstream in(it->second);
  double a = 0, b = 0, c = 0;
  if (!(in >> a)) return Eigen::Vector3d::Zero();
  if (!(in >> b >> c)) b = c = a;
  const Eigen::Vector3d out(a, b, c);
  return out.allFinite() && out.minCoeff() >= 0 ? out : Eigen::Vector3d::Zero();
}

// The ground's height in the base frame, from the soles' frames at the encoders' angles;
// nullopt for a model without them.
std::optional<double> ground_in_base(const sdk::Plant& plant) {
  try {
    const sdk::RobotModel model = sdk::RobotModel::from_urdf_string(plant.robot_description());
    if (!model.has_link("l_sole") || !model.has_link("r_sole")) return std::nullopt;
    const auto& names = plant.joint_names();
    const Eigen::VectorXd encoders = plant.sensors().encoders;
    Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.dof()));
    for (std::size_t i = 0; i < names.size() && i < static_cast<std::size_t>(encoders.size());
         ++i) {
      if (const auto k = model.joint_index(names[i])) {
        q[static_cast<Eigen::Index>(*k)] = encoders[static_cast<Eigen::Index>(i)];
      }
    }
    return 0.5 * (model.link_pose(q, "l_sole").translation().z() +
                  model.link_pose(q, "r_sole").translation().z());
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace

class CommandServer::Action {
 public:
  enum class Task { Goto, Grab, Drop };
  struct Step {
    Task task;
    std::string object;
  };
  enum class Phase { Begin, Search, Walk, Look, Grasp, Place, Release, Retreat, Done };

  std::vector<Step> steps;
  std::string behaviour;  // empty: one command
  std::size_t current = 0;

  // The step in progress.
  Phase phase = Phase::Begin;
  double phase_s = 0;
  bool legs = false;  // the walker works on a request of this step
  bool arm = false;   // the arm does
  int turns = 0;
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();  // odometry frame, the feet's middle
  Eigen::Vector2d spot = Eigen::Vector2d::Zero();  // where the walk puts the object, base frame
  bool final_leg = false;  // the walk to the stand-off (or the work spot): no replanning
  bool leg = false;        // a leg towards a far object
  bool detour = false;     // a leg round an obstacle
  int detours = 0;
  double leg_scale = 1;
  int retries = 0;
  int legs_walked = 0;
  Eigen::Vector3d target_at = Eigen::Vector3d::Zero();  // the estimate the walk is for
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();        // of the positions seen during a look
  int count = 0;
  double last_seen_s = -1;
  double heading = 0;
  bool planned = false;
  double plan_s = -1;
  double plan_seen_s = -1;
  double start_left_m = 0;
  double look_until_s = 0;
  Eigen::Vector2d seen_at =
      Eigen::Vector2d::Constant(std::nan(""));  // base frame, at the last look
  double last_report_s = -std::numeric_limits<double>::infinity();
  Phase reported = Phase::Done;
  std::optional<double> head_pan, head_tilt;  // commanded

  const Step& step() const { return steps[current]; }
  std::string what() const {
    const char* verb = step().task == Task::Goto   ? "GOTO"
                       : step().task == Task::Grab ? "GRAB"
                                                   : "DROP";
    return std::string(verb) + " " + object_ref(step().object);
  }
  void enter(Phase p, double t_s) {
    phase = p;
    phase_s = t_s;
  }
  static const char* name(Phase p) {
    switch (p) {
      case Phase::Begin:
        return "locating";
      case Phase::Search:
        return "searching";
      case Phase::Walk:
        return "walking";
      case Phase::Look:
        return "looking";
      case Phase::Grasp:
        return "grasping";
      case Phase::Place:
        return "placing";
      case Phase::Release:
        return "releasing";
      case Phase::Retreat:
        return "backing";
      case Phase::Done:
        return "done";
    }
    return "?";
  }
};

void CommandServer::object_task(Session& s, std::uint64_t id, const rcp::Command& command) {
  using Task = Action::Task;
  auto action = std::make_shared<Action>();
  if (const auto* g = std::get_if<rcp::GotoObject>(&command)) {
    action->steps.push_back({Task::Goto, g->object});
  } else if (const auto* grab = std::get_if<rcp::GrabObject>(&command)) {
    action->steps.push_back({Task::Grab, grab->object});
  } else {
    action->steps.push_back({Task::Drop, std::get<rcp::DropObject>(command).object});
  }
  const Action::Step& step = action->steps.front();
  // An object is found by perception; without it the server cannot know where it is. A
  // DROP needs it only to find a place, and releases in place without one.
  if (!world_ && step.task != Task::Drop) {
    const std::string name = step.task == Task::Goto ? "GOTO" : "GRAB";
    ko(s, id, rcp::code::kUnavailable,
       name +
           " OBJECT needs a perception component to locate the object, which this robot's "
           "command server does not have");
    return;
  }
  Running r;
  r.action = std::move(action);
  enqueue(s, id, std::move(r));
}

void CommandServer::run_behaviour(Session& s, std::uint64_t id, const std::string& name) {
  using Task = Action::Task;
  if (!may_move(s, id, "RUN BEHAVIOUR")) return;
  std::optional<sdk::Behaviour> b;
  try {
    b = store_->get_behaviour(name);
  } catch (const std::exception& e) {
    ko(s, id, rcp::code::kStoreFailed,
       "the store cannot read behaviour '" + name + "': " + e.what());
    return;
  }
  if (!b) {
    ko(s, id, rcp::code::kNoSuchItem, "the store has no behaviour '" + name + "'");
    return;
  }
  if (b->steps.empty()) {
    ko(s, id, rcp::code::kBadArgument, "behaviour '" + name + "' has no steps");
    return;
  }
  auto action = std::make_shared<Action>();
  action->behaviour = name;
  for (std::size_t i = 0; i < b->steps.size(); ++i) {
    const auto& st = b->steps[i];
    std::string task = st.task;
    std::transform(task.begin(), task.end(), task.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    const std::string where = "behaviour '" + name + "' step " + std::to_string(i + 1) + " (" +
                              st.task + " " + object_ref(st.object_id) + ")";
    if (!rcp::is_name(st.object_id)) {
      ko(s, id, rcp::code::kBadArgument, where + ": the object id is not a name");
      return;
    }
    Task t;
    if (task == "goto") {
      t = Task::Goto;
    } else if (task == "grab") {
      t = Task::Grab;
    } else if (task == "drop") {
      t = Task::Drop;
    } else {
      ko(s, id, rcp::code::kUnavailable,
         where + ": the executive runs the tasks goto, grab and drop, not '" + st.task + "'");
      return;
    }
    if ((t == Task::Goto && !locomotion_) || (t != Task::Goto && !manipulation_)) {
      ko(s, id, rcp::code::kUnavailable,
         where + ": needs a " + (t == Task::Goto ? "locomotion" : "manipulation") +
             " component, which this graph does not have");
      return;
    }
    if (t != Task::Drop && !world_) {
      ko(s, id, rcp::code::kUnavailable,
         where + ": needs a perception component to locate the object");
      return;
    }
    action->steps.push_back({t, st.object_id});
  }
  Running r;
  r.action = std::move(action);
  enqueue(s, id, std::move(r));
}

bool CommandServer::tick_action(Running& r, Session* owner, double t_s, double dt) {
  using Task = Action::Task;
  using Phase = Action::Phase;
  Action& a = *r.action;
  const auto notify = [&](const std::string& name, const std::string& value) {
    for (auto& [sid, s] : sessions_) {
      if (s.connected) send_to(s, rcp::NotifyState{name, value});
    }
  };
  const auto behaviour_step = [&](const std::string& state) {
    if (a.behaviour.empty()) return;
    notify("BEHAVIOUR", std::to_string(r.id) + " " + a.behaviour +
                            " step=" + std::to_string(a.current + 1) + "/" +
                            std::to_string(a.steps.size()) + " " + a.what() + " " + state);
  };
  // Ends the task: stops what the step still runs and replies; true.
  const auto fail = [&](int code, const std::string& why) {
    if (a.legs && locomotion_ && locomotion_->status() == sdk::MotionStatus::Running) {
      locomotion_->request(sdk::LocomotionRequest::stop());
    }
    if (a.arm && manipulation_ && manipulation_->status() == sdk::MotionStatus::Running) {
      manipulation_->request(sdk::ManipulationRequest::stop());
    }
    behaviour_step("failed " + std::to_string(code) + " " + why);
    const std::string prefix = a.behaviour.empty()
                                   ? a.what() + ": "
                                   : "behaviour '" + a.behaviour + "' step " +
                                         std::to_string(a.current + 1) + " (" + a.what() + "): ";
    if (owner) ko(*owner, r.id, code, prefix + why);
    return true;
  };
  // Read again once the walker has been updated this tick.
  sdk::Pose2D odometry = locomotion_ ? locomotion_->odometry() : sdk::Pose2D{};
  const Eigen::Vector2d offset = world_ ? world_->base_offset() : Eigen::Vector2d::Zero();
  sdk::Pose2D base = world_ ? world_->base_pose(odometry) : odometry;
  const Action::Step& step = a.step();
  const SeenObject* seen = world_ ? world_->find(step.object) : nullptr;
  const auto record = [&](const std::string& object) -> std::optional<sdk::ObjectRecord> {
    if (!store_) return std::nullopt;
    try {
      return store_->get_object(object);
    } catch (const std::exception&) {
      return std::nullopt;
    }
  };

  try {
    if (!r.started) {
      r.started = true;
      if (owner) ok(*owner, r.id, rcp::Progress::Started);
      a.enter(Phase::Begin, t_s);
      behaviour_step("started");
    }

    // The components this step works with, at the control rate.
    if (locomotion_ && (a.legs || locomotion_->status() == sdk::MotionStatus::Running)) {
      plant_.command(
          locomotion_->update(plant_.joint_state(), plant_.sensors(), dt, plant_.joint_names()));
      ++walker_updates_;
      odometry = locomotion_->odometry();
      base = world_ ? world_->base_pose(odometry) : odometry;
    }
    if (manipulation_ && a.arm) {
      plant_.command(
          manipulation_->update(plant_.joint_state(), plant_.sensors(), dt, plant_.joint_names()));
    }

    // The head looks at the object (or ahead, while it searches), so that perception keeps
    // it in view as the robot comes near and looks down on it.
    if (!head_) head_ = find_head_joints(plant_);
    if (!locomotion_ || walker_updates_ >= kHeadAfterWalkerUpdates) {
      double pan = 0, tilt = -0.15;
      if (seen && a.phase != Phase::Search) {
        const Eigen::Vector3d p = world_->in_base(seen->position, odometry) - kHeadPivot;
        pan = std::atan2(p.y(), p.x());
        tilt = std::atan2(p.z(), std::hypot(p.x(), p.y()));
      }
      sdk::JointCommand head;
      const auto state = plant_.joint_state();
      const auto aim = [&](const std::optional<std::size_t>& joint, double sign, double angle,
                           std::optional<double>& commanded) {
        if (!joint) return;
        const auto limits = plant_.joint_limits()[*joint];
        const double target = std::clamp(sign * angle, limits.lower, limits.upper);
        if (!commanded) commanded = state.position[static_cast<Eigen::Index>(*joint)];
        const double most = kHeadRateRadS * dt;
        *commanded += std::clamp(target - *commanded, -most, most);
        head.add(*joint, sdk::JointMode::Position, *commanded);
      };
      aim(head_->pan, head_->pan_sign, pan, a.head_pan);
      aim(head_->tilt, head_->tilt_sign, tilt, a.head_tilt);
      if (head.size()) plant_.command(head);
    }

    // Where the object is: as measured at the last approach (the whole object in view, from
    // kApproachM), else as perception last saw it. Seen from nearer, a tall object's image
    // runs off the cameras' and its estimate with it.
    const auto where = [&](const std::string& object) -> std::optional<Eigen::Vector3d> {
      if (const auto it = anchors_.find(object); it != anchors_.end()) return it->second;
      if (const SeenObject* o = world_ ? world_->find(object) : nullptr) return o->position;
      return std::nullopt;
    };
    // The walk that puts the object at `spot` in the base frame.
    const auto plan = [&](const Eigen::Vector2d& spot, const Eigen::Vector3d& at,
                          bool keep_heading) {
      const Eigen::Vector2d p = at.head<2>();
      const Eigen::Vector2d from(base.x, base.y);
      const Eigen::Vector2d d = p - from;
      if (keep_heading && d.norm() <= kFarM) {
        if (!a.planned) a.heading = base.theta;
      } else {
        // Walking straight at a heading that ends with the object on the spot: the spot's
        // side offset seen from afar turns the heading off the bearing by asin(y / n).
        const double n = d.norm();
        const double off = n > spot.norm() ? std::asin(std::clamp(spot.y() / n, -1.0, 1.0)) : 0;
        a.heading = wrap(std::atan2(d.y(), d.x()) - off);
      }
      const Eigen::Vector2d base_goal = p - rotate(a.heading, spot);
      a.goal = base_goal - rotate(a.heading, offset);
      a.spot = spot;
      a.planned = true;
      a.plan_s = t_s;
      a.plan_seen_s = seen ? seen->seen_s : -1;
    };
    const auto walk = [&](bool final_leg) {
      sdk::LocomotionRequest req;
      req.type = sdk::LocomotionRequest::GoTo;
      req.x = a.goal.x();
      req.y = a.goal.y();
      req.heading_rad = a.heading;
      locomotion_->request(req);
      a.legs = true;
      a.final_leg = final_leg;
      a.start_left_m =
          std::max(a.start_left_m, std::hypot(a.goal.x() - odometry.x, a.goal.y() - odometry.y));
      a.enter(Phase::Walk, t_s);
    };
    const auto look = [&]() {
      a.sum.setZero();
      a.count = 0;
      a.last_seen_s = -1;
      a.look_until_s = t_s + kLookS;
      a.enter(Phase::Look, t_s);
    };
    // GOTO: from afar, first to where the whole object is in view, in legs of at most
    // kLegM with a look at the end of each (perception's error grows as the distance
    // squared: the antenna site 10 m away is seen 2 m short); near, look from here.
    const auto go_for = [&](const Eigen::Vector3d& at) {
      a.target_at = at;
      const Eigen::Vector2d from(base.x, base.y);
      const Eigen::Vector2d d = at.head<2>() - from;
      const double n = d.norm();
      if (n <= kApproachM + kApproachSlackM) {
        look();
        return;
      }
      const double leg = kLegM * a.leg_scale;
      // Round what the robot took an object from or put one on: its feet would meet it.
      const Eigen::Vector2d end = at.head<2>() - d / n * kApproachM;
      for (const auto& [where_at, radius] : obstacles_) {
        if (a.detours >= kMaxDetours) break;
        const Eigen::Vector2d seg = end - from;
        const double u =
            std::clamp((where_at - from).dot(seg) / std::max(seg.squaredNorm(), 1e-9), 0.0, 1.0);
        const Eigen::Vector2d closest = from + u * seg;
        if (u <= 0 || u >= 1 || (closest - where_at).norm() >= radius) continue;
        Eigen::Vector2d side(-seg.y(), seg.x());
        side.normalize();
        if ((closest - where_at).dot(side) < 0) side = -side;
        const Eigen::Vector2d w = where_at + side * (radius + kDetourMarginM);
        a.heading = std::atan2(w.y() - from.y(), w.x() - from.x());
        a.goal = w - rotate(a.heading, offset);
        a.planned = true;
        a.plan_s = t_s;
        a.plan_seen_s = seen ? seen->seen_s : -1;
        a.leg = a.detour = true;
        ++a.detours;
        walk(false);
        return;
      }
      a.detour = false;
      if (n - kApproachM > leg) {
        a.heading = std::atan2(d.y(), d.x());
        a.goal = from + d / n * leg - rotate(a.heading, offset);
        a.spot = Eigen::Vector2d::Zero();
        a.planned = true;
        a.plan_s = t_s;
        a.plan_seen_s = seen ? seen->seen_s : -1;
        a.leg = true;
      } else {
        plan({kApproachM * std::min(1.0, a.leg_scale + 0.25), kHandY}, at, false);
        a.leg = false;
      }
      walk(false);
    };
    const auto in_base = [&](const Eigen::Vector3d& p) { return world_->in_base(p, odometry); };
    const auto locomotion_failed = [&]() {
      const sdk::LocomotionFailure f = locomotion_->failure();
      std::string why = "locomotion could not complete it";
      if (f.reason != sdk::LocomotionFailure::None) {
        why = std::string("locomotion: ") + sdk::to_string(f.reason) +
              (f.detail.empty() ? "" : ": " + f.detail);
      }
      return fail(rcp::code::kMotionFailed, "not reachable: the stand-off (" +
                                                fixed(a.goal.x(), 3) + ", " + fixed(a.goal.y(), 3) +
                                                ") before " + object_ref(step.object) + ": " + why);
    };
    const auto manipulation_failed = [&]() {
      const sdk::ManipulationFailure f = manipulation_->failure();
      std::string why = "manipulation could not complete it";
      if (f.reason != sdk::ManipulationFailure::None) {
        why = std::string("manipulation: ") + sdk::to_string(f.reason) +
              (f.detail.empty() ? "" : ": " + f.detail);
      }
      return fail(rcp::code::kMotionFailed, why);
    };
    const auto step_done = [&]() {
      a.legs = a.arm = false;
      behaviour_step("completed");
      if (a.current + 1 < a.steps.size()) {
        ++a.current;
        const double keep_report = a.last_report_s;
        const auto pan = a.head_pan, tilt = a.head_tilt;
        a.enter(Phase::Begin, t_s);
        a.turns = a.retries = a.legs_walked = a.detours = 0;
        a.leg_scale = 1;
        a.planned = false;
        a.start_left_m = 0;
        a.last_report_s = keep_report;
        a.head_pan = pan;
        a.head_tilt = tilt;
        a.seen_at = Eigen::Vector2d::Constant(std::nan(""));
        behaviour_step("started");
        return false;
      }
      a.enter(Phase::Done, t_s);
      return true;
    };
    // GRAB: close the hand a little below the object's top (a cup's rim, the antenna's
    // ball); perception gives no orientation, so the hand's is free.
    const auto grasp = [&](const Eigen::Vector3d& at) {
      if (!manipulation_) return fail(rcp::code::kUnavailable, "no manipulation component");
      const Eigen::Vector3d size = size_of(record(step.object));
      const double below = std::min(kGraspBelowTopM, 0.5 * size.z());
      sdk::ManipulationRequest req;
      req.type = sdk::ManipulationRequest::Grasp;
      req.object = step.object;
      req.frame = sdk::kBaseFrame;
      req.target = Eigen::Isometry3d::Identity();
      req.target.translation() = in_base(at) + Eigen::Vector3d(0, 0, 0.5 * size.z() - below);
      req.position_only = true;
      req.tolerance_m = 0.01;
      manipulation_->request(req);
      a.arm = true;
      held_hang_m_ = size.z() - below;
      a.enter(Phase::Grasp, t_s);
      return false;
    };
    // GOTO or GRAB at its spot.
    const auto arrived = [&]() {
      if (step.task == Task::Grab) {
        const auto at = where(step.object);
        if (!at)
          return fail(rcp::code::kMotionFailed,
                      "not seen: " + object_ref(step.object) + " went out of sight");
        return grasp(*at);
      }
      // A place (an object whose record says `role: place`) is where the next DROP puts
      // what the hand holds.
      const auto rec = record(step.object);
      bool is_place = false;
      if (rec) {
        const auto role = rec->attributes.find("role");
        is_place = role != rec->attributes.end() && role->second == "place";
      }
      place_ = is_place ? step.object : "";
      if (step_done()) {
        if (owner) ok(*owner, r.id, rcp::Progress::Completed);
        return true;
      }
      return false;
    };

    switch (a.phase) {
      case Phase::Begin: {
        if (step.task == Task::Drop) {
          if (!manipulation_) return fail(rcp::code::kUnavailable, "no manipulation component");
          const auto place = place_.empty() ? std::nullopt : where(place_);
          sdk::ManipulationRequest req;
          req.type = sdk::ManipulationRequest::Release;
          req.release_in_place = true;
          if (place && world_ && held_ == step.object) {
            // On the place the robot went to: above its top by the held object's hang,
            // as near the hand's work spot as keeps the object on the place.
            const Eigen::Vector3d p = in_base(*place);
            const Eigen::Vector3d place_size = size_of(record(place_));
            const Eigen::Vector3d held_size = size_of(record(held_));
            const double room =
                std::max(0.0, 0.5 * std::min(place_size.x(), place_size.y()) -
                                  0.5 * std::max(held_size.x(), held_size.y()) - kPlaceMarginM);
            Eigen::Vector2d d = Eigen::Vector2d(kPlaceX, kPlaceY) - p.head<2>();
            if (d.norm() > room) d *= room / d.norm();
            const Eigen::Vector2d xy = p.head<2>() + d;
            // The place stands on the ground: its top is its height above the soles (seen
            // from above, its estimated centre is high by up to half of that).
            const auto ground = ground_in_base(plant_);
            const double top = ground && place_size.z() > 0 ? *ground + place_size.z()
                                                            : p.z() + 0.5 * place_size.z();
            const double z = top + held_hang_m_ + kPlaceClearanceM;
            req.release_in_place = false;
            req.frame = sdk::kBaseFrame;
            req.target = Eigen::Isometry3d::Identity();
            req.target.translation() = Eigen::Vector3d(xy.x(), xy.y(), z);
            req.position_only = true;
            req.tolerance_m = 0.01;
            a.enter(Phase::Place, t_s);
          } else {
            a.enter(Phase::Release, t_s);
          }
          manipulation_->request(req);
          a.arm = true;
          break;
        }
        if (step.task == Task::Grab) {
          const auto at = where(step.object);
          if (!at) {
            return fail(rcp::code::kMotionFailed,
                        "not seen: perception has not seen " + object_ref(step.object) +
                            " (QUERY SENSOR [objects] lists what it has seen)");
          }
          // Not at the hand's work spot: step in (or back) first.
          const Eigen::Vector3d p = in_base(*at);
          if (locomotion_ && (p.head<2>() - Eigen::Vector2d(kWorkX, kHandY)).norm() > kArriveM) {
            plan({kWorkX, kHandY}, *at, true);
            walk(true);
            break;
          }
          if (arrived()) return true;
          break;
        }
        anchors_.erase(step.object);  // measured again on the way
        if (!seen) {
          sdk::LocomotionRequest turn;
          turn.type = sdk::LocomotionRequest::Turn;
          turn.angle_rad = kSearchTurnRad;
          locomotion_->request(turn);
          a.legs = true;
          a.enter(Phase::Search, t_s);
          break;
        }
        go_for(seen->position);
        break;
      }
      case Phase::Search: {
        if (seen) {  // the walker replans from the step of the turn in progress
          go_for(seen->position);
          break;
        }
        const auto status = locomotion_->status();
        if (status == sdk::MotionStatus::Running) break;
        if (status == sdk::MotionStatus::Failed) return locomotion_failed();
        // Each turn ends with a look: perception needs a few frames of the new view.
        if (a.look_until_s < a.phase_s) a.look_until_s = t_s + kLookS;
        if (t_s < a.look_until_s) break;
        if (++a.turns >= kSearchTurns) {
          return fail(rcp::code::kMotionFailed, "not seen: " + object_ref(step.object) +
                                                    " is nowhere in view; the robot " +
                                                    "turned all around at (" + fixed(base.x, 2) +
                                                    ", " + fixed(base.y, 2) + ") looking for it");
        }
        sdk::LocomotionRequest turn;
        turn.type = sdk::LocomotionRequest::Turn;
        turn.angle_rad = kSearchTurnRad;
        locomotion_->request(turn);
        a.enter(Phase::Search, t_s);
        break;
      }
      case Phase::Walk: {
        const auto status = locomotion_->status();
        if (status == sdk::MotionStatus::Failed && !a.final_leg && a.retries < kRetries &&
            locomotion_->failure().reason == sdk::LocomotionFailure::Unreachable) {
          // A leg or an approach point in a keep-out area: a shorter one.
          ++a.retries;
          a.leg_scale *= 0.6;
          go_for(a.target_at);
          break;
        }
        if (status == sdk::MotionStatus::Failed) return locomotion_failed();
        if (status == sdk::MotionStatus::Stopped) {
          return fail(rcp::code::kBusy, "locomotion stopped");
        }
        if (status == sdk::MotionStatus::Completed) {
          if (a.detour) {
            go_for(a.target_at);
            break;
          }
          if (!a.final_leg) {
            look();
            break;
          }
          if (arrived()) return true;
          break;
        }
        // Seen again on the way to the approach: a goal that moved is walked to anew (the
        // walker replans from the step in progress).
        const double left = std::hypot(a.goal.x() - odometry.x, a.goal.y() - odometry.y);
        if (kReplanWhileWalking && !a.final_leg && !a.leg && seen && seen->seen_s > a.plan_seen_s &&
            t_s - a.plan_s >= kReplanPeriodS && left > kReplanNearM) {
          const Eigen::Vector2d old_goal = a.goal;
          const double old_heading = a.heading;
          plan(a.spot, seen->position, true);
          if ((a.goal - old_goal).norm() > kReplanM + kReplanShare * left ||
              std::abs(wrap(a.heading - old_heading)) > kReplanRad) {
            walk(false);
          } else {
            a.goal = old_goal;
            a.heading = old_heading;
          }
        }
        break;
      }
      case Phase::Look: {
        // Standing at the approach, the head on the object: the mean of the frames.
        if (seen && seen->seen_s > a.last_seen_s && seen->seen_s >= a.phase_s) {
          a.sum += seen->position;
          ++a.count;
          a.last_seen_s = seen->seen_s;
        }
        if (t_s < a.look_until_s) break;
        if (a.count == 0 && !seen) {
          return fail(rcp::code::kMotionFailed,
                      "not seen: " + object_ref(step.object) + " went out of sight");
        }
        const Eigen::Vector3d at = a.count > 0 ? Eigen::Vector3d(a.sum / a.count) : seen->position;
        const double n = (at.head<2>() - Eigen::Vector2d(base.x, base.y)).norm();
        if (n > kApproachM + kApproachSlackM) {  // still far: another leg
          if (++a.legs_walked > kMaxLegs) {
            return fail(rcp::code::kMotionFailed,
                        "not reachable: after " + std::to_string(kMaxLegs) + " legs " +
                            object_ref(step.object) + " is still " + fixed(n, 2) + " m away");
          }
          go_for(at);
          break;
        }
        // Stereo triangulates what faces the cameras: a place, wide and low, is seen by its
        // front face and top, its estimate short of its middle (the antenna site's by about
        // 10 cm of its 15 cm half depth from 0.6 m); it is moved on by the half depth.
        const auto rec = record(step.object);
        const Eigen::Vector3d size = size_of(rec);
        Eigen::Vector3d at_mid = at;
        if (rec && rec->attributes.count("role") && rec->attributes.at("role") == "place" &&
            n > 1e-6) {
          const Eigen::Vector2d ray = (at.head<2>() - Eigen::Vector2d(base.x, base.y)) / n;
          at_mid.head<2>() += ray * kFrontFaceShare * 0.5 * std::min(size.x(), size.y());
        }
        anchors_[step.object] = at_mid;
        a.seen_at = in_base(at_mid).head<2>();
        // A large object (a place) keeps the toes off its edge.
        const double standoff =
            std::max(kStandoffM, 0.5 * std::max(size.x(), size.y()) + kToeClearanceM);
        plan({standoff, kHandY}, at_mid, true);
        walk(true);
        break;
      }
      case Phase::Grasp:
      case Phase::Place:
      case Phase::Release: {
        const auto status = manipulation_->status();
        if (status == sdk::MotionStatus::Running) break;
        if (status == sdk::MotionStatus::Failed) {
          if (a.phase == Phase::Grasp) held_.clear();
          return manipulation_failed();
        }
        if (status == sdk::MotionStatus::Stopped)
          return fail(rcp::code::kBusy, "manipulation stopped");
        if (a.phase == Phase::Grasp) {
          held_ = step.object;
          if (const auto at = where(step.object)) {
            obstacles_.emplace_back(at->head<2>(), kSupportRadiusM + kBodyClearanceM);
          }
          anchors_.erase(step.object);  // it goes with the hand now
        } else {
          if (a.phase == Phase::Place) {
            if (const auto at = where(place_)) {
              const Eigen::Vector3d size = size_of(record(place_));
              obstacles_.emplace_back(at->head<2>(), 0.5 * size.head<2>().norm() + kBodyClearanceM);
            }
          }
          held_.clear();
          place_.clear();
        }
        while (obstacles_.size() > kMaxObstacles) obstacles_.erase(obstacles_.begin());
        // Back off what the object stood on (or now stands on): the next walk may start
        // towards it or turn beside it, and its feet would meet the rock.
        if (locomotion_ && a.phase != Phase::Release) {
          sdk::LocomotionRequest back;
          back.type = sdk::LocomotionRequest::Walk;
          back.steps = -kRetreatSteps;
          back.step_length_m = kRetreatStepM;
          locomotion_->request(back);
          a.legs = true;
          a.enter(Phase::Retreat, t_s);
          break;
        }
        if (step_done()) {
          if (owner) ok(*owner, r.id, rcp::Progress::Completed);
          return true;
        }
        break;
      }
      case Phase::Retreat: {
        const auto status = locomotion_->status();
        if (status == sdk::MotionStatus::Running) break;
        if (status == sdk::MotionStatus::Failed) return locomotion_failed();
        if (status == sdk::MotionStatus::Stopped)
          return fail(rcp::code::kBusy, "locomotion stopped");
        if (step_done()) {
          if (owner) ok(*owner, r.id, rcp::Progress::Completed);
          return true;
        }
        break;
      }
      case Phase::Done:
        return true;
    }
  } catch (const std::exception& e) {
    return fail(rcp::code::kMotionFailed, e.what());
  }

  // Progress, at each change of phase and once a second of clock time.
  if (a.phase != a.reported || t_s - a.last_report_s >= kProgressPeriodS) {
    a.reported = a.phase;
    a.last_report_s = t_s;
    std::string text = std::to_string(r.id) + " " + a.what() + " phase=" + Action::name(a.phase);
    if (a.phase == Phase::Walk && a.start_left_m > 0) {
      const double left = std::hypot(a.goal.x() - odometry.x, a.goal.y() - odometry.y);
      const double done = std::clamp(1.0 - left / a.start_left_m, 0.0, 1.0);
      text += " done=" + fixed(100 * done, 0) + "% left=" + fixed(left, 2) + "m";
    } else if (a.phase == Phase::Search) {
      text += " turned=" + fixed(a.turns * kSearchTurnRad * 180 / kPi, 0) + "deg";
    }
    // Where the object was at the last look, in the base frame: the console sees how near.
    if (a.seen_at.allFinite()) {
      text += " seen_at=" + fixed(a.seen_at.x(), 3) + "," + fixed(a.seen_at.y(), 3);
    }
    if (!a.behaviour.empty()) {
      text += " behaviour=" + a.behaviour + " step=" + std::to_string(a.current + 1) + "/" +
              std::to_string(a.steps.size());
    }
    notify("PROGRESS", text);
  }
  return false;
}

}  // namespace rhr::core
