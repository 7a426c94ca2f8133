#include "rhr/core/runtime/runtime.hpp"

#include <poll.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <thread>

#include "rhr/core/roles/command_server.hpp"
#include "rhr/core/runtime/delayed_link.hpp"
#include "rhr/sdk/console.hpp"
#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/transport.hpp"

namespace rhr::core {

namespace {

std::shared_ptr<spdlog::logger> named_logger(const std::string& name) {
  if (auto existing = spdlog::get(name)) return existing;
  auto base = spdlog::default_logger();
  auto logger = std::make_shared<spdlog::logger>(name, base->sinks().begin(), base->sinks().end());
  logger->set_level(base->level());
  spdlog::register_logger(logger);
  return logger;
}

constexpr double kHostRateHz = 100;
constexpr std::size_t kMaxSessions = 256;  // connections a robot serves at once
constexpr int kAcceptsPerTick = 32;        // a burst of 1,000 is taken in ~0.3 s
constexpr int kLinesPerTick = 64;          // per session and tick: one session cannot starve
constexpr int kLinesPerWake = 1024;        // per session between ticks (pipelined commands)
constexpr std::chrono::milliseconds kNoWait{0};

}  // namespace

struct Runtime::Link {
  const LinkSpec* spec = nullptr;
  ComponentHandle transport;
  sdk::Transport* api = nullptr;
  sdk::Version version;  // the transport's interface version: 1.1 batches and waits
};

struct Runtime::Host {
  const RoleSpec* spec = nullptr;
  std::shared_ptr<spdlog::logger> log;
  std::map<std::string, sdk::Component*> components;

  // robot
  sdk::Plant* plant = nullptr;
  sdk::Locomotion* locomotion = nullptr;
  std::unique_ptr<sdk::Listener> listener;
  std::unique_ptr<CommandServer> server;
  struct Session {
    std::unique_ptr<DelayedChannel> channel;
    CommandServer::SessionId id = 0;
    // Replies the command server sent since the last flush; they go out in one batch.
    std::shared_ptr<std::vector<std::string>> outbox;
  };
  sdk::Version link_version;
  std::vector<Session> sessions;

  // operator
  sdk::Console* console = nullptr;
  std::unique_ptr<DelayedChannel> channel;
  bool peer_closed = false;
};

Runtime::Runtime(const Graph& graph, const PluginLoader& loader, RunOptions options)
    : graph_(graph), options_(std::move(options)) {
  clock_ = std::make_unique<Clock>(
      graph.clock_mode == ClockMode::Wall ? Clock::Mode::Wall : Clock::Mode::Simulated,
      graph.step_s);
  executor_ = std::make_unique<Executor>(*clock_);

  std::vector<const RoleSpec*> roles;
  if (!options_.role.empty()) {
    const RoleSpec* r = graph.role(options_.role);
    if (!r) {
      std::string names;
      for (const auto& x : graph.roles) names += (names.empty() ? "" : ", ") + x.name;
      throw RuntimeError("no role named '" + options_.role + "' in " + graph.file.string() +
                         " (roles: " + names + ")");
    }
    roles.push_back(r);
  } else {
    for (const auto& r : graph.roles) roles.push_back(&r);
  }

  auto create = [&](const ComponentSpec& spec, const std::string& label) {
    try {
      ComponentHandle h = loader.create(spec.plugin, spec.kind);
      components_.emplace_back(label, std::move(h));
      return components_.back().second.get();
    } catch (const LoadError& e) {
      throw RuntimeError(label + ": " + e.what());
    }
  };

  for (const RoleSpec* r : roles) {
    for (const std::string* link_name : {&r->serves_rcp, &r->connects_rcp}) {
      if (link_name->empty() || links_.count(*link_name)) continue;
      const LinkSpec* ls = graph.link(*link_name);
      auto link = std::make_unique<Link>();
      link->spec = ls;
      const std::string label = "links." + ls->name;
      ComponentHandle h;
      try {
        h = loader.create(ls->transport.plugin, sdk::Kind::Transport);
      } catch (const LoadError& e) {
        throw RuntimeError(label + ": " + e.what());
      }
      link->api = h.as<sdk::Transport>();
      link->version = h.info().interface_version;
      link->transport = std::move(h);
      links_[ls->name] = std::move(link);
    }
  }
  if (graph.store) create(*graph.store, "store");

  for (const RoleSpec* r : roles) {
    auto host = std::make_unique<Host>();
    host->spec = r;
    host->log = named_logger("rhr." + r->name);
    for (const auto& c : r->components) {
      sdk::Component* comp = create(c, r->name + "." + c.name);
      host->components[c.name] = comp;
      if (!host->plant) host->plant = dynamic_cast<sdk::Plant*>(comp);
      if (!host->locomotion) host->locomotion = dynamic_cast<sdk::Locomotion*>(comp);
      if (!host->console) host->console = dynamic_cast<sdk::Console*>(comp);
    }
    hosts_.push_back(std::move(host));
  }
}

Runtime::~Runtime() {
  stop();
  // Sessions hold channels and reference components; channels belong to transports.
  executor_.reset();
  hosts_.clear();
  components_.clear();
  links_.clear();
}

sdk::Component* Runtime::component(const std::string& role, const std::string& name) const {
  for (const auto& h : hosts_) {
    if (h->spec->name != role) continue;
    auto it = h->components.find(name);
    return it == h->components.end() ? nullptr : it->second;
  }
  return nullptr;
}

void Runtime::start() {
  // Configure everything first, so that no component starts before all are configured.
  auto configure = [&](sdk::Component& c, const ComponentSpec& spec, const std::string& role,
                       const std::string& label,
                       std::function<sdk::Component*(const std::string&)> peers) {
    sdk::ComponentContext ctx;
    ctx.role = role;
    ctx.name = spec.name;
    ctx.logger = named_logger("rhr." + label);
    ctx.base_dir = graph_.base_dir;
    ctx.seed = graph_.seed;
    ctx.find_peer = std::move(peers);
    try {
      c.configure(ctx, spec.params);
    } catch (const std::exception& e) {
      throw RuntimeError(label + " (plugin '" + spec.plugin + "'): configure failed: " + e.what());
    }
  };
  if (graph_.store) {
    for (auto& [label, h] : components_) {
      if (label == "store") configure(*h.get(), *graph_.store, "", "store", nullptr);
    }
  }
  for (auto& [name, link] : links_) {
    configure(*link->transport.get(), link->spec->transport, "", "links." + name, nullptr);
  }
  for (auto& host : hosts_) {
    Host* hp = host.get();
    for (const auto& c : hp->spec->components) {
      configure(*hp->components.at(c.name), c, hp->spec->name, hp->spec->name + "." + c.name,
                [hp](const std::string& n) -> sdk::Component* {
                  auto it = hp->components.find(n);
                  return it == hp->components.end() ? nullptr : it->second;
                });
    }
  }

  auto start_one = [&](sdk::Component& c, const std::string& label) {
    try {
      c.start();
    } catch (const std::exception& e) {
      throw RuntimeError(label + ": start failed: " + e.what());
    }
    started_.push_back(&c);
  };
  for (auto& [label, h] : components_) {
    if (label == "store") start_one(*h.get(), label);
  }
  for (auto& [name, link] : links_) start_one(*link->transport.get(), "links." + name);

  // Robots, then teachers, then operators: a served link exists before anyone connects.
  std::vector<Host*> order;
  for (RoleKind k : {RoleKind::Robot, RoleKind::Teacher, RoleKind::Operator}) {
    for (auto& h : hosts_) {
      if (h->spec->kind == k) order.push_back(h.get());
    }
  }
  // The delay stages release messages on every clock step, before any role ticks, not only
  // when the roles at either end tick, so arrival times are exact to the step.
  executor_->add(
      "links.delay", [this](const sdk::TickContext&) { pump_links(); }, 1.0 / graph_.step_s);
  for (Host* h : order) {
    for (const auto& c : h->spec->components) {
      sdk::Component* comp = h->components.at(c.name);
      start_one(*comp, h->spec->name + "." + c.name);
      double rate = c.rate_hz > 0 ? c.rate_hz : comp->default_rate_hz();
      rate = std::min(rate, 1.0 / graph_.step_s);
      executor_->add(h->spec->name + "." + c.name, *comp, rate);
    }
    const std::string role = h->spec->name;
    if (h->spec->kind == RoleKind::Robot && !h->spec->serves_rcp.empty()) {
      Link& link = *links_.at(h->spec->serves_rcp);
      try {
        h->listener = link.api->listen(link.spec->address);
      } catch (const std::exception& e) {
        throw RuntimeError("roles." + role + ": cannot serve RCP on link '" + link.spec->name +
                           "' at '" + link.spec->address + "': " + e.what());
      }
      h->log->info("serving RCP on link '{}' at {}", link.spec->name, h->listener->address());
      CommandServerOptions so;
      if (!h->spec->users_file.empty()) {
        const auto file = std::filesystem::path(h->spec->users_file).is_absolute()
                              ? std::filesystem::path(h->spec->users_file)
                              : graph_.base_dir / h->spec->users_file;
        try {
          so.users = UserDirectory::load(file);
        } catch (const std::exception& e) {
          throw RuntimeError("roles." + role + ".serves.users: " + e.what());
        }
        h->log->info("{} users from {}", so.users->users.size(), file.string());
      }
      CommandServerComponents parts;
      parts.locomotion = h->locomotion;
      parts.named = h->components;
      for (const auto& named : h->components) {
        if (!parts.manipulation)
          parts.manipulation = dynamic_cast<sdk::Manipulation*>(named.second);
      }
      for (auto& [label, handle] : components_) {
        if (label == "store") parts.store = dynamic_cast<sdk::Store*>(handle.get());
      }
      h->server = std::make_unique<CommandServer>(*h->plant, std::move(parts), std::move(so));
      h->link_version = link.version;
      const LinkSpec* ls = link.spec;
      executor_->add(
          "roles." + role + ".command_server",
          [this, h, ls](const sdk::TickContext& tc) { serve(*h, *ls, tc.time_s); },
          std::min(kHostRateHz, 1.0 / graph_.step_s));
    }
    if (h->spec->kind == RoleKind::Operator && !h->spec->connects_rcp.empty()) {
      Link& link = *links_.at(h->spec->connects_rcp);
      std::unique_ptr<sdk::Channel> channel;
      try {
        channel = link.api->connect(link.spec->address, std::chrono::milliseconds(2000));
      } catch (const std::exception& e) {
        throw RuntimeError("roles." + role + ": cannot connect to link '" + link.spec->name +
                           "' at '" + link.spec->address + "': " + e.what() +
                           (options_.role.empty()
                                ? ""
                                : " (with --role, the serving robot must run in another "
                                  "process and the link must use a socket transport)"));
      }
      // Every link has a delay stage (zero by default) so it can be changed while running.
      h->channel = std::make_unique<DelayedChannel>(
          std::move(channel), delay_of(link.spec->name), [this] { return clock_->now(); },
          graph_.seed ^ 0x0e47, link.version);
      h->log->info("connected to link '{}'", link.spec->name);
      if (h->console) {
        const double rate = std::min(h->console->default_rate_hz(), 1.0 / graph_.step_s);
        executor_->add(
            "roles." + role + ".session",
            [h](const sdk::TickContext& tc) {
              for (int n = 0; n < 256; ++n) {
                sdk::Received r = h->channel->receive(kNoWait);
                if (r.status == sdk::Received::Closed) {
                  if (!h->peer_closed) h->log->info("robot closed the link");
                  h->peer_closed = true;
                }
                if (r.status != sdk::Received::Message) break;
                h->console->receive(r.message, tc.time_s);
              }
              for (const auto& line : h->console->outgoing(tc.time_s)) {
                if (h->channel->send(line) != sdk::SendStatus::Sent) {
                  h->log->warn("could not send '{}': link closed or full", line);
                }
              }
              h->channel->pump();
            },
            rate > 0 ? rate : kHostRateHz);
      }
    }
  }
}

DelaySpec Runtime::delay_of(const std::string& link) const {
  auto it = delays_.find(link);
  if (it != delays_.end()) return it->second;
  const LinkSpec* ls = graph_.link(link);
  return ls ? ls->delay : DelaySpec{};
}

void Runtime::set_link_delay(const std::string& link, const DelaySpec& delay) {
  if (!graph_.link(link)) throw RuntimeError("no link named '" + link + "'");
  auto valid = [](double v) { return std::isfinite(v) && v >= 0; };
  if (!valid(delay.one_way_s) || !valid(delay.jitter_s) || !valid(delay.bandwidth_bps)) {
    throw RuntimeError("links." + link + ".delay: figures must be finite and >= 0");
  }
  if (!valid(delay.queue_bytes) || delay.queue_bytes < 1) {
    throw RuntimeError("links." + link + ".delay.queue_bytes: must be finite and >= 1");
  }
  delays_[link] = delay;
  // Both ends this process holds; messages already in flight keep their release time.
  for (auto& h : hosts_) {
    if (h->spec->connects_rcp == link && h->channel) h->channel->set_delay(delay);
    if (h->spec->serves_rcp == link) {
      for (auto& s : h->sessions) s.channel->set_delay(delay);
    }
  }
}

CommandServer* Runtime::command_server(const std::string& role) const {
  for (const auto& h : hosts_) {
    if (h->spec->name == role) return h->server.get();
  }
  return nullptr;
}

void Runtime::serve(Host& h, const LinkSpec& ls, double t_s) {
  for (int n = 0; n < kAcceptsPerTick; ++n) {
    std::unique_ptr<sdk::Channel> ch = h.listener->accept(kNoWait);
    if (!ch) break;
    if (h.sessions.size() >= kMaxSessions) {
      // The codec's KO without an id: no command was refused, the connection was.
      ch->send(sdk::rcp::format(
          sdk::rcp::Ko{std::nullopt, sdk::rcp::code::kServiceUnavailable, "the server is full"}));
      ch->close();
      continue;
    }
    Host::Session s;
    s.channel = std::make_unique<DelayedChannel>(
        std::move(ch), delay_of(ls.name), [this] { return clock_->now(); },
        graph_.seed ^ 0x5eed ^ h.sessions.size(), h.link_version);
    h.log->debug("operator connected from {}", s.channel->peer());
    s.outbox = std::make_shared<std::vector<std::string>>();
    Host* hp = &h;
    // A CONNECT needs the link's delay to arrive on top of the login timeout.
    const DelaySpec d = delay_of(ls.name);
    s.id = h.server->open(
        [outbox = s.outbox, hp](const std::string& line) {
          hp->log->debug("> {}", line);
          outbox->push_back(line);
        },
        d.one_way_s + d.jitter_s);
    h.sessions.push_back(std::move(s));
  }
  for (std::size_t i = 0; i < h.sessions.size(); ++i) {
    if (take_lines(h, i, t_s, kLinesPerTick)) input_waiting_ = true;
  }
  h.server->tick(t_s);
  flush(h);
  for (auto& s : h.sessions) {
    if (s.id != 0 && h.server->finished(s.id)) {
      h.server->link_lost(s.id, t_s);  // forgets the finished session
      s.channel->close();              // what was sent still arrives
      s.id = 0;
    }
    s.channel->pump();
  }
  // Closed channels go once nothing of theirs is in flight.
  h.sessions.erase(std::remove_if(h.sessions.begin(), h.sessions.end(),
                                  [](const Host::Session& s) {
                                    return s.id == 0 && s.channel->in_flight() == 0;
                                  }),
                   h.sessions.end());
}

bool Runtime::take_lines(Host& h, std::size_t index, double t_s, int max) {
  Host::Session& s = h.sessions[index];
  if (s.id == 0) return false;
  bool more = true;
  for (int n = 0; n < max; ++n) {
    sdk::Received r = s.channel->receive(kNoWait);
    if (r.status == sdk::Received::Closed) {
      if (!h.server->finished(s.id)) h.log->info("link of session {} lost", s.id);
      h.server->link_lost(s.id, t_s);
      s.id = 0;
      more = false;
      break;
    }
    if (r.status != sdk::Received::Message) {
      more = false;
      break;
    }
    h.log->debug("< {}", r.message);
    h.server->on_line(s.id, r.message, t_s);
  }
  // The replies to everything taken leave together, before the next session's lines.
  flush(h);
  return more;
}

void Runtime::flush(Host& h) {
  for (auto& s : h.sessions) {
    if (!s.outbox || s.outbox->empty()) continue;
    const sdk::BatchSent r = s.channel->send_batch(*s.outbox);
    if (r.status == sdk::SendStatus::Full) {
      h.log->warn("{} replies dropped: link full", s.outbox->size() - r.sent);
    }
    s.outbox->clear();
  }
}

void Runtime::wait_for_input(std::chrono::steady_clock::time_point until) {
  using Steady = std::chrono::steady_clock;
  std::vector<pollfd> fds;
  std::vector<std::pair<Host*, std::size_t>> owners;
  // A session stopped at its limit: serve it again without waiting.
  bool busy = input_waiting_;
  input_waiting_ = false;
  for (;;) {
    const auto now = Steady::now();
    if (now >= until) return;
    fds.clear();
    owners.clear();
    for (auto& h : hosts_) {
      if (!h->server) continue;
      for (std::size_t i = 0; i < h->sessions.size(); ++i) {
        if (h->sessions[i].id == 0) continue;
        const int fd = h->sessions[i].channel->wait_handle();
        if (fd < 0) continue;  // a transport without a handle is served at the ticks
        fds.push_back(pollfd{fd, POLLIN, 0});
        owners.emplace_back(h.get(), i);
      }
    }
    if (fds.empty()) {
      std::this_thread::sleep_until(until);
      return;
    }
    const auto left = busy ? Steady::duration::zero() : until - now;
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
    const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
    const int n = ::ppoll(fds.data(), fds.size(), &ts, nullptr);
    if (n < 0) {
      if (errno == EINTR) continue;
      std::this_thread::sleep_until(until);
      return;
    }
    if (n == 0 && !busy) continue;
    // Lines already read into a channel do not signal its descriptor: after a session
    // stopped at the limit, every session is asked again.
    const bool all = busy;
    busy = false;
    const double t_s = clock_->now();
    for (std::size_t k = 0; k < fds.size(); ++k) {
      if (fds[k].revents == 0 && !all) continue;
      if (take_lines(*owners[k].first, owners[k].second, t_s, kLinesPerWake)) busy = true;
    }
  }
}

std::string Runtime::served_address(const std::string& role) const {
  for (const auto& h : hosts_) {
    if (h->spec->name == role && h->listener) return h->listener->address();
  }
  return "";
}

void Runtime::pump_links() {
  for (auto& h : hosts_) {
    if (h->channel) h->channel->pump();
    for (auto& s : h->sessions) s.channel->pump();
  }
}

Executor::Summary Runtime::run() { return run_until(options_.until_s); }

Executor::Summary Runtime::run_until(double until_s) {
  Executor::Options opt;
  opt.until_s = std::min(until_s, options_.until_s);
  opt.stop = options_.stop;
  if (std::any_of(hosts_.begin(), hosts_.end(),
                  [](const auto& h) { return h->server != nullptr; })) {
    opt.wait_until = [this](std::chrono::steady_clock::time_point until) { wait_for_input(until); };
  }
  std::vector<const Host*> operators;
  for (const auto& h : hosts_) {
    if (h->console) operators.push_back(h.get());
  }
  if (!operators.empty() && !std::isfinite(options_.until_s)) {
    opt.done = [operators] {
      return std::all_of(operators.begin(), operators.end(),
                         [](const Host* h) { return h->console->finished(); });
    };
  }
  return executor_->run(opt);
}

void Runtime::stop() noexcept {
  if (stopped_) return;
  stopped_ = true;
  for (auto& h : hosts_) {
    try {
      if (h->channel) h->channel->close();
      for (auto& s : h->sessions) s.channel->close();
      h->sessions.clear();
      if (h->listener) h->listener->close();
    } catch (const std::exception& e) {
      h->log->warn("closing links: {}", e.what());
    }
  }
  for (auto it = started_.rbegin(); it != started_.rend(); ++it) (*it)->stop();
  started_.clear();
}

}  // namespace rhr::core
