// Skill transfer on the robot's side (seed §5.2–5.3): a USE OBJECT without a skill files a
// request in the shared store for the teachers (store 1.3); the store's news of a new
// version is checked here as USE STRATEGY checks a skill (the document parses, the
// stability certificate holds by the robot's own computation), acknowledged when it
// passes, and told to every connected session as NOTIFY SKILL READY or, with the reason,
// NOTIFY SKILL REFUSED. REJECT SKILL files a request for a better version.
#include <spdlog/spdlog.h>

#include "command_server_detail.hpp"
#include "command_server_teaching.hpp"
#include "rhr/core/roles/command_server.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/stability.hpp"
#include "rhr/sdk/store_support.hpp"

namespace rhr::core {

using namespace cs;

namespace {

// "rhr.<robot>.skills", sharing the default logger's sinks and level.
std::shared_ptr<spdlog::logger> skills_log(const std::string& robot) {
  const std::string name = "rhr." + robot + ".skills";
  if (auto l = spdlog::get(name)) return l;
  auto base = spdlog::default_logger();
  auto l = std::make_shared<spdlog::logger>(name, base->sinks().begin(), base->sinks().end());
  l->set_level(base->level());
  spdlog::register_logger(l);
  return l;
}

// The catalogue attribute that names the task a teacher is asked for when the operator
// names none.
constexpr const char* kTaskAttribute = "task";

}  // namespace

CommandServer::Teaching::Teaching(sdk::Store* s, sdk::Version v, std::string robot_name)
    : store(s), version(v), robot(std::move(robot_name)) {}

CommandServer::Teaching::~Teaching() {
  if (store && subscription != 0) store->unsubscribe(subscription);
}

bool CommandServer::store_has_requests() const {
  const sdk::Version v = teaching_->version;
  if (v.major == 0 && v.minor == 0) return true;
  return v.major == sdk::Store::interface_version.major && v.minor >= 3;
}

std::string CommandServer::task_to_request(const rcp::UseObject& use) const {
  if (!use.task.empty()) return use.task;
  try {
    const auto record = store_->get_object(use.object);
    if (!record) return "";
    auto it = record->attributes.find(kTaskAttribute);
    return it != record->attributes.end() && rcp::is_name(it->second) ? it->second : "";
  } catch (const std::exception& e) {
    skills_log(teaching_->robot)
        ->warn("{}: cannot read {} from the store: {}", teaching_->robot, object_ref(use.object),
               e.what());
    return "";
  }
}

std::pair<std::int64_t, std::string> CommandServer::file_request(const sdk::SkillRequest& request) {
  try {
    const std::int64_t id = store_->request_skill(request);
    skills_log(teaching_->robot)
        ->info("{}: request {} for {} of {}{}", teaching_->robot, id, request.task,
               object_ref(request.object_id),
               request.reason.empty() ? ""
                                      : " (rejected v" + std::to_string(request.rejected_version) +
                                            ": " + request.reason + ")");
    return {id, ""};
  } catch (const std::exception& e) {
    skills_log(teaching_->robot)
        ->warn("{}: the store refuses a request for {} of {}: {}", teaching_->robot, request.task,
               object_ref(request.object_id), e.what());
    return {0, e.what()};
  }
}

void CommandServer::reject_skill(Session& s, std::uint64_t id, const rcp::RejectSkill& reject) {
  if (!may_move(s, id, "REJECT")) return;
  const std::string what = "skill " + reject.skill + " of " + object_ref(reject.object);
  if (!store_has_requests()) {
    ko(s, id, rcp::code::kUnavailable,
       "REJECT needs a store that keeps skill requests (rhr.store 1.3), and this graph's is " +
           teaching_->version.str());
    return;
  }
  // The version rejected is the one this robot last reproduced, else the store's newest.
  std::int64_t version = 0;
  if (auto it = teaching_->reproduced.find({reject.object, reject.skill});
      it != teaching_->reproduced.end()) {
    version = it->second;
  } else {
    try {
      const auto latest = store_->download_skill(reject.object, reject.skill, std::nullopt);
      if (latest) version = latest->version;
    } catch (const std::exception& e) {
      ko(s, id, rcp::code::kStoreFailed, "the store cannot give " + what + ": " + e.what());
      return;
    }
  }
  if (version == 0) {
    ko(s, id, rcp::code::kNoSuchItem, "no " + what + " in the store to reject");
    return;
  }
  sdk::SkillRequest request;
  request.object_id = reject.object;
  request.task = reject.skill;
  request.robot = teaching_->robot;
  request.reason = reject.reason;
  request.rejected_version = version;
  const auto [filed, why] = file_request(request);
  if (filed == 0) {
    ko(s, id, rcp::code::kStoreFailed,
       "the store cannot take the rejection of " + what + ": " + why);
    return;
  }
  ok(s, id, rcp::Progress::Completed);
  send_to(s, rcp::NotifyMessage{"rejected " + what + " v" + std::to_string(version) +
                                "; asked the store's teachers for a better version (request " +
                                std::to_string(filed) + ")"});
}

void CommandServer::tell_connected(const rcp::Command& line) {
  for (auto& [sid, session] : sessions_) {
    if (session.connected) send_to(session, line);
  }
}

void CommandServer::tick_store(double t_s) {
  (void)t_s;
  if (!store_) return;
  Teaching& t = *teaching_;
  if (t.subscription == 0) {
    auto news = t.news;
    try {
      t.subscription = store_->subscribe([news](const sdk::StoreEvent& e) { news->push_back(e); });
    } catch (const std::exception& e) {
      skills_log(teaching_->robot)
          ->warn("{}: cannot subscribe to the store's news: {}", t.robot, e.what());
      return;
    }
  }
  try {
    store_->poll_notifications();
  } catch (const std::exception& e) {
    skills_log(teaching_->robot)->warn("{}: the store's news are late: {}", t.robot, e.what());
  }
  while (!t.news->empty()) {
    const sdk::StoreEvent e = t.news->front();
    t.news->pop_front();
    on_new_version(e);
  }
}

void CommandServer::on_new_version(const sdk::StoreEvent& event) {
  Teaching& t = *teaching_;
  const std::string what = "skill " + event.task + " v" + std::to_string(event.version) + " of " +
                           object_ref(event.object_id);
  // A task that is no name cannot be offered (USE skips it) nor told.
  if (!rcp::is_name(event.task) || !rcp::is_name(event.object_id)) return;
  auto refuse = [&](const std::string& why) {
    skills_log(teaching_->robot)->warn("{}: refused {}: {}", t.robot, what, why);
    tell_connected(rcp::NotifySkillRefused{
        event.task, event.object_id,
        rcp::sanitize("v" + std::to_string(event.version) + " " + why, 512)});
  };
  std::optional<sdk::SkillRecord> record;
  try {
    record = store_->download_skill(event.object_id, event.task, event.version);
  } catch (const std::exception& e) {
    refuse(std::string("cannot be downloaded: ") + e.what());
    return;
  }
  if (!record) return;  // removed again since
  try {
    const sdk::SkillModel model = sdk::from_document(record->document, what);
    const sdk::StabilityCertificate cert = sdk::certify(model);
    if (!cert.certified) {
      refuse("is not certified stable: " + cert.reason);
      return;
    }
  } catch (const std::exception& e) {
    refuse(std::string("is malformed: ") + e.what());
    return;
  }
  try {
    store_->acknowledge({t.robot, event.object_id, event.task, event.version, sdk::store_time_s()});
  } catch (const std::exception& e) {
    skills_log(teaching_->robot)->warn("{}: cannot acknowledge {}: {}", t.robot, what, e.what());
  }
  skills_log(teaching_->robot)
      ->info("{}: {} downloaded, certified and acknowledged", t.robot, what);
  tell_connected(rcp::NotifySkillReady{event.task, event.object_id});
}

}  // namespace rhr::core
