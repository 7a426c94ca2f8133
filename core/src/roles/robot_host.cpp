#include "robot_host.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "rhr/sdk/rcp.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "skill_figure.hpp"

namespace rhr::core {

namespace {

constexpr int kAcceptsPerTick = 32;  // a burst of 1,000 is taken in ~0.3 s
constexpr int kLinesPerTick = 64;    // per session and tick: one session cannot starve
// On a simulated clock, how long a tick waits for password checks before going on.
constexpr std::chrono::milliseconds kLoginSettleLimit{10000};
constexpr double kSnapshotEveryS = 60;  // of clock time, besides each first sighting
constexpr double kSnapshotRateHz = 2;   // how often a snapshot is considered

std::string source_of(const std::string& peer) {
  // "tcp:127.0.0.2:50312" -> "127.0.0.2", "tls:[::1]:443" -> "::1"; a peer without a port
  // ("inproc:rcp#client3") is its own source.
  const auto colon = peer.rfind(':');
  if (colon == std::string::npos || colon + 1 == peer.size() ||
      peer.find_first_not_of("0123456789", colon + 1) != std::string::npos) {
    return peer;
  }
  std::string host = peer.substr(0, colon);
  for (const char* scheme : {"tcp:", "tls:"}) {
    if (host.rfind(scheme, 0) == 0) host.erase(0, 4);
  }
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  return host;
}

}  // namespace

RobotHost::RobotHost(const RoleSpec& spec, HostServices services)
    : RoleHost(spec, std::move(services)) {}

RobotHost::~RobotHost() = default;

void RobotHost::start_perception() {
  if (!slots().perception || !slots().plant) return;
  try {
    perception_ = make_robot_vision(*slots().plant, *slots().perception, slots().locomotion,
                                    services().store, log());
  } catch (const std::exception& e) {
    throw RuntimeError("roles." + name() + ".perception: " + e.what());
  }
  if (!perception_->ready()) return;
  double rate = slots().perception->default_rate_hz();
  for (const auto& c : spec().components) {
    if (c.slot_kind == sdk::Kind::Perception && c.rate_hz > 0) rate = c.rate_hz;
  }
  services().executor->add(
      "roles." + name() + ".perception",
      [this](const sdk::TickContext& tc) { perception_->tick(tc.time_s); },
      std::min(rate, 1.0 / services().graph->step_s));
  if (services().record) {
    services().executor->add(
        "roles." + name() + ".snapshots",
        [this](const sdk::TickContext& tc) { take_snapshot(tc.time_s); },
        std::min(kSnapshotRateHz, 1.0 / services().graph->step_s));
  }
}

void RobotHost::take_snapshot(double t_s) {
  if (snapshots_.size() >= kMaxSnapshots) return;
  bool due = !snapshots_.empty() && t_s - last_snapshot_s_ >= kSnapshotEveryS;
  for (const auto& [id, seen] : perception_->world().objects()) {
    due = due || !snapshot_objects_.count(id);
  }
  if (!due) return;
  sdk::VideoSettings settings;
  settings.quality = 70;
  std::vector<sdk::VideoFrame> frames;
  try {
    frames = perception_->encode_latest(settings, 0);
  } catch (const std::exception& e) {
    log().warn("run report: no snapshot at {:.1f} s: {}", t_s, e.what());
    return;
  }
  for (const auto& f : frames) {
    if (f.camera != "left") continue;
    Snapshot s;
    s.robot = name();
    s.camera = f.camera;
    s.t_s = f.capture_s;
    s.encoding = f.encoding;
    s.data = f.data;
    s.width = f.width;
    s.height = f.height;
    for (const auto& d : f.detections) {
      if (!d.object_id.empty()) s.objects.push_back(d.object_id);
    }
    snapshots_.push_back(std::move(s));
  }
  // What the world model holds is shown now, or will be by the next periodic snapshot.
  for (const auto& [id, seen] : perception_->world().objects()) snapshot_objects_.insert(id);
  last_snapshot_s_ = t_s;
}

void RobotHost::start_video(const std::map<std::string, std::unique_ptr<Link>>& links) {
  if (spec().serves_video.empty()) return;
  if (!perception_ || !perception_->ready()) {
    throw RuntimeError("roles." + name() + ".serves.video: the role's perception has no " +
                       "stereo pair to stream (see the warning above)");
  }
  video_ = std::make_unique<VideoServer>(name(), *links.at(spec().serves_video), *perception_,
                                         services(), log());
  services().executor->add(
      "roles." + name() + ".video", [this](const sdk::TickContext& tc) { video_->tick(tc.time_s); },
      std::min(kHostRateHz, 1.0 / services().graph->step_s));
}

void RobotHost::start(const std::map<std::string, std::unique_ptr<Link>>& links) {
  if (services().record && slots().plant) {
    body_.emplace();
    sdk::Plant* plant = slots().plant;
    body_->sample(plant->ground_truth());
    services().executor->add(
        "roles." + name() + ".report",
        [this, plant](const sdk::TickContext&) { body_->sample(plant->ground_truth()); },
        std::min(BodyTracker::kRateHz, 1.0 / services().graph->step_s));
  }
  start_perception();
  start_video(links);
  if (spec().serves_rcp.empty()) return;
  const Graph& graph = *services().graph;
  Link& link = *links.at(spec().serves_rcp);
  try {
    listener_ = link.api->listen(link.spec->address);
  } catch (const std::exception& e) {
    throw RuntimeError("roles." + name() + ": cannot serve RCP on link '" + link.spec->name +
                       "' at '" + link.spec->address + "': " + e.what());
  }
  log().info("serving RCP on link '{}' at {}", link.spec->name, listener_->address());
  CommandServerOptions so;
  so.serving = spec().rcp;
  so.liveness_s = link.spec->liveness_s;
  if (!spec().users_file.empty()) {
    const auto file = std::filesystem::path(spec().users_file).is_absolute()
                          ? std::filesystem::path(spec().users_file)
                          : graph.base_dir / spec().users_file;
    try {
      so.users = UserDirectory::load(file);
    } catch (const std::exception& e) {
      throw RuntimeError("roles." + name() + ".serves.users: " + e.what());
    }
    log().info("{} users from {}", so.users->users.size(), file.string());
  }
  CommandServerComponents parts;
  parts.locomotion = slots().locomotion;
  parts.manipulation = slots().manipulation;
  parts.learner = slots().learner;
  parts.store = services().store;
  parts.store_version = services().store_version;
  parts.robot = name();
  parts.named = components();
  parts.world = world_model();
  server_ = std::make_unique<CommandServer>(*slots().plant, std::move(parts), std::move(so));
  link_version_ = link.version;
  const LinkSpec* ls = link.spec;
  services().executor->add(
      "roles." + name() + ".command_server",
      [this, ls](const sdk::TickContext& tc) { serve(*ls, tc.time_s); },
      std::min(kHostRateHz, 1.0 / graph.step_s));
  // Legs on position servos and an arm's inverse kinematics want their commands every step.
  if (slots().locomotion || slots().manipulation) {
    services().executor->add(
        "roles." + name() + ".control",
        [this](const sdk::TickContext& tc) { server_->tick_control(tc.time_s); },
        1.0 / graph.step_s);
  }
}

std::string RobotHost::served_address() const { return listener_ ? listener_->address() : ""; }

void RobotHost::serve(const LinkSpec& ls, double t_s) {
  const HostServices& hs = services();
  for (int n = 0; n < kAcceptsPerTick; ++n) {
    std::unique_ptr<sdk::Channel> ch = listener_->accept(kNoWait);
    if (!ch) break;
    const std::string source = source_of(ch->peer());
    Session s;
    const DelaySpec d = hs.delay_of(ls.name);
    const Clock* clock = hs.clock;
    s.channel = std::make_unique<DelayedChannel>(
        std::move(ch), d, [clock] { return clock->now(); },
        hs.graph->seed ^ 0x5eed ^ sessions_.size(), link_version_);
    log().debug("operator connected from {}", s.channel->peer());
    if (hs.messages) {
      std::string peer;  // the operator role of this graph that connects here, if one
      for (const RoleSpec& r : hs.graph->roles) {
        if (r.connects_rcp != ls.name) continue;
        peer = peer.empty() ? r.name : "operator";
      }
      s.channel->observe([log = hs.messages, link = ls.name, from = name(),
                          to = peer.empty() ? std::string("operator") : peer](
                             const std::string& line, double sent_s, double arrived_s) {
        log->add(link, from, to, line, sent_s, arrived_s);
      });
    }
    s.outbox = std::make_shared<std::vector<std::string>>();
    // A CONNECT needs the link's delay to arrive on top of the login timeout.
    s.id = server_->open(
        [outbox = s.outbox, this](const std::string& line) {
          log().debug("> {}", line);
          outbox->push_back(line);
        },
        d.one_way_s + d.jitter_s, source);
    if (s.id == 0) {
      // Refused (its KO without an id is in the outbox): sent, closed, kept until delivered.
      log().debug("connection from {} refused: {}", source,
                  s.outbox->empty() ? std::string("?") : s.outbox->back());
      s.channel->send_batch(*s.outbox);
      s.outbox->clear();
      s.channel->close();
    }
    sessions_.push_back(std::move(s));
  }
  for (std::size_t i = 0; i < sessions_.size(); ++i) {
    if (take_lines(i, t_s, kLinesPerTick)) input_waiting_ = true;
  }
  if (hs.clock->mode() == Clock::Mode::Simulated && !server_->settle_logins(kLoginSettleLimit)) {
    log().warn("a password check took over {} s of wall time; the clock goes on",
               kLoginSettleLimit.count() / 1000.0);
  }
  server_->tick(t_s);
  flush();
  for (auto& s : sessions_) {
    if (s.id != 0 && server_->finished(s.id)) {
      server_->link_lost(s.id, t_s);  // forgets the finished session
      s.channel->close();             // what was sent still arrives
      s.id = 0;
    }
    s.channel->pump();
  }
  // Closed channels go once nothing of theirs is in flight.
  sessions_.erase(
      std::remove_if(sessions_.begin(), sessions_.end(),
                     [](const Session& s) { return s.id == 0 && s.channel->in_flight() == 0; }),
      sessions_.end());
}

bool RobotHost::take_lines(std::size_t index, double t_s, int max) {
  Session& s = sessions_[index];
  if (s.id == 0) return false;
  bool more = true;
  for (int n = 0; n < max; ++n) {
    sdk::Received r = s.channel->receive(kNoWait);
    if (r.status == sdk::Received::Closed) {
      if (!server_->finished(s.id)) log().info("link of session {} lost", s.id);
      server_->link_lost(s.id, t_s);
      s.id = 0;
      more = false;
      break;
    }
    if (r.status != sdk::Received::Message) {
      more = false;
      break;
    }
    log().debug("< {}", r.message);
    server_->on_line(s.id, r.message, t_s);
  }
  // The replies to everything taken leave together, before the next session's lines.
  flush();
  return more;
}

void RobotHost::flush() {
  for (auto& s : sessions_) {
    if (!s.outbox || s.outbox->empty()) continue;
    const sdk::BatchSent r = s.channel->send_batch(*s.outbox);
    if (r.status == sdk::SendStatus::Full) {
      log().warn("{} replies dropped: link full", s.outbox->size() - r.sent);
    }
    s.outbox->clear();
  }
}

void RobotHost::wait_handles(std::vector<WaitHandle>& out) const {
  if (!server_) return;
  for (std::size_t i = 0; i < sessions_.size(); ++i) {
    if (sessions_[i].id == 0) continue;
    const int fd = sessions_[i].channel->wait_handle();
    if (fd < 0) continue;  // a transport without a handle is served at the ticks
    out.push_back({fd, i});
  }
}

bool RobotHost::take_input_waiting() { return std::exchange(input_waiting_, false); }

void RobotHost::pump() {
  for (auto& s : sessions_) s.channel->pump();
  if (video_) video_->pump();
}

void RobotHost::set_delay(const std::string& link, const DelaySpec& delay) {
  if (video_ && video_->link_name() == link) video_->set_delay(delay);
  if (spec().serves_rcp != link) return;
  for (auto& s : sessions_) s.channel->set_delay(delay);
}

void RobotHost::close() noexcept {
  // The store stops after the hosts close: its skills are drawn while it is open.
  if (services().record) closed_figures_ = skill_figures();
  try {
    for (auto& s : sessions_) s.channel->close();
    sessions_.clear();
    if (listener_) listener_->close();
    if (video_) video_->close();
  } catch (const std::exception& e) {
    log().warn("closing links: {}", e.what());
  }
}

void RobotHost::report(RunReport& out) const {
  if (body_) out.robots[name()] = body_->record();
  out.snapshots.insert(out.snapshots.end(), snapshots_.begin(), snapshots_.end());
  out.figures = closed_figures_ ? *closed_figures_ : skill_figures();
}

std::vector<ReportFigure> RobotHost::skill_figures() const {
  // The newest version of each skill in the store, as this robot's learner would run it.
  std::vector<ReportFigure> out;
  sdk::Store* store = services().store;
  sdk::Learner* learner = slots().learner;
  if (!store || !learner) return out;
  try {
    for (const auto& object : store->find_objects({})) {
      std::map<std::string, sdk::SkillRecord> newest;
      for (auto& r : store->list_skills(object.id)) {
        auto& n = newest[r.task];
        if (r.version > n.version) n = std::move(r);
      }
      for (const auto& [task, listed] : newest) {
        const auto record = store->download_skill(object.id, task, listed.version);
        if (!record) continue;
        const std::string label =
            task + " v" + std::to_string(record->version) + " of " + object.id;
        try {
          const sdk::SkillModel model = sdk::from_document(record->document, label);
          const auto policy = learner->policy(model);
          ReportFigure fig;
          fig.title = "Skill " + label;
          fig.caption = model.method + ", " + std::to_string(model.components()) +
                        " Gaussians over " + std::to_string(model.dimension()) + " states in the " +
                        (model.frame.empty() ? "skill's" : model.frame) +
                        " frame: one-sigma ellipses of the position part (blue), the paths " +
                        "the policy takes (purple) and the attractor (red)";
          fig.svg = skill_svg(model, *policy);
          if (!fig.svg.empty()) out.push_back(std::move(fig));
        } catch (const std::exception& e) {
          log().warn("run report: no figure of skill {}: {}", label, e.what());
        }
      }
    }
  } catch (const std::exception& e) {
    log().warn("run report: the store's skills are not drawn: {}", e.what());
  }
  return out;
}

}  // namespace rhr::core
