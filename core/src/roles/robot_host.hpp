#pragma once
// Private to core: the host of a robot role. It owns the role's plant, perception,
// locomotion, manipulation and learner slots, serves RCP on its link with a command server,
// and holds one delayed channel per operator session.

#include <cstddef>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "body_tracker.hpp"
#include "rhr/core/roles/command_server.hpp"
#include "rhr/core/runtime/delayed_link.hpp"
#include "robot_vision.hpp"
#include "role_host.hpp"
#include "video_server.hpp"

namespace rhr::core {

class RobotHost final : public RoleHost {
 public:
  RobotHost(const RoleSpec& spec, HostServices services);
  ~RobotHost() override;

  void start(const std::map<std::string, std::unique_ptr<Link>>& links) override;
  void close() noexcept override;
  void pump() override;
  void set_delay(const std::string& link, const DelaySpec& delay) override;
  void report(RunReport& out) const override;

  /// The command server, once start() served the role's link; or null.
  CommandServer* command_server() const { return server_.get(); }
  /// The address RCP is served on (with any port the system chose), or "".
  std::string served_address() const;

  /// A session's descriptor to wait on between ticks (wall clock).
  struct WaitHandle {
    int fd;
    std::size_t session;
  };
  /// The descriptors of the live sessions whose transport has one.
  void wait_handles(std::vector<WaitHandle>& out) const;
  /// Hands the lines waiting on session `index` to the command server (at most `max`) and
  /// sends its replies; true when it stopped at `max` (more may be waiting).
  bool take_lines(std::size_t index, double t_s, int max);
  /// True once, after a tick that left lines in a session's channel.
  bool take_input_waiting();
  /// What the role's perception has seen, or null without a perception component.
  const WorldModel* world_model() const { return perception_ ? &perception_->world() : nullptr; }

 private:
  struct Session {
    std::unique_ptr<DelayedChannel> channel;
    CommandServer::SessionId id = 0;
    // Replies the command server sent since the last flush; they go out in one batch.
    std::shared_ptr<std::vector<std::string>> outbox;
  };
  void serve(const LinkSpec& link, double t_s);
  // Runs the perception component, if the role has one, on the plant's head cameras.
  void start_perception();
  // Sends every session's replies held since the last flush, each session's in one batch.
  void flush();

  // For the run report: the head camera's image when an object is first seen, and every
  // kSnapshotEveryS of clock time.
  void take_snapshot(double t_s);
  // The newest version of each skill in the store, drawn as this robot's learner runs it.
  std::vector<ReportFigure> skill_figures() const;

  // Serves the role's head cameras on its video link, when the graph names one.
  void start_video(const std::map<std::string, std::unique_ptr<Link>>& links);

  std::unique_ptr<RobotVision> perception_;
  std::unique_ptr<VideoServer> video_;
  std::optional<BodyTracker> body_;  // with a plant, when the run is recorded
  std::unique_ptr<sdk::Listener> listener_;
  std::unique_ptr<CommandServer> server_;
  sdk::Version link_version_;
  std::vector<Session> sessions_;
  bool input_waiting_ = false;
  std::vector<Snapshot> snapshots_;
  std::set<std::string> snapshot_objects_;  // the objects some snapshot shows already
  double last_snapshot_s_ = 0;
  std::optional<std::vector<ReportFigure>> closed_figures_;  // drawn when the host closed
};

}  // namespace rhr::core
