#pragma once
/// @file
/// The robot's RCP command server (seed §2.1.1.3, §6.2.1, Table 3.2): one executive for
/// the robot, any number of operator sessions. It gives every command of a session an id,
/// replies in order, runs long commands through QUEUED, STARTED and COMPLETED, queues
/// pipelined motions, lets STOP pre-empt everything at once, arbitrates control between
/// sessions (CONTROL BEGIN, observers, a local override), authenticates users against a
/// UserDirectory, and stops the robot when the controlling link is lost.
///
/// Lines are read and written with the SDK's codec (rhr/sdk/rcp.hpp), whose
/// sdk::rcp::code lists every reply code; the protocol rhr speaks is docs/rcp.md.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "rhr/core/roles/rcp_limits.hpp"
#include "rhr/core/roles/users.hpp"
#include "rhr/core/roles/world_model.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/rcp.hpp"
#include "rhr/sdk/store.hpp"

namespace rhr::core {

/// Longest command line the server takes, bytes (without the newline); tighter than the
/// protocol's sdk::rcp::kMaxLine because commands are short and the robot is small.
inline constexpr std::size_t kMaxRcpLine = 1024;

struct CommandServerOptions {
  /// Users and profiles; none: an open robot (no credentials needed), where the profile
  /// `observer` observes and every other profile operates.
  std::optional<UserDirectory> users;
  /// The limits on connections and logins, and the runtime parameters (head_speed,
  /// watchdog_s, login_timeout_s) with the bounds SET must keep: the graph's `serves:`.
  RcpServing serving;
  /// The link's liveness rule: while motions run, a controller silent for this long loses
  /// them and control (451). 0: off.
  double liveness_s = 0;
  std::size_t history = 256;  ///< commands remembered per session for QUERY PARAM command.<id>
};

/// The robot role's components the server reaches besides the plant; each may be absent.
/// Every pointer must outlive the server.
struct CommandServerComponents {
  sdk::Locomotion* locomotion = nullptr;      ///< MOVE WALKING / TURNING, GOTO, odometry
  sdk::Manipulation* manipulation = nullptr;  ///< GRAB, DROP, the reproduction of USE
  sdk::Store* store = nullptr;                ///< the graph's store: the skills USE offers
  /// The robot role's components by their name in the graph, for DIRECT <component> <text>.
  std::map<std::string, sdk::Component*> named;
  /// What the robot's perception has seen (QUERY SENSOR [objects], GOTO and GRAB OBJECT);
  /// null when the robot has no perception.
  const WorldModel* world = nullptr;
  /// Turns the skill USE chose into the policy manipulation reproduces; null: USE ends 502.
  const sdk::Learner* learner = nullptr;
  /// The store's interface version: from 1.3 a USE without a skill files a request for
  /// the store's teachers, and REJECT SKILL files one for a better version. 0.0: taken as
  /// the SDK's own.
  sdk::Version store_version;
  /// The robot role's name: who asks for skills and acknowledges them.
  std::string robot = "robot";
};

class CommandServer {
 public:
  using SessionId = std::uint64_t;
  using Send = std::function<void(const std::string&)>;

  /// `plant` must outlive the server; `locomotion` may be null (MOVE WALKING and TURNING
  /// are then refused with 502).
  CommandServer(sdk::Plant& plant, sdk::Locomotion* locomotion, CommandServerOptions options = {});
  /// `plant` and every component must outlive the server.
  CommandServer(sdk::Plant& plant, CommandServerComponents components,
                CommandServerOptions options = {});
  ~CommandServer();
  CommandServer(const CommandServer&) = delete;
  CommandServer& operator=(const CommandServer&) = delete;

  /// A new connection; `send` delivers one line to it. `login_grace_s` is added to
  /// login_timeout_s (the link's one-way delay: a CONNECT from Mars takes minutes).
  /// `source` says where it comes from (its address without the port): connections and
  /// logins of one source share the per-source limits and backoff; "" for none known, to
  /// which no per-source limit applies. Returns 0 when the connection is refused (its
  /// `KO 421 <why>` sent): close it. A full server may close the oldest connection that has
  /// not logged in to make room (it is then finished()).
  SessionId open(Send send, double login_grace_s = 0, std::string source = {});
  /// Handles one line received on a session at time `t_s`.
  void on_line(SessionId session, const std::string& line, double t_s);
  /// The session's link closed without DISCONNECT: its motions go on for at most
  /// watchdog_s, then the robot stops (451); the same user may resume by connecting again.
  void link_lost(SessionId session, double t_s);
  /// Advances running commands, logins and the watchdog; call every control tick.
  void tick(double t_s);
  /// Waits, for at most `limit` of wall time, until every login being checked has been
  /// checked; the next tick() answers them. On a simulated clock a password check then
  /// takes no clock time, as the clock would otherwise run ahead of it by a thousandfold.
  /// True when none is left.
  bool settle_logins(std::chrono::milliseconds limit);
  /// Advances the walker and the arm, at the plant's rate (a walker with position-controlled
  /// legs and an arm's closed-loop inverse kinematics need their commands at 1 kHz, not at
  /// the 100 Hz of tick()). Once called, tick() leaves the walker and the arm to it.
  void tick_control(double t_s);

  /// True once DISCONNECT was handled, or the login timed out: the link may be closed.
  bool finished(SessionId session) const;
  std::uint64_t commands_received(SessionId session) const;
  std::size_t sessions() const { return sessions_.size(); }

  /// Local override (a console beside the robot): stops every motion and takes control
  /// from whichever session holds it; sessions are told `NOTIFY STATE CONTROL local`.
  void take_local_control(double t_s);
  void release_local_control(double t_s);
  /// Who holds control: a user or profile name, "local", or "" for nobody.
  std::string controller() const;

  /// Runtime parameters (head_speed, watchdog_s, login_timeout_s): the value as QUERY PARAM
  /// prints it, or an error (code, reason) as SET answers it.
  std::optional<std::string> param(const std::string& name) const;
  std::optional<std::pair<int, std::string>> set_param(const std::string& name,
                                                       const std::string& value);

 private:
  struct Record {
    std::string state = "QUEUED";  // QUEUED, STARTED, COMPLETED, FAILED <code> <reason>
  };
  struct Account;  // what survives a lost link: ids and command states of a user
  struct Session {
    SessionId id = 0;
    Send send;
    std::uint64_t next_id = 1;
    double opened_s = -1;
    double login_grace_s = 0;
    bool connected = false;
    bool observer = false;
    bool finished = false;
    bool closed = false;  // the server closes it (full, idle, timed out): no more lines
    bool lost = false;
    std::string name;  // user, or profile on an open robot
    std::shared_ptr<Account> account;
    bool authenticating = false;
    std::deque<std::string> held;  // lines received while the login is checked
    std::size_t overflow = 0;      // lines after `held` beyond its bound, refused in turn
    std::string source;            // address without the port; "" unknown
    double last_line_s = -1;       // when the last line came (idle timeout, liveness)
  };
  class Action;  // GOTO, GRAB and DROP OBJECT and RUN BEHAVIOUR: command_server_executive.cpp
  struct Running {
    SessionId session = 0;
    std::uint64_t id = 0;
    std::vector<std::size_t> joints;
    std::vector<double> targets;
    std::vector<double> commanded;
    bool started = false;
    /// Set for a motion of the legs: the request locomotion works on (no head joints).
    std::optional<sdk::LocomotionRequest> legs;
    /// Set for a motion of an arm: the request manipulation works on.
    std::optional<sdk::ManipulationRequest> arm;
    /// Set for a task of the executive, which drives the legs, the arm and the head itself.
    std::shared_ptr<Action> action;
  };
  // A USE OBJECT waiting for the operator's USE STRATEGY FOR <id> <s>.
  struct Choice {
    SessionId session;
    std::uint64_t id;
    std::string object;
    std::vector<sdk::SkillRecord> skills;  // the offered versions (document not loaded)
  };
  class Verifier;
  class LoginGuard;  // failed logins per source and per user, and their backoff
  struct Dispatch;   // std::visit over rcp::Command
  /// The joints MOVE HEAD turns, found in the plant's model: on the chain to the cameras,
  /// the joint whose axis is nearest the vertical pans and the one nearest the lateral
  /// axis tilts; `*_sign` turns LEFT and UP into the joint's positive or negative sense.
  struct HeadJoints {
    std::optional<std::size_t> pan, tilt;
    double pan_sign = 1, tilt_sign = 1;
  };
  static HeadJoints find_head_joints(const sdk::Plant& plant);

  Session* find(SessionId id);
  const Session* find(SessionId id) const;
  void send_to(Session& s, const sdk::rcp::Command& line);
  void notify_others(SessionId except, const std::string& name, const std::string& value);
  void ok(Session& s, std::uint64_t id, sdk::rcp::Progress progress);
  void ko(Session& s, std::uint64_t id, int code, const std::string& reason);
  void ko_owner(SessionId owner, std::uint64_t id, int code, const std::string& reason);
  void handle(Session& s, const std::string& line, double t_s);
  void execute(Session& s, std::uint64_t id, const sdk::rcp::Command& command, double t_s);
  void connect(Session& s, std::uint64_t id, const sdk::rcp::Connect& c, double t_s);
  void disconnect(Session& s, std::uint64_t id, double t_s);
  void control_end(Session& s, std::uint64_t id, double t_s);
  void tick_logins(double t_s);
  // Closes idle sessions and applies the liveness rule.
  void tick_sessions(double t_s);
  // Closes the oldest connection that has not logged in and whose login is not checked, to
  // make room; false when there is none.
  bool evict_oldest_pending();
  // Answers the lines held during a login, then those beyond the bound (KO 421 each).
  void release_held(Session& s, double t_s);
  void tick_motion(double dt);
  void connected(Session& s, std::uint64_t id, const std::string& name, bool observer);
  void control_begin(Session& s, std::uint64_t id);
  bool may_move(Session& s, std::uint64_t id, const std::string& what);
  void release_control(SessionId from, double t_s);
  void cancel_all(int code, const std::string& reason);
  void move(Session& s, std::uint64_t id, const sdk::rcp::Move& move);
  void move_head(Session& s, std::uint64_t id, const sdk::rcp::Move& move);
  void query_param(Session& s, std::uint64_t id, const std::string& name);
  void set(Session& s, std::uint64_t id, const sdk::rcp::Set& set);
  void query_position(Session& s, std::uint64_t id);
  void query_sensor(Session& s, std::uint64_t id, std::vector<std::string> labels);
  std::optional<std::pair<int, std::string>> unserved(sdk::rcp::Verb verb) const;
  void goal(Session& s, std::uint64_t id, const sdk::rcp::Command& command);
  void walk(Session& s, std::uint64_t id, const sdk::LocomotionRequest& request);
  // Queues a motion for the session's command `id` and replies QUEUED.
  void enqueue(Session& s, std::uint64_t id, Running motion);
  // Advances a motion of locomotion or manipulation one tick of `dt` s; true when it has
  // ended (its reply sent).
  bool tick_legs(Running& r, Session* owner, double dt);
  // The walk at the front of the queue, or the walker finishing its step after a stop.
  void tick_walker(double dt);
  // The arm's motion at the front of the queue.
  void tick_arm(double dt);
  void use_object(Session& s, std::uint64_t id, const sdk::rcp::UseObject& use);
  // Skill transfer (command_server_teaching.cpp): requests for the store's teachers, the
  // store's news of new versions (checked, acknowledged, told to every session) and the
  // operator's rejections.
  struct Teaching;
  bool store_has_requests() const;
  // The task to ask a teacher for: the USE command's, else the object's catalogued `task`.
  std::string task_to_request(const sdk::rcp::UseObject& use) const;
  // Files a request; its id, or the reason it could not be filed.
  std::pair<std::int64_t, std::string> file_request(const sdk::SkillRequest& request);
  void reject_skill(Session& s, std::uint64_t id, const sdk::rcp::RejectSkill& reject);
  void tick_store(double t_s);
  void on_new_version(const sdk::StoreEvent& event);
  void tell_connected(const sdk::rcp::Command& line);
  // The executive (command_server_executive.cpp): queues a task of object steps.
  void object_task(Session& s, std::uint64_t id, const sdk::rcp::Command& command);
  void run_behaviour(Session& s, std::uint64_t id, const std::string& name);
  // Advances the task at the front of the queue one tick; true when it has ended (replied).
  bool tick_action(Running& r, Session* owner, double t_s, double dt);
  void use_strategy(Session& s, std::uint64_t id, const sdk::rcp::UseStrategy& u);
  void direct(Session& s, std::uint64_t id, const std::string& text);
  std::string holder_name() const;

  sdk::Plant& plant_;
  // Found at the first MOVE HEAD: reading the model costs a robot's start ~0.5 ms.
  std::optional<HeadJoints> head_;
  sdk::Locomotion* locomotion_;
  sdk::Manipulation* manipulation_;
  const sdk::Learner* learner_;
  sdk::Store* store_;
  std::map<std::string, sdk::Component*> named_;
  const WorldModel* world_;
  CommandServerOptions options_;
  std::map<SessionId, Session> sessions_;
  std::map<std::string, std::shared_ptr<Account>> accounts_;
  SessionId next_session_ = 1;
  SessionId controller_ = 0;  // 0: nobody
  bool local_control_ = false;
  double lost_deadline_s_ = -1;  // the controller's link was lost: stop at this time
  double last_tick_s_ = -1;
  double last_control_s_ = -1;   // tick_control's previous time; -1: never called
  std::deque<Running> queue_;    // motions, executed one after another
  std::vector<Choice> choices_;  // USE OBJECT commands waiting for a strategy
  // What the executive remembers between commands: the place the last GOTO OBJECT went
  // to (a DROP puts the held object on it) and what the hand holds.
  std::string place_;
  std::string held_;
  double held_hang_m_ = 0;            // how far the held object's bottom hangs below the hand
  std::uint64_t walker_updates_ = 0;  // by the executive's tasks
  // Where GOTO OBJECT measured each object from its approach point, odometry frame.
  std::map<std::string, Eigen::Vector3d> anchors_;
  // What the robot took objects from or put them on (centre, radius to keep, odometry
  // frame): walked round by GOTO OBJECT, as the walker's map knows only the craters.
  std::vector<std::pair<Eigen::Vector2d, double>> obstacles_;
  std::unique_ptr<Verifier> verifier_;
  std::unique_ptr<LoginGuard> guard_;
  std::unique_ptr<Teaching> teaching_;
};

}  // namespace rhr::core
