#include "rhr/core/roles/command_server.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "command_server_detail.hpp"
#include "command_server_teaching.hpp"

namespace rhr::core {

using namespace cs;

namespace {

std::string_view strip_terminator(std::string_view line) {
  if (!line.empty() && line.back() == '\n') line.remove_suffix(1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

}  // namespace

std::string cs::number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

CommandServer::CommandServer(sdk::Plant& plant, sdk::Locomotion* locomotion,
                             CommandServerOptions options)
    : CommandServer(
          plant,
          CommandServerComponents{
              locomotion, nullptr, nullptr, {}, nullptr, nullptr, sdk::Version{}, "robot"},
          std::move(options)) {}

CommandServer::CommandServer(sdk::Plant& plant, CommandServerComponents components,
                             CommandServerOptions options)
    : plant_(plant),
      locomotion_(components.locomotion),
      manipulation_(components.manipulation),
      learner_(components.learner),
      store_(components.store),
      named_(std::move(components.named)),
      world_(components.world),
      options_(std::move(options)),
      teaching_(std::make_unique<Teaching>(store_, components.store_version, components.robot)) {
  if (options_.users) {
    verifier_ = std::make_unique<Verifier>(*options_.users, options_.serving.pending_logins,
                                           options_.serving.logins_per_source);
  }
  guard_ = std::make_unique<LoginGuard>(options_.serving);
}

CommandServer::~CommandServer() = default;

CommandServer::SessionId CommandServer::open(Send send, double login_grace_s, std::string source) {
  const RcpServing& lim = options_.serving;
  std::size_t live = 0, pending = 0, same_source = 0;
  for (const auto& [sid, s] : sessions_) {
    if (s.lost || s.finished) continue;
    ++live;
    pending += !s.connected;
    same_source += !source.empty() && s.source == source;
  }
  auto refuse = [&](const std::string& why) -> SessionId {
    if (send) send(rcp::format(rcp::Ko{std::nullopt, rcp::code::kServiceUnavailable, why}));
    return 0;
  };
  if (same_source >= lim.sessions_per_source) {
    return refuse("too many connections from " + source +
                  " (sessions_per_source = " + std::to_string(lim.sessions_per_source) + ")");
  }
  // Room for one more, at the cost of the oldest connection that has not logged in.
  while (live >= lim.max_sessions || pending >= lim.pending_sessions) {
    if (!evict_oldest_pending()) return refuse("the server is full");
    --live;
    --pending;
  }
  Session s;
  s.login_grace_s = login_grace_s;
  s.id = next_session_++;
  s.send = std::move(send);
  s.opened_s = last_tick_s_;
  s.last_line_s = last_tick_s_;
  s.source = std::move(source);
  const SessionId id = s.id;
  sessions_.emplace(id, std::move(s));
  return id;
}

bool CommandServer::evict_oldest_pending() {
  // The oldest connection of the source that holds the most: a flood from a few sources
  // pays for itself, and an operator's one connection goes last.
  std::map<std::string, std::size_t> per_source;
  auto evictable = [](const Session& s) {
    return !s.lost && !s.finished && !s.connected && !s.authenticating;
  };
  for (const auto& [sid, s] : sessions_) {
    if (evictable(s)) ++per_source[s.source];
  }
  Session* oldest = nullptr;
  for (auto& [sid, s] : sessions_) {  // in id order: ids break ties
    if (!evictable(s)) continue;
    if (!oldest || per_source[s.source] > per_source[oldest->source] ||
        (per_source[s.source] == per_source[oldest->source] && s.opened_s < oldest->opened_s)) {
      oldest = &s;
    }
  }
  if (!oldest) return false;
  send_to(*oldest, rcp::Ko{std::nullopt, rcp::code::kServiceUnavailable,
                           "the server is full; closing this connection, which has not logged in"});
  oldest->finished = oldest->closed = true;
  return true;
}

CommandServer::Session* CommandServer::find(SessionId id) {
  auto it = sessions_.find(id);
  return it == sessions_.end() ? nullptr : &it->second;
}

const CommandServer::Session* CommandServer::find(SessionId id) const {
  auto it = sessions_.find(id);
  return it == sessions_.end() ? nullptr : &it->second;
}

bool CommandServer::finished(SessionId id) const {
  const Session* s = find(id);
  return !s || s->finished;
}

std::uint64_t CommandServer::commands_received(SessionId id) const {
  const Session* s = find(id);
  return s ? s->next_id - 1 : 0;
}

void CommandServer::send_to(Session& s, const rcp::Command& line) {
  if (!s.lost && s.send) s.send(rcp::format(line));
}

void CommandServer::notify_others(SessionId except, const std::string& name,
                                  const std::string& value) {
  for (auto& [id, s] : sessions_) {
    if (id != except && s.connected) send_to(s, rcp::NotifyState{name, value});
  }
}

void CommandServer::ok(Session& s, std::uint64_t id, rcp::Progress progress) {
  if (s.account) s.account->record(id, std::string(rcp::to_string(progress)), options_.history);
  send_to(s, rcp::Ok{id, progress});
}

void CommandServer::ko(Session& s, std::uint64_t id, int code, const std::string& reason) {
  const std::string text = rcp::sanitize(reason, 512);
  if (s.account) {
    s.account->record(id, "FAILED " + std::to_string(code) + " " + text, options_.history);
  }
  send_to(s, rcp::Ko{id, code, text});
}

void CommandServer::ko_owner(SessionId owner, std::uint64_t id, int code,
                             const std::string& reason) {
  if (Session* s = find(owner)) ko(*s, id, code, reason);
}

std::string CommandServer::holder_name() const {
  if (local_control_) return "the local console";
  const Session* h = find(controller_);
  if (!h) return "";
  return h->name + (h->lost ? " (link lost)" : "");
}

std::string CommandServer::controller() const {
  if (local_control_) return "local";
  const Session* h = find(controller_);
  return h ? h->name : "";
}

void CommandServer::on_line(SessionId session, const std::string& raw, double t_s) {
  Session* s = find(session);
  if (!s || s->lost || s->closed) return;
  s->last_line_s = t_s;
  if (s->authenticating) {
    // Replies stay in order: what follows a CONNECT waits until its password is checked;
    // beyond held_lines only the count is kept, and each such line is refused in turn.
    if (s->overflow == 0 && s->held.size() < options_.serving.held_lines) {
      s->held.push_back(raw);
    } else {
      ++s->overflow;
    }
    return;
  }
  handle(*s, raw, t_s);
}

void CommandServer::handle(Session& s, const std::string& raw, double t_s) {
  const std::uint64_t id = s.next_id++;
  const rcp::ParseResult parsed = rcp::parse(raw, kMaxRcpLine);
  if (!parsed && parsed.error().code == rcp::code::kLineTooLong) {
    ko(s, id, parsed.error().code, parsed.error().message);
    return;
  }
  // The session and availability rules come before the arguments: a line that names a
  // known command is refused for the session's state (530) or for a missing capability
  // (502) even when its arguments are wrong, as SMTP servers answer 502 unread.
  const std::optional<rcp::Verb> verb =
      parsed ? rcp::verb_of(parsed.value()) : rcp::verb_of(strip_terminator(raw));
  if (!verb) {
    ko(s, id, parsed.error().code, parsed.error().message);
    return;
  }
  if (*verb != rcp::Verb::Connect && !s.connected) {
    ko(s, id, rcp::code::kNotConnected, "not connected; send CONNECT <profile> first");
    return;
  }
  if (parsed && rcp::origin_of(parsed.value()) == rcp::Origin::Robot) {
    ko(s, id, rcp::code::kUnavailable,
       std::string(rcp::to_string(*verb)) + " is a line the robot sends, not one it takes");
    return;
  }
  if (const auto refusal = unserved(*verb)) {
    ko(s, id, refusal->first, refusal->second);
    return;
  }
  if (!parsed) {
    ko(s, id, parsed.error().code, parsed.error().message);
    return;
  }
  execute(s, id, parsed.value(), t_s);
}

// One overload per alternative of rcp::Command and no catch-all: a command added to the
// codec does not compile here until the server says what it does with it.
struct CommandServer::Dispatch {
  CommandServer& server;
  Session& s;
  std::uint64_t id;
  double t_s;
  const rcp::Command& command;

  void operator()(const rcp::Connect& c) { server.connect(s, id, c, t_s); }
  void operator()(const rcp::Disconnect&) { server.disconnect(s, id, t_s); }
  void operator()(const rcp::ControlBegin&) { server.control_begin(s, id); }
  void operator()(const rcp::ControlEnd&) { server.control_end(s, id, t_s); }
  void operator()(const rcp::Stop&) {
    // Any connected session may stop the robot: STOP is the emergency button.
    server.cancel_all(rcp::code::kBusy, "stopped by command " + std::to_string(id));
    server.ok(s, id, rcp::Progress::Completed);
  }
  void operator()(const rcp::Move& m) { server.move(s, id, m); }
  void operator()(const rcp::QueryPosition&) { server.query_position(s, id); }
  void operator()(const rcp::QuerySensor& q) { server.query_sensor(s, id, q.labels); }
  void operator()(const rcp::QueryParam& p) { server.query_param(s, id, p.name); }
  void operator()(const rcp::Set& st) { server.set(s, id, st); }
  void operator()(const rcp::Direct& d) { server.direct(s, id, d.command); }
  void operator()(const rcp::UseObject& u) { server.use_object(s, id, u); }
  void operator()(const rcp::RejectSkill& r) { server.reject_skill(s, id, r); }
  void operator()(const rcp::UseStrategy& u) { server.use_strategy(s, id, u); }
  void operator()(const rcp::GotoObject&) { server.goal(s, id, command); }
  void operator()(const rcp::GotoPoint&) { server.goal(s, id, command); }
  void operator()(const rcp::GrabObject&) { server.goal(s, id, command); }
  void operator()(const rcp::DropObject&) { server.goal(s, id, command); }
  void operator()(const rcp::RunBehaviour& b) { server.run_behaviour(s, id, b.name); }
  // Lines the robot sends: handle() refuses them before they get here.
  void operator()(const rcp::Position&) { robot_line(); }
  void operator()(const rcp::SelectStrategy&) { robot_line(); }
  void operator()(const rcp::Ok&) { robot_line(); }
  void operator()(const rcp::Ko&) { robot_line(); }
  void operator()(const rcp::SensorData&) { robot_line(); }
  void operator()(const rcp::ParamData&) { robot_line(); }
  void operator()(const rcp::NotifySkillRequired&) { robot_line(); }
  void operator()(const rcp::NotifySkillReady&) { robot_line(); }
  void operator()(const rcp::NotifyState&) { robot_line(); }
  void operator()(const rcp::NotifySensor&) { robot_line(); }
  void operator()(const rcp::NotifyMessage&) { robot_line(); }
  void operator()(const rcp::NotifySkillRefused&) { robot_line(); }

  void robot_line() {
    server.ko(s, id, rcp::code::kUnavailable,
              std::string(rcp::to_string(rcp::verb_of(command))) +
                  " is a line the robot sends, not one it takes");
  }
};

void CommandServer::execute(Session& s, std::uint64_t id, const rcp::Command& command, double t_s) {
  std::visit(Dispatch{*this, s, id, t_s, command}, command);
}

void CommandServer::disconnect(Session& s, std::uint64_t id, double t_s) {
  if (controller_ == s.id) {
    cancel_all(rcp::code::kBusy, "the operator disconnected (command " + std::to_string(id) + ")");
    release_control(s.id, t_s);
  }
  ok(s, id, rcp::Progress::Completed);
  s.connected = false;
  s.finished = true;
  // A clean end: the next connection of this user is a new session.
  if (auto it = accounts_.find(s.name); it != accounts_.end() && it->second == s.account) {
    accounts_.erase(it);
  }
  s.account.reset();
}

void CommandServer::control_end(Session& s, std::uint64_t id, double t_s) {
  if (controller_ != s.id) {
    ko(s, id, rcp::code::kNoControl, "control is not held");
    return;
  }
  cancel_all(rcp::code::kBusy, "control ended by command " + std::to_string(id));
  release_control(s.id, t_s);
  ok(s, id, rcp::Progress::Completed);
}

void CommandServer::tick(double t_s) {
  const double dt = last_tick_s_ < 0 ? 0 : std::max(0.0, t_s - last_tick_s_);
  last_tick_s_ = t_s;

  tick_logins(t_s);
  tick_sessions(t_s);

  // The watchdog: the controlling link was lost and nobody came back in time.
  if (lost_deadline_s_ >= 0 && t_s >= lost_deadline_s_) {
    const SessionId lost = controller_;
    cancel_all(rcp::code::kLinkLost, "link lost; stopped after watchdog_s = " +
                                         number(options_.serving.watchdog_s.value) + " s");
    release_control(lost, t_s);
    sessions_.erase(lost);
  }

  tick_motion(dt);
  tick_store(t_s);
}

void CommandServer::tick_sessions(double t_s) {
  const RcpServing& lim = options_.serving;
  for (auto& [id, s] : sessions_) {
    if (s.opened_s < 0) s.opened_s = t_s;
    if (s.last_line_s < 0) s.last_line_s = s.opened_s;
    if (s.finished || s.lost) continue;
    // Sessions that never connected are closed after login_timeout_s.
    if (!s.connected && !s.authenticating &&
        t_s - s.opened_s >= lim.login_timeout_s.value + s.login_grace_s) {
      send_to(s, rcp::Ko{std::nullopt, rcp::code::kServiceUnavailable,
                         "no CONNECT within " + number(lim.login_timeout_s.value) + " s; closing"});
      s.finished = s.closed = true;
    }
    // A logged-in session without control that says nothing gives its slot back; a console
    // that waits for each answer before its next line is silent for a round trip too.
    if (s.connected && id != controller_ && lim.idle_timeout_s > 0 &&
        t_s - s.last_line_s >= lim.idle_timeout_s + 2 * s.login_grace_s) {
      send_to(
          s, rcp::Ko{std::nullopt, rcp::code::kServiceUnavailable,
                     "no line for " + number(lim.idle_timeout_s) + " s (idle_timeout_s); closing"});
      s.finished = s.closed = true;
    }
  }

  // The liveness rule: motions run for a controller who has gone silent on an open link.
  if (options_.liveness_s > 0 && controller_ != 0 && lost_deadline_s_ < 0 && !queue_.empty()) {
    Session* c = find(controller_);
    if (c && !c->lost && t_s - c->last_line_s >= options_.liveness_s) {
      cancel_all(rcp::code::kLinkLost, "no line from " + c->name + " for liveness_s = " +
                                           number(options_.liveness_s) + " s; stopped");
      controller_ = 0;
      // Everyone is told, the silent controller too: its link may still deliver.
      notify_others(0, "CONTROL", "none");
    }
  }
}

std::optional<std::pair<int, std::string>> CommandServer::unserved(rcp::Verb verb) const {
  const std::string name(rcp::to_string(verb));
  auto needs = [&](const char* component) {
    return std::make_pair(
        rcp::code::kUnavailable,
        name + " needs a " + component + " component, which this graph does not have");
  };
  switch (verb) {
    case rcp::Verb::Connect:
    case rcp::Verb::Disconnect:
    case rcp::Verb::Control:
    case rcp::Verb::Move:
    case rcp::Verb::Stop:
    case rcp::Verb::Query:
    case rcp::Verb::Set:
    case rcp::Verb::Direct:
      return std::nullopt;
    case rcp::Verb::Goto:
      if (!locomotion_) return needs("locomotion");
      return std::nullopt;
    case rcp::Verb::Grab:
    case rcp::Verb::Drop:
      if (!manipulation_) return needs("manipulation");
      return std::nullopt;
    case rcp::Verb::Run:
      if (!store_) {
        return std::make_pair(rcp::code::kNoStore,
                              "RUN BEHAVIOUR needs a store of behaviours (store: in the graph), "
                              "which this graph does not have");
      }
      return std::nullopt;
    case rcp::Verb::Use:
    case rcp::Verb::Reject:
      if (!store_) {
        return std::make_pair(rcp::code::kNoStore,
                              name +
                                  " needs a store of skills (store: in the graph), which this "
                                  "graph does not have");
      }
      return std::nullopt;
    default:
      return std::make_pair(rcp::code::kUnavailable, name + " is not available in this graph");
  }
}

}  // namespace rhr::core
