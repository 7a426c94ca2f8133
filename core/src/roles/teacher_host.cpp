#include "teacher_host.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/stability.hpp"
#include "rhr/sdk/store_support.hpp"

namespace rhr::core {

namespace {

std::string skill_of(const sdk::SkillRequest& r) {
  return r.task + " of OBJECT(" + r.object_id + ") (request " + std::to_string(r.id) + ")";
}

std::string metres(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  return buf;
}

}  // namespace

TeacherHost::TeacherHost(const RoleSpec& spec, HostServices services)
    : RoleHost(spec, std::move(services)) {}

TeacherHost::~TeacherHost() = default;

void TeacherHost::bind(const std::vector<RoleHost*>& hosts) {
  plant_ = slots().plant;
  if (plant_ || spec().teaches.empty()) return;
  for (RoleHost* h : hosts) {
    if (h->name() == spec().teaches) plant_ = h->slots().plant;
  }
}

void TeacherHost::start(const std::map<std::string, std::unique_ptr<Link>>& links) {
  (void)links;
  if (plant_) {
    log().info("teaching on the plant of role '{}'", slots().plant ? name() : spec().teaches);
  } else if (!spec().teaches.empty()) {
    log().info("robot '{}' runs in another process: demonstrations need a plant of this role",
               spec().teaches);
  }
  sdk::Store* store = services().store;
  const sdk::Version v = services().store_version;
  if (!plant_ || !store || !slots().demonstrator || !slots().learner) {
    if (!store) log().info("no store in the graph: no skill requests to serve");
    return;
  }
  if (v.major != sdk::Store::interface_version.major || v.minor < 3) {
    log().warn(
        "the store is built against rhr.store {}, which keeps no skill requests (1.3): "
        "nothing to serve",
        v.str());
    return;
  }
  // What the demonstrator shows and with which link, as its parameters say.
  for (const auto& c : spec().components) {
    if (c.slot_kind != sdk::Kind::Demonstrator) continue;
    if (c.params.has("task")) demonstrated_task_ = c.params.get_string("task");
    if (c.params.has("link")) link_ = c.params.get_string("link");
  }
  try {
    model_ = sdk::RobotModel::from_urdf_string(plant_->robot_description(), name() + ".plant");
    for (std::size_t j : model_->chain(link_)) {
      arm_.push_back(plant_->joint_index(model_->joint_names()[j]));
    }
  } catch (const std::exception& e) {
    throw RuntimeError("roles." + name() + ": the demonstrator's link '" + link_ +
                       "' is not in the plant's model: " + e.what());
  }
  if (!(plant_->capabilities() & sdk::Plant::kPassiveMode) ||
      !(plant_->capabilities() & sdk::Plant::kExternalWrench)) {
    log().warn(
        "the plant cannot be guided by hand (passive joints and external wrenches): "
        "nothing to serve");
    return;
  }
  // Where the lab's scene sets its objects up, in the robot's base frame, before anything
  // moves them (a reproduction may push the spoon; the demonstrator's goal stays).
  const sdk::GroundTruth gt = plant_->ground_truth();
  for (const auto& [id, pose] : gt.objects) {
    lab_objects_[id] = (gt.base.inverse() * pose).translation();
  }
  log().info("serving skill requests for {} ({} demonstrations a request, link {}){}",
             demonstrated_task_.empty() ? std::string("any task") : demonstrated_task_,
             slots().demonstrator->demonstration_count(), link_,
             slots().manipulation ? ", reproduced once with its manipulation" : "");
  services().executor->add(
      "roles." + name() + ".teach", [this](const sdk::TickContext& tc) { tick(tc); },
      1.0 / services().graph->step_s);
}

void TeacherHost::report(RunReport& out) const {
  for (const Lesson& l : lessons_) {
    out.teachings.push_back({name(), l.request, l.object, l.task, l.reason, l.demonstrations,
                             l.version, l.outcome, l.start_s, l.end_s});
  }
}

void TeacherHost::tick(const sdk::TickContext& tc) {
  const double t = tc.time_s;
  switch (phase_) {
    case Phase::Idle:
      if (t >= next_poll_s_) look_for_requests(t);
      return;
    case Phase::Returning:
      if (!retrace(t)) return;
      if (after_return_ == Phase::Idle) {
        phase_ = Phase::Idle;
      } else if (after_return_ == Phase::Demonstrating) {
        begin_demonstration(t);
      } else {
        sdk::ManipulationRequest r;
        r.type = sdk::ManipulationRequest::Reproduce;
        r.frame = request_.object_id;
        r.frame_pose = target_;
        r.attractor = skill_.target;
        r.timeout_s = kReproductionTimeoutS;
        try {
          r.policy = slots().learner->policy(skill_);
          slots().manipulation->request(r);
        } catch (const std::exception& e) {
          fail(t, std::string("the reproduction cannot start: ") + e.what());
          return;
        }
        recorder_.emplace(next_trajectory_id_++);
        phase_ = Phase::Reproducing;
        phase_start_s_ = t;
      }
      return;
    case Phase::Demonstrating: {
      recorder_->sample(*plant_);
      const double since = t - phase_start_s_;
      const sdk::Guidance g =
          slots().demonstrator->guide(since, plant_->joint_state(), hand_in_base());
      for (const auto& w : g.wrenches) plant_->apply_wrench(w);
      if (g.finished || since > slots().demonstrator->duration_s()) end_demonstration(t);
      return;
    }
    case Phase::Reproducing: {
      sdk::Manipulation& arm = *slots().manipulation;
      recorder_->sample(*plant_);
      if (arm.status() == sdk::MotionStatus::Running) {
        plant_->command(
            arm.update(plant_->joint_state(), plant_->sensors(), tc.dt_s, plant_->joint_names()));
        return;
      }
      end_reproduction(t);
      return;
    }
  }
}

void TeacherHost::look_for_requests(double t_s) {
  next_poll_s_ = t_s + kPollPeriodS;
  std::vector<sdk::SkillRequest> open;
  try {
    open = services().store->skill_requests(true);
  } catch (const std::exception& e) {
    log().warn("cannot list the store's skill requests: {}", e.what());
    return;
  }
  for (const auto& r : open) {
    Eigen::Isometry3d target;
    if (failed_.count(r.id) || !can_serve(r, &target)) continue;
    begin_lesson(r, target, t_s);
    return;
  }
}

bool TeacherHost::can_serve(const sdk::SkillRequest& r, Eigen::Isometry3d* target) const {
  if (!demonstrated_task_.empty() && r.task != demonstrated_task_) return false;
  // The lab knows where its objects stand (its calibration); a skill is shown in the
  // object's frame, placed there without turning, as the robot's perception places it.
  auto it = lab_objects_.find(r.object_id);
  if (it == lab_objects_.end()) return false;
  *target = Eigen::Isometry3d::Identity();
  target->translation() = it->second;
  return true;
}

void TeacherHost::begin_lesson(const sdk::SkillRequest& request, const Eigen::Isometry3d& target,
                               double t_s) {
  request_ = request;
  target_ = target;
  next_demo_ = 0;
  round_.clear();
  reproduction_error_m_ = -1;
  Lesson l;
  l.request = request.id;
  l.object = request.object_id;
  l.task = request.task;
  l.reason = request.reason;
  l.start_s = t_s;
  lessons_.push_back(l);
  log().info("teaching {} for robot '{}'{}: {} demonstrations", skill_of(request), request.robot,
             request.reason.empty() ? std::string()
                                    : ", refining v" + std::to_string(request.rejected_version) +
                                          " (\"" + request.reason + "\")",
             slots().demonstrator->demonstration_count());
  hold_rest(t_s, Phase::Demonstrating);
}

void TeacherHost::set_arm(sdk::JointMode mode, const Eigen::VectorXd* q) {
  sdk::JointCommand c;
  for (std::size_t i = 0; i < arm_.size(); ++i) {
    const auto j = static_cast<Eigen::Index>(arm_[i]);
    c.add(arm_[i], mode, q ? (*q)[j] : 0);
  }
  plant_->command(c);
}

void TeacherHost::hold_rest(double t_s, Phase then) {
  phase_ = Phase::Returning;
  after_return_ = then;
  phase_start_s_ = t_s;
  // The way back is the way the hand came: the last motion's recording, backwards (a
  // straight way back in joint space would drag the hand through the table).
  if (!last_path_) {
    const Eigen::VectorXd q = plant_->joint_state().position;
    set_arm(sdk::JointMode::Position, &q);
  }
}

bool TeacherHost::retrace(double t_s) {
  const double since = t_s - phase_start_s_;
  if (!last_path_) return since >= kReturnS;
  const sdk::JointTrajectory& p = *last_path_;
  const Eigen::Index n = p.time_s.size();
  if (n == 0) {
    last_path_.reset();
    return false;
  }
  const double length = (p.time_s[n - 1] - p.time_s[0]) / kRetraceSpeed;
  // Backwards along the recording, then held at its start for at least kReturnS, until
  // every joint of the arm is there (at most kSettleLimitS more).
  const double at = std::max(p.time_s[0], p.time_s[n - 1] - since * kRetraceSpeed);
  const Eigen::Index k =
      std::lower_bound(p.time_s.data(), p.time_s.data() + n, at) - p.time_s.data();
  const Eigen::VectorXd q = p.q.col(std::min(k, n - 1));
  set_arm(sdk::JointMode::Position, &q);
  if (since < length + kReturnS) return false;
  if (since < length + kReturnS + kSettleLimitS) {
    const Eigen::VectorXd now = plant_->joint_state().position;
    for (std::size_t j : arm_) {
      const auto i = static_cast<Eigen::Index>(j);
      if (std::abs(now[i] - q[i]) > kSettledRad) return false;
    }
  }
  last_path_.reset();
  return true;
}

void TeacherHost::begin_demonstration(double t_s) {
  set_arm(sdk::JointMode::Passive, nullptr);
  try {
    slots().demonstrator->begin(next_demo_, plant_->joint_state());
  } catch (const std::exception& e) {
    fail(t_s, "demonstration " + std::to_string(next_demo_) + " cannot begin: " + e.what());
    return;
  }
  recorder_.emplace(next_trajectory_id_++);
  phase_ = Phase::Demonstrating;
  phase_start_s_ = t_s;
}

void TeacherHost::end_demonstration(double t_s) {
  round_.push_back(recorder_->trajectory());
  last_path_ = round_.back();
  recorder_.reset();
  const Eigen::Vector3d end = target_.inverse() * hand_in_base();
  log().info("demonstration {}/{} of {}: {:.2f} s, the hand ended {} m from the object",
             ++next_demo_, slots().demonstrator->demonstration_count(), skill_of(request_),
             t_s - phase_start_s_, metres(end.norm()));
  lessons_.back().demonstrations = next_demo_;
  if (next_demo_ < slots().demonstrator->demonstration_count()) {
    hold_rest(t_s, Phase::Demonstrating);
    return;
  }
  learn(t_s);
}

void TeacherHost::learn(double t_s) {
  // A refinement learns from the earlier rounds and this one.
  std::vector<sdk::JointTrajectory> all = taught_[{request_.object_id, request_.task}];
  all.insert(all.end(), round_.begin(), round_.end());
  try {
    const sdk::DemonstrationSet set =
        sdk::to_task_space(*model_, link_, all, target_, sdk::TaskSpaceParts::Position,
                           sdk::OrientationCoordinates::AxisAngle);
    skill_ = slots().learner->learn(set, {});
  } catch (const std::exception& e) {
    fail(t_s, std::string("the learner failed: ") + e.what());
    return;
  }
  const sdk::StabilityCertificate cert = sdk::certify(skill_);
  if (!cert.certified) {
    fail(t_s, "the learned skill is not certified stable: " + cert.reason);
    return;
  }
  log().info("learned {} from {} demonstrations ({} components), certified stable",
             skill_of(request_), all.size(), skill_.priors.size());
  if (!slots().manipulation) {
    upload(t_s);
    return;
  }
  hold_rest(t_s, Phase::Reproducing);
}

void TeacherHost::end_reproduction(double t_s) {
  sdk::Manipulation& arm = *slots().manipulation;
  last_path_ = recorder_->trajectory();
  recorder_.reset();
  const sdk::MotionStatus status = arm.status();
  const Eigen::Vector3d goal = target_ * Eigen::Vector3d(skill_.target.head<3>());
  reproduction_error_m_ = (hand_in_base() - goal).norm();
  if (status != sdk::MotionStatus::Completed) {
    fail(t_s, "the local reproduction did not complete: " + arm.failure().detail);
    return;
  }
  if (reproduction_error_m_ > kSuccessM) {
    fail(t_s, "the local reproduction ended " + metres(reproduction_error_m_) +
                  " m from the goal (encoders), more than " + metres(kSuccessM));
    return;
  }
  log().info("reproduced {} on the lab robot: the hand ended {} m from the goal",
             skill_of(request_), metres(reproduction_error_m_));
  upload(t_s);
}

void TeacherHost::upload(double t_s) {
  auto& kept = taught_[{request_.object_id, request_.task}];
  sdk::Provenance p;
  p.taught_by = name();
  p.robot = name() + "." + (slots().plant ? std::string("plant") : spec().teaches);
  p.demonstrations = static_cast<int>(kept.size() + round_.size());
  p.figures["request"] = std::to_string(request_.id);
  p.figures["requested_by"] = request_.robot;
  p.figures["components"] = std::to_string(skill_.priors.size());
  p.figures["frame"] = request_.object_id;
  if (!request_.reason.empty()) {
    p.figures["reason"] = request_.reason;
    p.figures["refines_version"] = std::to_string(request_.rejected_version);
  }
  if (reproduction_error_m_ >= 0) p.figures["reproduction_error_m"] = metres(reproduction_error_m_);
  std::int64_t version = 0;
  try {
    version = services().store->serve_request(request_.id, sdk::to_document(skill_), p);
  } catch (const std::exception& e) {
    fail(t_s, std::string("the store refused the upload: ") + e.what());
    return;
  }
  kept.insert(kept.end(), round_.begin(), round_.end());
  round_.clear();
  try {
    services().store->acknowledge(
        {name(), request_.object_id, request_.task, version, sdk::store_time_s()});
  } catch (const std::exception& e) {
    log().warn("cannot acknowledge {} v{}: {}", skill_of(request_), version, e.what());
  }
  log().info("uploaded {} as v{} ({} demonstrations); request closed", skill_of(request_), version,
             p.demonstrations);
  lessons_.back().version = version;
  lessons_.back().outcome = "uploaded v" + std::to_string(version);
  lessons_.back().end_s = t_s;
  next_poll_s_ = t_s;
  hold_rest(t_s, Phase::Idle);
}

void TeacherHost::fail(double t_s, const std::string& why) {
  log().error("teaching {} failed: {}; nothing uploaded, the request stays open",
              skill_of(request_), why);
  failed_.insert(request_.id);
  round_.clear();
  if (recorder_) last_path_ = recorder_->trajectory();
  recorder_.reset();
  if (!lessons_.empty()) {
    lessons_.back().outcome = why;
    lessons_.back().end_s = t_s;
  }
  next_poll_s_ = t_s + kPollPeriodS;
  hold_rest(t_s, Phase::Idle);
}

Eigen::Vector3d TeacherHost::hand_in_base() const {
  return model_->link_pose(plant_->joint_state().position, link_).translation();
}

}  // namespace rhr::core
