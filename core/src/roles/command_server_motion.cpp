#include "rhr/core/roles/command_server.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "command_server_detail.hpp"
#include "rhr/sdk/kinematics.hpp"

namespace rhr::core {

using namespace cs;

namespace {

using rhr::sdk::kPi;
constexpr double kHeadTolerance = 0.5 * kPi / 180.0;  // a head move is done within 0.5°

}  // namespace

void CommandServer::move(Session& s, std::uint64_t id, const rcp::Move& m) {
  if (!may_move(s, id, "MOVE")) return;
  if (m.type == "HEAD") {
    move_head(s, id, m);
  } else if (m.type == "WALKING" || m.type == "TURNING") {
    if (!locomotion_) {
      ko(s, id, rcp::code::kUnavailable,
         "MOVE " + m.type + " needs a locomotion component, which this graph does not have");
      return;
    }
    // The codec has checked the shape: WALKING FORWARD|BACKWARD n STEPS, TURNING
    // LEFT|RIGHT n DEGREES.
    sdk::LocomotionRequest req;
    const double n = m.count.value;
    if (m.type == "WALKING") {
      if (!(n >= 1) || n != std::floor(n) || n > 10000) {
        ko(s, id, rcp::code::kBadArgument,
           "MOVE WALKING needs a whole number of steps, 1 to 10000");
        return;
      }
      req.type = sdk::LocomotionRequest::Walk;
      req.steps = static_cast<int>(m.direction == "BACKWARD" ? -n : n);
    } else {
      if (!(n > 0)) {
        ko(s, id, rcp::code::kBadArgument, "MOVE TURNING needs a positive angle");
        return;
      }
      req.type = sdk::LocomotionRequest::Turn;
      req.angle_rad = (m.direction == "RIGHT" ? -n : n) * kPi / 180.0;
    }
    walk(s, id, req);
  } else {
    ko(s, id, rcp::code::kUnavailable, "MOVE " + m.type + ": no component of this graph moves so");
  }
}

void CommandServer::cancel_all(int code, const std::string& reason) {
  // Every running or queued motion ends now, holding the joints where they are.
  const auto state = plant_.joint_state();
  sdk::JointCommand hold;
  for (const auto& r : queue_) {
    if (r.started) {
      for (std::size_t j : r.joints) {
        hold.add(j, sdk::JointMode::Position, state.position[static_cast<Eigen::Index>(j)]);
      }
    }
    ko_owner(r.session, r.id, code, reason);
  }
  queue_.clear();
  // USE commands waiting for a strategy end too: the operator chooses again after USE.
  for (const auto& c : choices_) ko_owner(c.session, c.id, code, reason);
  choices_.clear();
  if (hold.size()) plant_.command(hold);
  if (locomotion_) locomotion_->request(sdk::LocomotionRequest::stop());
  if (manipulation_) manipulation_->request(sdk::ManipulationRequest::stop());
}

CommandServer::HeadJoints CommandServer::find_head_joints(const sdk::Plant& plant) {
  HeadJoints head;
  try {
    const sdk::RobotModel model = sdk::RobotModel::from_urdf_string(plant.robot_description());
    // The head is what carries the cameras: the plant's, else the model's camera frames.
    std::vector<std::string> frames;
    for (const auto& c : plant.cameras()) frames.push_back(c.frame);
    for (const auto& l : model.link_names()) {
      if (l.find("camera") != std::string::npos) frames.push_back(l);
    }
    for (const auto& frame : frames) {
      if (!model.has_link(frame)) continue;
      const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.dof()));
      const sdk::Jacobian j = model.jacobian(q0, frame);
      double best_pan = 0.7, best_tilt = 0.7;  // an axis within ~45° of the direction
      // From the camera down: the head's own joints, not a waist of the same axis.
      const std::vector<std::size_t> chain = model.chain(frame);
      for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
        const std::size_t k = *it;
        // The angular rows of a revolute joint's column are its axis in the root frame.
        const Eigen::Vector3d axis = j.col(static_cast<Eigen::Index>(k)).tail<3>();
        if (std::abs(axis.z()) > best_pan) {
          best_pan = std::abs(axis.z());
          head.pan = k;
          head.pan_sign = axis.z() > 0 ? 1 : -1;  // about +z turns the face left
        }
        if (std::abs(axis.y()) > best_tilt) {
          best_tilt = std::abs(axis.y());
          head.tilt = k;
          head.tilt_sign = axis.y() < 0 ? 1 : -1;  // about -y raises the optical axis
        }
      }
      if (head.pan || head.tilt) break;
    }
    // The pan and tilt joints of the model, by the plant's numbering.
    const auto to_plant = [&](std::optional<std::size_t>& k) {
      if (k) k = plant.joint_index(model.joint_names()[*k]);
    };
    to_plant(head.pan);
    to_plant(head.tilt);
  } catch (const std::exception&) {
    head = HeadJoints{};  // no usable model: the conventional names below
  }
  if (head.pan || head.tilt) return head;
  // A plant whose model says nothing of a head (no description, no camera frame).
  const auto named = [&](const char* name) -> std::optional<std::size_t> {
    try {
      return plant.joint_index(name);
    } catch (const std::out_of_range&) {
      return std::nullopt;
    }
  };
  head.pan = named("head_pan");
  head.tilt = named("head_tilt");
  return head;
}

void CommandServer::move_head(Session& s, std::uint64_t id, const rcp::Move& m) {
  // The codec has checked the shape: UP|DOWN|LEFT|RIGHT, [0, 360], DEGREES.
  const double count = m.count.value;
  if (!head_) head_ = find_head_joints(plant_);
  const bool pan = m.direction == "LEFT" || m.direction == "RIGHT";
  const std::optional<std::size_t> joint = pan ? head_->pan : head_->tilt;
  if (!joint) {
    ko(s, id, rcp::code::kUnavailable,
       std::string("this robot's model has no head joint that ") + (pan ? "pans" : "tilts"));
    return;
  }
  const std::size_t index = *joint;
  const double sign = pan ? (m.direction == "LEFT" ? head_->pan_sign : -head_->pan_sign)
                          : (m.direction == "UP" ? head_->tilt_sign : -head_->tilt_sign);
  // The target is relative to where the previous queued move ends.
  double from = plant_.joint_state().position[static_cast<Eigen::Index>(index)];
  for (const auto& r : queue_) {
    for (std::size_t k = 0; k < r.joints.size(); ++k) {
      if (r.joints[k] == index) from = r.targets[k];
    }
  }
  const auto limits = plant_.joint_limits()[index];
  const double target = std::clamp(from + sign * count * kPi / 180.0, limits.lower, limits.upper);
  Running r;
  r.joints = {index};
  r.targets = {target};
  enqueue(s, id, std::move(r));
}

void CommandServer::goal(Session& s, std::uint64_t id, const rcp::Command& command) {
  // The handler already refused these when their component is absent.
  const std::string name(rcp::to_string(rcp::verb_of(command)));
  if (!may_move(s, id, name)) return;
  if (const auto* p = std::get_if<rcp::GotoPoint>(&command)) {
    sdk::LocomotionRequest req;
    req.type = sdk::LocomotionRequest::GoTo;
    req.x = p->x.value;
    req.y = p->y.value;
    walk(s, id, req);
    return;
  }
  object_task(s, id, command);
}

void CommandServer::walk(Session& s, std::uint64_t id, const sdk::LocomotionRequest& request) {
  Running r;
  r.legs = request;
  enqueue(s, id, std::move(r));
}

void CommandServer::enqueue(Session& s, std::uint64_t id, Running motion) {
  motion.session = s.id;
  motion.id = id;
  queue_.push_back(std::move(motion));
  ok(s, id, rcp::Progress::Queued);
}

bool CommandServer::tick_legs(Running& r, Session* owner, double dt) {
  const char* who = r.legs ? "locomotion" : "manipulation";
  const auto status = [&] { return r.legs ? locomotion_->status() : manipulation_->status(); };
  try {
    if (!r.started) {
      if (r.legs) {
        locomotion_->request(*r.legs);
      } else {
        manipulation_->request(*r.arm);
      }
      r.started = true;
      if (owner) ok(*owner, r.id, rcp::Progress::Started);
    }
    if (r.legs) {
      plant_.command(
          locomotion_->update(plant_.joint_state(), plant_.sensors(), dt, plant_.joint_names()));
    } else {
      // The target object's frame is re-read at every tick: the arm follows it.
      if (world_ && r.arm->frame != sdk::kBaseFrame) {
        if (const SeenObject* seen = world_->find(r.arm->frame)) {
          const sdk::Pose2D odometry = locomotion_ ? locomotion_->odometry() : sdk::Pose2D{};
          Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
          pose.translation() = WorldModel::to_base(seen->position, odometry);
          manipulation_->update_frame(r.arm->frame, pose);
        }
      }
      plant_.command(
          manipulation_->update(plant_.joint_state(), plant_.sensors(), dt, plant_.joint_names()));
    }
  } catch (const std::exception& e) {
    if (r.legs) {
      locomotion_->request(sdk::LocomotionRequest::stop());
    } else {
      manipulation_->request(sdk::ManipulationRequest::stop());
    }
    if (owner) ko(*owner, r.id, rcp::code::kMotionFailed, std::string(who) + ": " + e.what());
    return true;
  }
  switch (status()) {
    case sdk::MotionStatus::Completed:
      if (owner) ok(*owner, r.id, rcp::Progress::Completed);
      return true;
    case sdk::MotionStatus::Failed:
      if (owner) {
        std::string why = std::string(who) + " could not complete it";
        // Locomotion 2.0 says why: fell, target unreachable, blocked; Manipulation 2.0:
        // unreachable, grasp missed, object lost, joint limit.
        const auto say = [&](const char* reason, const std::string& detail) {
          why = std::string(who) + ": " + reason + (detail.empty() ? "" : ": " + detail);
        };
        if (r.legs) {
          const sdk::LocomotionFailure f = locomotion_->failure();
          if (f.reason != sdk::LocomotionFailure::None) say(sdk::to_string(f.reason), f.detail);
        } else {
          const sdk::ManipulationFailure f = manipulation_->failure();
          if (f.reason != sdk::ManipulationFailure::None) say(sdk::to_string(f.reason), f.detail);
        }
        ko(*owner, r.id, rcp::code::kMotionFailed, why);
      }
      return true;
    case sdk::MotionStatus::Stopped:
      if (owner) ko(*owner, r.id, rcp::code::kBusy, std::string(who) + " stopped");
      return true;
    default:
      return false;
  }
}

void CommandServer::tick_control(double t_s) {
  const double dt = last_control_s_ < 0 ? 0 : std::max(0.0, t_s - last_control_s_);
  last_control_s_ = t_s;
  if (!queue_.empty() && queue_.front().action) {
    Running& r = queue_.front();
    if (tick_action(r, find(r.session), t_s, dt)) queue_.pop_front();
    return;
  }
  tick_walker(dt);
  tick_arm(dt);
}

void CommandServer::tick_arm(double dt) {
  if (queue_.empty() || !queue_.front().arm) return;
  Running& r = queue_.front();
  if (tick_legs(r, find(r.session), dt)) queue_.pop_front();
}

void CommandServer::tick_walker(double dt) {
  if (!locomotion_) return;
  if (!queue_.empty() && queue_.front().action) return;  // the task drives the walker
  if (!queue_.empty() && queue_.front().legs) {
    Running& r = queue_.front();
    if (tick_legs(r, find(r.session), dt)) queue_.pop_front();
    return;
  }
  // A walker told to stop finishes its step (Locomotion 2.0: a stop ends with both feet
  // down), so it keeps being updated after its command has ended.
  if (locomotion_->status() == sdk::MotionStatus::Running) {
    try {
      plant_.command(
          locomotion_->update(plant_.joint_state(), plant_.sensors(), dt, plant_.joint_names()));
    } catch (const std::exception&) {
      // No command owns the settling any more, so no one to reply to: stop it for good.
      locomotion_->request(sdk::LocomotionRequest::stop());
    }
  }
}

void CommandServer::tick_motion(double dt) {
  // Without control ticks the walker runs at this tick's rate.
  if (last_control_s_ < 0) tick_walker(dt);
  if (queue_.empty()) return;
  Running& r = queue_.front();
  Session* owner = find(r.session);
  if (r.legs) return;  // tick_walker's
  if (r.action) {
    if (last_control_s_ < 0 && tick_action(r, owner, last_tick_s_, dt)) queue_.pop_front();
    return;
  }
  if (r.arm) {
    if (last_control_s_ < 0) tick_arm(dt);  // else tick_control's
    return;
  }
  if (!r.started) {
    r.commanded.clear();
    const auto state = plant_.joint_state();
    for (std::size_t j : r.joints)
      r.commanded.push_back(state.position[static_cast<Eigen::Index>(j)]);
    r.started = true;
    if (owner) ok(*owner, r.id, rcp::Progress::Started);
  }
  // With head_speed set the server walks the set point; otherwise the plant's own
  // velocity limit paces the move.
  sdk::JointCommand cmd;
  const double step = options_.serving.head_speed.value * kPi / 180.0 * dt;
  for (std::size_t k = 0; k < r.joints.size(); ++k) {
    if (options_.serving.head_speed.value > 0) {
      r.commanded[k] += std::clamp(r.targets[k] - r.commanded[k], -step, step);
    } else {
      r.commanded[k] = r.targets[k];
    }
    cmd.add(r.joints[k], sdk::JointMode::Position, r.commanded[k]);
  }
  plant_.command(cmd);
  const auto state = plant_.joint_state();
  bool reached = true;
  for (std::size_t k = 0; k < r.joints.size(); ++k) {
    reached = reached && std::abs(state.position[static_cast<Eigen::Index>(r.joints[k])] -
                                  r.targets[k]) < kHeadTolerance;
  }
  if (reached) {
    if (owner) ok(*owner, r.id, rcp::Progress::Completed);
    queue_.pop_front();
  }
}

}  // namespace rhr::core
