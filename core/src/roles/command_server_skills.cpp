#include "rhr/core/roles/command_server.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "command_server_detail.hpp"
#include "command_server_teaching.hpp"

#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/stability.hpp"

namespace rhr::core {

using namespace cs;

void CommandServer::use_object(Session& s, std::uint64_t id, const rcp::UseObject& use) {
  const std::string& object = use.object;
  if (!may_move(s, id, "USE")) return;
  std::size_t waiting = 0;
  for (const auto& c : choices_) waiting += c.session == s.id ? 1 : 0;
  if (waiting >= kMaxChoices) {
    ko(s, id, rcp::code::kBusy,
       std::to_string(waiting) + " USE commands already wait for a strategy; answer them first");
    return;
  }
  std::vector<sdk::SkillRecord> listed;
  try {
    listed = store_->list_skills(object);
  } catch (const std::exception& e) {
    ko(s, id, rcp::code::kStoreFailed,
       "the store cannot list the skills of " + object_ref(object) + ": " + e.what());
    return;
  }
  // One strategy per task, by name; only names a line can carry.
  std::sort(listed.begin(), listed.end(),
            [](const sdk::SkillRecord& a, const sdk::SkillRecord& b) { return a.task < b.task; });
  std::vector<sdk::SkillRecord> skills;
  rcp::SelectStrategy select{id, {}};
  for (auto& r : listed) {
    if (skills.size() >= kMaxStrategies) break;
    if (!rcp::is_name(r.task) || (!skills.empty() && skills.back().task == r.task)) continue;
    if (!use.task.empty() && r.task != use.task) continue;
    r.document.clear();  // downloaded again once chosen
    select.strategies.push_back(r.task);
    skills.push_back(std::move(r));
  }
  ok(s, id, rcp::Progress::Queued);
  if (skills.empty()) {
    // Asks the store's teachers (store 1.3) for the task the operator named, or the
    // object's catalogued one.
    const std::string task = store_has_requests() ? task_to_request(use) : "";
    const std::string what = use.task.empty()
                                 ? "no skill for " + object_ref(object)
                                 : "no skill " + use.task + " for " + object_ref(object);
    if (task.empty()) {
      send_to(s, rcp::NotifySkillRequired{id, object, ""});
      ko(s, id, rcp::code::kSkillRequired,
         what + " in the store; teach one, then send USE " + object_ref(object) + " again");
      return;
    }
    sdk::SkillRequest request;
    request.object_id = object;
    request.task = task;
    request.robot = teaching_->robot;
    const auto [filed, why] = file_request(request);
    if (filed == 0) {
      send_to(s, rcp::NotifySkillRequired{id, object, ""});
      ko(s, id, rcp::code::kSkillRequired,
         what + " in the store, and the store cannot take a request for one (" + why +
             "); teach one, then send USE " + object_ref(object) + " again");
      return;
    }
    send_to(s, rcp::NotifySkillRequired{id, object, task});
    ko(s, id, rcp::code::kSkillRequired,
       what + " in the store; asked the store's teachers for " + task + " (request " +
           std::to_string(filed) + "): send USE " + object_ref(object) +
           " again after NOTIFY SKILL READY " + task);
    return;
  }
  send_to(s, select);
  choices_.push_back({s.id, id, object, std::move(skills)});
}

void CommandServer::use_strategy(Session& s, std::uint64_t id, const rcp::UseStrategy& u) {
  auto it = std::find_if(choices_.begin(), choices_.end(), [&](const Choice& c) {
    return c.session == s.id && c.id == u.command_id;
  });
  if (it == choices_.end()) {
    ko(s, id, rcp::code::kNoSuchItem,
       "no USE command " + std::to_string(u.command_id) + " waits for a strategy");
    return;
  }
  auto skill = std::find_if(it->skills.begin(), it->skills.end(),
                            [&](const sdk::SkillRecord& r) { return r.task == u.strategy; });
  if (skill == it->skills.end()) {
    std::string offered;
    for (const auto& r : it->skills) offered += (offered.empty() ? "" : ", ") + r.task;
    ko(s, id, rcp::code::kNoSuchItem,
       "no strategy '" + u.strategy + "' for command " + std::to_string(u.command_id) + " (" +
           offered + ")");
    return;
  }
  // The choice is taken; what follows is the USE command's own outcome.
  const sdk::SkillRecord chosen = *skill;
  const Choice choice = std::move(*it);
  choices_.erase(it);
  ok(s, id, rcp::Progress::Completed);
  const std::string what = "skill " + chosen.task + " v" + std::to_string(chosen.version) + " of " +
                           object_ref(choice.object);
  std::optional<sdk::SkillRecord> record;
  try {
    record = store_->download_skill(choice.object, chosen.task, chosen.version);
  } catch (const std::exception& e) {
    ko(s, choice.id, rcp::code::kStoreFailed, "the store cannot give " + what + ": " + e.what());
    return;
  }
  if (!record) {
    ko(s, choice.id, rcp::code::kNoSuchItem, what + " is no longer in the store");
    return;
  }
  sdk::StabilityCertificate cert;
  sdk::SkillModel model;
  try {
    model =
        sdk::from_document(record->document, chosen.task + " v" + std::to_string(chosen.version));
    cert = sdk::certify(model);
  } catch (const std::exception& e) {
    ko(s, choice.id, rcp::code::kBadSkill, what + " is malformed: " + e.what());
    return;
  }
  // The robot executes only what is stable by its own parameters, not by its document's word.
  if (!cert.certified) {
    ko(s, choice.id, rcp::code::kBadSkill, what + " is not certified stable: " + cert.reason);
    return;
  }
  if (!manipulation_ || !learner_) {
    ko(s, choice.id, rcp::code::kUnavailable,
       manipulation_
           ? "reproducing " + what +
                 " needs a learner to turn the skill into a policy, and this robot's command "
                 "server is given none"
           : "reproducing " + what +
                 " needs a manipulation component, which this graph does not have");
    return;
  }
  // The skill is expressed in the object's frame, placed where perception last saw it
  // (and re-read at every tick of the reproduction, tick_legs).
  const SeenObject* seen = world_ ? world_->find(choice.object) : nullptr;
  if (!seen) {
    ko(s, choice.id, world_ ? rcp::code::kNoSuchItem : rcp::code::kUnavailable,
       world_ ? "reproducing " + what + ": the robot has not seen " + object_ref(choice.object) +
                    ", whose frame the skill is in"
              : "reproducing " + what +
                    " needs a perception component to locate the object, which this robot's "
                    "command server does not have");
    return;
  }
  Running r;
  r.session = s.id;
  r.id = choice.id;
  r.arm = sdk::ManipulationRequest{};
  r.arm->type = sdk::ManipulationRequest::Reproduce;
  r.arm->frame = choice.object;
  const sdk::Pose2D odometry = locomotion_ ? locomotion_->odometry() : sdk::Pose2D{};
  r.arm->frame_pose.translation() = WorldModel::to_base(seen->position, odometry);
  r.arm->attractor = model.target;
  // 3-D: position; 7-D: position and axis-angle; 6-D: position and rotation vector (a
  // policy of another size is refused by manipulation, which the 551 reply says).
  if (model.dimension() == 6) r.arm->orientation = sdk::OrientationCoordinates::RotationVector;
  try {
    r.arm->policy = learner_->policy(model);
  } catch (const std::exception& e) {
    ko(s, choice.id, rcp::code::kBadSkill,
       "the learner cannot turn " + what + " into a policy: " + e.what());
    return;
  }
  // The USE command was answered QUEUED already: it now waits in the motion queue.
  queue_.push_back(std::move(r));
  teaching_->reproduced[{choice.object, chosen.task}] = chosen.version;
}

void CommandServer::direct(Session& s, std::uint64_t id, const std::string& text) {
  // DIRECT <component> <text>: the first word names a component of the robot's role.
  const std::string name = text.substr(0, text.find_first_of(" \t"));
  if (named_.find(name) == named_.end()) {
    std::string names;
    for (const auto& [n, c] : named_) names += (names.empty() ? "" : ", ") + n;
    ko(s, id, rcp::code::kNoSuchItem,
       "no component '" + name + "' in this robot (" + (names.empty() ? "none" : names) + ")");
    return;
  }
  ko(s, id, rcp::code::kUnavailable, "component '" + name + "' has no direct interface");
}

}  // namespace rhr::core
