#include "rhr/core/roles/command_server.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "rhr/sdk/skill_io.hpp"

namespace rhr::core {

namespace rcp = sdk::rcp;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHeadTolerance = 0.5 * kPi / 180.0;  // a head move is done within 0.5°
constexpr std::size_t kMaxHeldLines = 64;             // lines held while a login is checked
constexpr std::size_t kMaxPendingLogins = 16;         // each Argon2 check takes 64 MiB
constexpr std::size_t kMaxStrategies = 24;            // 24 names of 128 bytes fit in a line
constexpr std::size_t kMaxChoices = 16;               // USE commands waiting for a strategy

// A task name RCP can carry as a strategy: the `name` rule of the grammar.
bool is_name(const std::string& text) {
  const rcp::ParseResult r = rcp::parse("USE STRATEGY FOR 1 " + text);
  return r && std::get<rcp::UseStrategy>(r.value()).strategy == text;
}

std::string object_ref(const std::string& id) { return "OBJECT(" + id + ")"; }

std::string_view strip_terminator(std::string_view line) {
  if (!line.empty() && line.back() == '\n') line.remove_suffix(1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::optional<double> read_number(const std::string& text) {
  const rcp::ParseResult r = rcp::parse("POSITION " + text + " 0 0");
  if (!r) return std::nullopt;  // the codec's decimals: no exponent, inf or nan
  return std::get<rcp::Position>(r.value()).x.value;
}

}  // namespace

// A user's commands outlive a lost link: a reconnecting session continues its ids and
// can ask for the state of what it sent before.
struct CommandServer::Account {
  std::uint64_t last_id = 0;
  std::map<std::uint64_t, Record> records;
  bool live = false;  // a connected session uses it
  void record(std::uint64_t id, std::string state, std::size_t keep) {
    last_id = std::max(last_id, id);
    records[id].state = std::move(state);
    while (records.size() > keep) records.erase(records.begin());
  }
};

// Checks passwords off the control thread: an Argon2id verification takes ~0.1 s and
// 64 MiB, far longer than a control tick. One worker, so a flood of logins costs one
// core and a bounded amount of memory.
class CommandServer::Verifier {
 public:
  struct Job {
    SessionId session;
    std::uint64_t id;
    std::string hash;
    std::string password;
    std::string name;
    bool observer;
  };
  struct Result {
    Job job;
    bool ok;
  };
  Verifier() : thread_([this] { run(); }) {}
  ~Verifier() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  bool submit(Job job) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (jobs_.size() + busy_ >= kMaxPendingLogins) return false;
    jobs_.push_back(std::move(job));
    cv_.notify_all();
    return true;
  }
  std::vector<Result> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Result> out;
    out.swap(done_);
    return out;
  }

 private:
  void run() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      cv_.wait(lock, [this] { return quit_ || !jobs_.empty(); });
      if (quit_) return;
      Job job = std::move(jobs_.front());
      jobs_.pop_front();
      busy_ = 1;
      lock.unlock();
      const bool ok = !job.hash.empty() && verify_password(job.hash, job.password);
      std::fill(job.password.begin(), job.password.end(), '\0');
      lock.lock();
      busy_ = 0;
      done_.push_back({std::move(job), ok});
    }
  }
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  std::vector<Result> done_;
  std::size_t busy_ = 0;
  bool quit_ = false;
  std::thread thread_;
};

CommandServer::CommandServer(sdk::Plant& plant, sdk::Locomotion* locomotion,
                             CommandServerOptions options)
    : CommandServer(plant, CommandServerComponents{locomotion, nullptr, nullptr, {}},
                    std::move(options)) {}

CommandServer::CommandServer(sdk::Plant& plant, CommandServerComponents components,
                             CommandServerOptions options)
    : plant_(plant),
      locomotion_(components.locomotion),
      manipulation_(components.manipulation),
      store_(components.store),
      named_(std::move(components.named)),
      options_(std::move(options)) {
  if (options_.users) verifier_ = std::make_unique<Verifier>();
}

CommandServer::~CommandServer() = default;

CommandServer::SessionId CommandServer::open(Send send, double login_grace_s) {
  Session s;
  s.login_grace_s = login_grace_s;
  s.id = next_session_++;
  s.send = std::move(send);
  s.opened_s = last_tick_s_;
  const SessionId id = s.id;
  sessions_.emplace(id, std::move(s));
  return id;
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
  if (!s || s->lost) return;
  if (s->authenticating) {
    // Replies stay in order: what follows a CONNECT waits until its password is checked.
    if (s->held.size() >= kMaxHeldLines) {
      send_to(*s, rcp::Ko{std::nullopt, rcp_code::kServiceUnavailable,
                          "too many lines while the login is checked; line dropped"});
      return;
    }
    s->held.push_back(raw);
    return;
  }
  handle(*s, raw, t_s);
}

void CommandServer::handle(Session& s, const std::string& raw, double t_s) {
  const std::uint64_t id = s.next_id++;
  const rcp::ParseResult parsed = rcp::parse(raw, kMaxRcpLine);
  if (!parsed && parsed.error().code == rcp_code::kLineTooLong) {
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
    ko(s, id, rcp_code::kNotConnected, "not connected; send CONNECT <profile> first");
    return;
  }
  if (parsed && rcp::origin_of(parsed.value()) == rcp::Origin::Robot) {
    ko(s, id, rcp_code::kUnavailable,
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

void CommandServer::execute(Session& s, std::uint64_t id, const rcp::Command& command, double t_s) {
  if (const auto* c = std::get_if<rcp::Connect>(&command)) {
    connect(s, id, *c);
  } else if (std::holds_alternative<rcp::Disconnect>(command)) {
    if (controller_ == s.id) {
      cancel_all(rcp_code::kBusy, "the operator disconnected (command " + std::to_string(id) + ")");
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
  } else if (std::holds_alternative<rcp::ControlBegin>(command)) {
    control_begin(s, id);
  } else if (std::holds_alternative<rcp::ControlEnd>(command)) {
    if (controller_ != s.id) {
      ko(s, id, rcp_code::kNoControl, "control is not held");
      return;
    }
    cancel_all(rcp_code::kBusy, "control ended by command " + std::to_string(id));
    release_control(s.id, t_s);
    ok(s, id, rcp::Progress::Completed);
  } else if (std::holds_alternative<rcp::Stop>(command)) {
    // Any connected session may stop the robot: STOP is the emergency button.
    cancel_all(rcp_code::kBusy, "stopped by command " + std::to_string(id));
    ok(s, id, rcp::Progress::Completed);
  } else if (const auto* m = std::get_if<rcp::Move>(&command)) {
    move(s, id, *m);
  } else if (std::holds_alternative<rcp::QueryPosition>(command)) {
    query_position(s, id);
  } else if (const auto* q = std::get_if<rcp::QuerySensor>(&command)) {
    query_sensor(s, id, q->labels);
  } else if (const auto* p = std::get_if<rcp::QueryParam>(&command)) {
    query_param(s, id, p->name);
  } else if (const auto* st = std::get_if<rcp::Set>(&command)) {
    set(s, id, *st);
  } else if (const auto* d = std::get_if<rcp::Direct>(&command)) {
    direct(s, id, d->command);
  } else if (const auto* u = std::get_if<rcp::UseObject>(&command)) {
    use_object(s, id, u->object);
  } else if (const auto* us = std::get_if<rcp::UseStrategy>(&command)) {
    use_strategy(s, id, *us);
  } else if (std::holds_alternative<rcp::GotoObject>(command) ||
             std::holds_alternative<rcp::GotoPoint>(command) ||
             std::holds_alternative<rcp::GrabObject>(command) ||
             std::holds_alternative<rcp::DropObject>(command)) {
    goal(s, id, command);
  } else {
    ko(s, id, rcp_code::kUnavailable,
       std::string(rcp::to_string(rcp::verb_of(command))) + " is not available in this graph");
  }
}

void CommandServer::connect(Session& s, std::uint64_t id, const rcp::Connect& c) {
  if (s.connected) {
    ko(s, id, rcp_code::kBusy, "already connected as " + s.name + "; DISCONNECT first");
    return;
  }
  if (!options_.users) {
    // An open robot: the profile is the name; credentials, if any, name the user.
    const std::string name = c.user.empty() ? c.profile : c.user;
    connected(s, id, name, c.profile == "observer");
    return;
  }
  const UserDirectory& users = *options_.users;
  auto profile = users.profiles.find(c.profile);
  if (profile == users.profiles.end()) {
    ko(s, id, rcp_code::kRefused, "unknown profile '" + c.profile + "'");
    return;
  }
  if (c.user.empty()) {
    ko(s, id, rcp_code::kRefused,
       "this robot needs credentials: CONNECT <profile> <user> <password>");
    return;
  }
  // An unknown user is checked against no hash, so the reply cannot tell it apart.
  Verifier::Job job{s.id, id, {}, c.password, c.user, profile->second == ProfileRole::Observer};
  auto user = users.users.find(c.user);
  if (user != users.users.end() &&
      std::find(user->second.profiles.begin(), user->second.profiles.end(), c.profile) !=
          user->second.profiles.end()) {
    job.hash = user->second.hash;
  }
  if (!verifier_->submit(std::move(job))) {
    ko(s, id, rcp_code::kServiceUnavailable, "too many logins in progress; try again");
    return;
  }
  s.authenticating = true;
}

void CommandServer::connected(Session& s, std::uint64_t id, const std::string& name,
                              bool observer) {
  s.connected = true;
  s.observer = observer;
  s.name = name;
  auto& account = accounts_[name];
  bool resumed = false;
  if (account && !account->live) {
    // The previous connection of this user was lost: continue its ids and its control.
    resumed = true;
    s.next_id = std::max(s.next_id, account->last_id + 1);
  } else if (!account || account->live) {
    account = std::make_shared<Account>();
  }
  account->live = true;
  s.account = account;
  ok(s, id, rcp::Progress::Completed);
  if (!resumed) return;
  send_to(s, rcp::NotifyState{"SESSION", "resumed " + std::to_string(account->last_id)});
  // A lost controller that comes back within the watchdog keeps control and its motions.
  const Session* holder = find(controller_);
  if (holder && holder->lost && holder->name == name && !observer) {
    const SessionId old = controller_;
    controller_ = s.id;
    lost_deadline_s_ = -1;
    for (auto& r : queue_) {
      if (r.session == old) r.session = s.id;
    }
    for (auto& c : choices_) {
      if (c.session == old) c.session = s.id;
    }
    sessions_.erase(old);
    send_to(s, rcp::NotifyState{"CONTROL", name});
  }
}

void CommandServer::control_begin(Session& s, std::uint64_t id) {
  if (s.observer) {
    ko(s, id, rcp_code::kNoControl, "profile of " + s.name + " observes; it may not take control");
    return;
  }
  if (controller_ == s.id) {
    ok(s, id, rcp::Progress::Completed);
    return;
  }
  if (local_control_ || controller_ != 0) {
    ko(s, id, rcp_code::kControlHeld, "control is held by " + holder_name());
    return;
  }
  controller_ = s.id;
  ok(s, id, rcp::Progress::Completed);
  notify_others(s.id, "CONTROL", s.name);
}

void CommandServer::release_control(SessionId from, double t_s) {
  (void)t_s;
  if (controller_ != from) return;
  controller_ = 0;
  lost_deadline_s_ = -1;
  notify_others(from, "CONTROL", "none");
}

bool CommandServer::may_move(Session& s, std::uint64_t id, const std::string& what) {
  if (s.observer) {
    ko(s, id, rcp_code::kNoControl, s.name + " observes; observers may not " + what);
    return false;
  }
  if (controller_ == s.id) return true;
  if (local_control_ || controller_ != 0) {
    ko(s, id, rcp_code::kControlHeld, "control is held by " + holder_name());
  } else {
    ko(s, id, rcp_code::kNoControl, "send CONTROL BEGIN before " + what);
  }
  return false;
}

void CommandServer::link_lost(SessionId session, double t_s) {
  Session* s = find(session);
  if (!s || s->lost) return;
  s->lost = true;
  s->send = nullptr;
  if (s->account) s->account->live = false;
  if (controller_ == session && !s->finished) {
    lost_deadline_s_ = t_s + options_.watchdog_s;
    notify_others(session, "CONTROL", s->name + " (link lost)");
    return;  // kept until the watchdog fires or the user comes back
  }
  choices_.erase(std::remove_if(choices_.begin(), choices_.end(),
                                [session](const Choice& c) { return c.session == session; }),
                 choices_.end());
  sessions_.erase(session);
}

void CommandServer::take_local_control(double t_s) {
  (void)t_s;
  cancel_all(rcp_code::kBusy, "control taken back by the local console");
  local_control_ = true;
  const SessionId old = controller_;
  controller_ = 0;
  lost_deadline_s_ = -1;
  if (Session* h = find(old); h && h->lost) sessions_.erase(old);
  notify_others(0, "CONTROL", "local");
}

void CommandServer::release_local_control(double t_s) {
  (void)t_s;
  if (!local_control_) return;
  local_control_ = false;
  notify_others(0, "CONTROL", "none");
}

void CommandServer::move(Session& s, std::uint64_t id, const rcp::Move& m) {
  if (!may_move(s, id, "MOVE")) return;
  if (m.type == "HEAD") {
    move_head(s, id, m);
  } else if (m.type == "WALKING" || m.type == "TURNING") {
    if (!locomotion_) {
      ko(s, id, rcp_code::kUnavailable,
         "MOVE " + m.type + " needs a locomotion component, which this graph does not have");
      return;
    }
    // The codec has checked the shape: WALKING FORWARD|BACKWARD n STEPS, TURNING
    // LEFT|RIGHT n DEGREES.
    sdk::LocomotionRequest req;
    const double n = m.count.value;
    if (m.type == "WALKING") {
      if (!(n >= 1) || n != std::floor(n) || n > 10000) {
        ko(s, id, rcp_code::kBadArgument, "MOVE WALKING needs a whole number of steps, 1 to 10000");
        return;
      }
      req.type = sdk::LocomotionRequest::Walk;
      req.steps = static_cast<int>(m.direction == "BACKWARD" ? -n : n);
    } else {
      if (!(n > 0)) {
        ko(s, id, rcp_code::kBadArgument, "MOVE TURNING needs a positive angle");
        return;
      }
      req.type = sdk::LocomotionRequest::Turn;
      req.angle_rad = (m.direction == "RIGHT" ? -n : n) * kPi / 180.0;
    }
    walk(s, id, req);
  } else {
    ko(s, id, rcp_code::kUnavailable, "MOVE " + m.type + ": no component of this graph moves so");
  }
}

void CommandServer::query_position(Session& s, std::uint64_t id) {
  sdk::Pose2D p;
  if (locomotion_) {
    p = locomotion_->odometry();
  } else {
    p.confidence = 1.0;  // the robot has not moved since start
  }
  // Millimetres and hundredths of confidence are all an operator can use.
  send_to(s, rcp::Position{{p.x, 3}, {p.y, 3}, {std::clamp(p.confidence, 0.0, 1.0), 2}});
  ok(s, id, rcp::Progress::Completed);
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
  if (locomotion_) locomotion_->request({sdk::LocomotionRequest::Stop});
  if (manipulation_) manipulation_->request({});  // a default request is Stop
}

void CommandServer::move_head(Session& s, std::uint64_t id, const rcp::Move& m) {
  // The codec has checked the shape: UP|DOWN|LEFT|RIGHT, [0, 360], DEGREES.
  const double count = m.count.value;
  std::string joint;
  double sign = 1;
  if (m.direction == "LEFT" || m.direction == "RIGHT") {
    joint = "head_pan";
    sign = m.direction == "LEFT" ? 1 : -1;
  } else {
    joint = "head_tilt";
    sign = m.direction == "UP" ? 1 : -1;
  }
  std::size_t index = 0;
  try {
    index = plant_.joint_index(joint);
  } catch (const std::out_of_range&) {
    ko(s, id, rcp_code::kUnavailable, "this robot has no joint '" + joint + "'");
    return;
  }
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
  r.session = s.id;
  r.id = id;
  r.joints = {index};
  r.targets = {target};
  queue_.push_back(std::move(r));
  ok(s, id, rcp::Progress::Queued);
}

std::optional<std::string> CommandServer::param(const std::string& name) const {
  if (name == "head_speed") return number(options_.head_speed_dps);
  if (name == "watchdog_s") return number(options_.watchdog_s);
  if (name == "login_timeout_s") return number(options_.login_timeout_s);
  if (name == "control") {
    const std::string c = controller();
    return c.empty() ? "none" : c;
  }
  return std::nullopt;
}

std::optional<std::pair<int, std::string>> CommandServer::set_param(const std::string& name,
                                                                    const std::string& value) {
  struct Range {
    const char* name;
    double lo, hi;
    double* field;
    const char* unit;
  };
  const Range ranges[] = {
      {"head_speed", 0, 360, &options_.head_speed_dps, "degrees/s; 0: the joints' limits"},
      {"watchdog_s", 0.001, 86400, &options_.watchdog_s, "s"},
      {"login_timeout_s", 0.001, 86400, &options_.login_timeout_s, "s"},
  };
  for (const auto& r : ranges) {
    if (name != r.name) continue;
    const auto v = read_number(value);
    if (!v || *v < r.lo || *v > r.hi) {
      return std::make_pair(rcp_code::kBadArgument, name + " must be a number in [" + number(r.lo) +
                                                        ", " + number(r.hi) + "] (" + r.unit + ")");
    }
    *r.field = *v;
    return std::nullopt;
  }
  if (name == "control" || name.rfind("command.", 0) == 0) {
    return std::make_pair(rcp_code::kBadArgument, "parameter '" + name + "' is read-only");
  }
  return std::make_pair(rcp_code::kNoSuchItem,
                        "no parameter '" + name +
                            "' (head_speed, watchdog_s, login_timeout_s; read-only: control, "
                            "command.<id>)");
}

void CommandServer::query_param(Session& s, std::uint64_t id, const std::string& name) {
  if (name.rfind("command.", 0) == 0) {
    // The state of one of this session's commands, also after a resumed connection.
    const std::string digits = name.substr(8);
    char* end = nullptr;
    const unsigned long long n = std::strtoull(digits.c_str(), &end, 10);
    const bool numeric = !digits.empty() && digits.size() <= 20 && end && *end == '\0' &&
                         std::isdigit(static_cast<unsigned char>(digits[0]));
    auto it = numeric && s.account ? s.account->records.find(n)
                                   : std::map<std::uint64_t, Record>::iterator{};
    if (!numeric || !s.account || it == s.account->records.end()) {
      ko(s, id, rcp_code::kNoSuchItem, "no command " + digits + " in this session");
      return;
    }
    send_to(s, rcp::ParamData{name, it->second.state});
    ok(s, id, rcp::Progress::Completed);
    return;
  }
  const auto v = param(name);
  if (!v) {
    ko(s, id, rcp_code::kNoSuchItem,
       "no parameter '" + name +
           "' (head_speed, watchdog_s, login_timeout_s, control, command.<id>)");
    return;
  }
  send_to(s, rcp::ParamData{name, *v});
  ok(s, id, rcp::Progress::Completed);
}

void CommandServer::set(Session& s, std::uint64_t id, const rcp::Set& st) {
  if (!may_move(s, id, "SET")) return;
  if (auto err = set_param(st.name, st.value)) {
    ko(s, id, err->first, err->second);
    return;
  }
  ok(s, id, rcp::Progress::Completed);
}
void CommandServer::query_sensor(Session& s, std::uint64_t id, std::vector<std::string> labels) {
  // QUERY SENSOR [<label>, ..., <label>]; no labels: every sensor.
  for (auto& l : labels) {
    for (char& c : l) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  const auto readings = plant_.sensors();
  if (labels.empty()) labels = {"encoders", "contacts", "grips", "imu"};
  auto fixed = [](double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6f", v);
    return std::string(buf);
  };
  // A plant's contact or grip name with a blank would split the word.
  auto word = [](const std::string& name) {
    std::string w = rcp::sanitize(name, 64);
    for (char& c : w) {
      if (c == ' ') c = '_';
    }
    return w.empty() ? std::string("?") : w;
  };
  std::vector<rcp::SensorData> lines;
  for (const auto& label : labels) {
    rcp::SensorData d{label, {}};
    if (label == "encoders") {
      for (Eigen::Index i = 0; i < readings.encoders.size(); ++i) {
        d.values.push_back(fixed(readings.encoders[i]));
      }
    } else if (label == "contacts") {
      for (const auto& c : readings.contacts)
        d.values.push_back(word(c.name) + '=' + fixed(c.normal_force_n));
    } else if (label == "grips") {
      for (const auto& g : readings.grips)
        d.values.push_back(word(g.name) + '=' + fixed(g.force_n));
    } else if (label == "imu") {
      if (readings.imu) {
        const auto& m = *readings.imu;
        d.values.push_back("gyro=" + fixed(m.angular_velocity.x()) + ',' +
                           fixed(m.angular_velocity.y()) + ',' + fixed(m.angular_velocity.z()));
        d.values.push_back("accel=" + fixed(m.linear_acceleration.x()) + ',' +
                           fixed(m.linear_acceleration.y()) + ',' +
                           fixed(m.linear_acceleration.z()));
      }
    } else {
      ko(s, id, rcp_code::kBadArgument,
         "unknown sensor label '" + label + "' (encoders, contacts, grips, imu)");
      return;
    }
    lines.push_back(std::move(d));
  }
  for (const auto& l : lines) send_to(s, l);
  ok(s, id, rcp::Progress::Completed);
}

void CommandServer::tick(double t_s) {
  const double dt = last_tick_s_ < 0 ? 0 : std::max(0.0, t_s - last_tick_s_);
  last_tick_s_ = t_s;

  // Logins whose password check has finished; then the lines they held, in order.
  if (verifier_) {
    for (auto& r : verifier_->take()) {
      Session* s = find(r.job.session);
      if (!s) continue;
      s->authenticating = false;
      if (r.ok) {
        connected(*s, r.job.id, r.job.name, r.job.observer);
      } else {
        ko(*s, r.job.id, rcp_code::kRefused, "bad user, password or profile");
      }
      while (!s->held.empty() && !s->authenticating && !s->lost) {
        const std::string line = std::move(s->held.front());
        s->held.pop_front();
        handle(*s, line, t_s);
      }
    }
  }

  // Sessions that never connected are closed after login_timeout_s.
  for (auto& [id, s] : sessions_) {
    if (s.opened_s < 0) s.opened_s = t_s;
    if (!s.connected && !s.finished && !s.authenticating &&
        t_s - s.opened_s >= options_.login_timeout_s + s.login_grace_s) {
      send_to(s, rcp::Ko{std::nullopt, rcp_code::kServiceUnavailable,
                         "no CONNECT within " + number(options_.login_timeout_s) + " s; closing"});
      s.finished = true;
    }
  }

  // The watchdog: the controlling link was lost and nobody came back in time.
  if (lost_deadline_s_ >= 0 && t_s >= lost_deadline_s_) {
    const SessionId lost = controller_;
    cancel_all(rcp_code::kLinkLost,
               "link lost; stopped after watchdog_s = " + number(options_.watchdog_s) + " s");
    release_control(lost, t_s);
    sessions_.erase(lost);
  }

  if (queue_.empty()) return;
  Running& r = queue_.front();
  Session* owner = find(r.session);
  if (r.legs || r.arm) {
    if (tick_legs(r, owner)) queue_.pop_front();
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
  const double step = options_.head_speed_dps * kPi / 180.0 * dt;
  for (std::size_t k = 0; k < r.joints.size(); ++k) {
    if (options_.head_speed_dps > 0) {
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

namespace rhr::core {

std::optional<std::pair<int, std::string>> CommandServer::unserved(rcp::Verb verb) const {
  const std::string name(rcp::to_string(verb));
  auto needs = [&](const char* component) {
    return std::make_pair(rcp_code::kUnavailable, name + " needs a " + component +
                                                      " component, which this graph does not have");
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
    case rcp::Verb::Use:
      if (!store_) {
        return std::make_pair(rcp_code::kNoStore,
                              "USE needs a store of skills (store: in the graph), which this "
                              "graph does not have");
      }
      return std::nullopt;
    default:
      return std::make_pair(rcp_code::kUnavailable, name + " is not available in this graph");
  }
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
  if (std::holds_alternative<rcp::DropObject>(command)) {
    sdk::ManipulationRequest req;
    req.type = sdk::ManipulationRequest::Release;
    Running r;
    r.session = s.id;
    r.id = id;
    r.arm = req;
    queue_.push_back(std::move(r));
    ok(s, id, rcp::Progress::Queued);
    return;
  }
  // An object is found by perception; the command server is given none, so it cannot
  // know where the object is.
  ko(s, id, rcp_code::kUnavailable,
     name +
         " OBJECT needs a perception component to locate the object, which this robot's "
         "command server does not have");
}

void CommandServer::walk(Session& s, std::uint64_t id, const sdk::LocomotionRequest& request) {
  Running r;
  r.session = s.id;
  r.id = id;
  r.legs = request;
  queue_.push_back(std::move(r));
  ok(s, id, rcp::Progress::Queued);
}

bool CommandServer::tick_legs(Running& r, Session* owner) {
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
    plant_.command(r.legs ? locomotion_->update(plant_.joint_state(), plant_.joint_names())
                          : manipulation_->update(plant_.joint_state(), plant_.joint_names()));
  } catch (const std::exception& e) {
    if (r.legs) {
      locomotion_->request({sdk::LocomotionRequest::Stop});
    } else {
      manipulation_->request({});
    }
    if (owner) ko(*owner, r.id, rcp_code::kMotionFailed, std::string(who) + ": " + e.what());
    return true;
  }
  switch (status()) {
    case sdk::MotionStatus::Completed:
      if (owner) ok(*owner, r.id, rcp::Progress::Completed);
      return true;
    case sdk::MotionStatus::Failed:
      if (owner)
        ko(*owner, r.id, rcp_code::kMotionFailed, std::string(who) + " could not complete it");
      return true;
    case sdk::MotionStatus::Stopped:
      if (owner) ko(*owner, r.id, rcp_code::kBusy, std::string(who) + " stopped");
      return true;
    default:
      return false;
  }
}

void CommandServer::use_object(Session& s, std::uint64_t id, const std::string& object) {
  if (!may_move(s, id, "USE")) return;
  std::size_t waiting = 0;
  for (const auto& c : choices_) waiting += c.session == s.id ? 1 : 0;
  if (waiting >= kMaxChoices) {
    ko(s, id, rcp_code::kBusy,
       std::to_string(waiting) + " USE commands already wait for a strategy; answer them first");
    return;
  }
  std::vector<sdk::SkillRecord> listed;
  try {
    listed = store_->list_skills(object);
  } catch (const std::exception& e) {
    ko(s, id, rcp_code::kStoreFailed,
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
    if (!is_name(r.task) || (!skills.empty() && skills.back().task == r.task)) continue;
    r.document.clear();  // downloaded again once chosen
    select.strategies.push_back(r.task);
    skills.push_back(std::move(r));
  }
  ok(s, id, rcp::Progress::Queued);
  if (skills.empty()) {
    send_to(s, rcp::NotifySkillRequired{id, object});
    ko(s, id, rcp_code::kSkillRequired,
       "no skill for " + object_ref(object) + " in the store; teach one, then send USE " +
           object_ref(object) + " again");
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
    ko(s, id, rcp_code::kNoSuchItem,
       "no USE command " + std::to_string(u.command_id) + " waits for a strategy");
    return;
  }
  auto skill = std::find_if(it->skills.begin(), it->skills.end(),
                            [&](const sdk::SkillRecord& r) { return r.task == u.strategy; });
  if (skill == it->skills.end()) {
    std::string offered;
    for (const auto& r : it->skills) offered += (offered.empty() ? "" : ", ") + r.task;
    ko(s, id, rcp_code::kNoSuchItem,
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
    ko(s, choice.id, rcp_code::kStoreFailed, "the store cannot give " + what + ": " + e.what());
    return;
  }
  if (!record) {
    ko(s, choice.id, rcp_code::kNoSuchItem, what + " is no longer in the store");
    return;
  }
  try {
    (void)sdk::from_document(record->document, chosen.task + " v" + std::to_string(chosen.version));
  } catch (const std::exception& e) {
    ko(s, choice.id, rcp_code::kBadSkill, what + " is malformed: " + e.what());
    return;
  }
  ko(s, choice.id, rcp_code::kUnavailable,
     manipulation_
         ? "reproducing " + what +
               " needs a learner to turn the skill into a policy, and this robot's command "
               "server is given none"
         : "reproducing " + what +
               " needs a manipulation component, which this graph does not have");
}

void CommandServer::direct(Session& s, std::uint64_t id, const std::string& text) {
  // DIRECT <component> <text>: the first word names a component of the robot's role.
  const std::string name = text.substr(0, text.find_first_of(" \t"));
  if (named_.find(name) == named_.end()) {
    std::string names;
    for (const auto& [n, c] : named_) names += (names.empty() ? "" : ", ") + n;
    ko(s, id, rcp_code::kNoSuchItem,
       "no component '" + name + "' in this robot (" + (names.empty() ? "none" : names) + ")");
    return;
  }
  ko(s, id, rcp_code::kUnavailable, "component '" + name + "' has no direct interface");
}

}  // namespace rhr::core
