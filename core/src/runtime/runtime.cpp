#include "rhr/core/runtime/runtime.hpp"

#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <map>
#include <thread>
#include <vector>

#include "../roles/robot_host.hpp"
#include "../roles/role_host.hpp"
#include "rhr/core/roles/command_server.hpp"

namespace rhr::core {

namespace {

constexpr int kLinesPerWake = 1024;  // per session between ticks (pipelined commands)

}  // namespace

class Runtime::Impl {
 public:
  Impl(const Graph& graph, const PluginLoader& loader, RunOptions options);
  ~Impl();

  void start();
  RunReport report() const;
  Executor::Summary run_until(double until_s);
  void stop() noexcept;

  RoleHost* host(const std::string& role) const;
  RobotHost* robot(const std::string& role) const { return dynamic_cast<RobotHost*>(host(role)); }
  void set_link_delay(const std::string& link, const DelaySpec& delay);

  const Graph& graph_;
  RunOptions options_;
  std::unique_ptr<Clock> clock_;
  std::unique_ptr<Executor> executor_;

 private:
  DelaySpec delay_of(const std::string& link) const;
  sdk::Component* create(const PluginLoader& loader, const ComponentSpec& spec,
                         const std::string& label);
  void configure(sdk::Component& c, const ComponentSpec& spec, const std::string& role,
                 const std::string& label,
                 std::function<sdk::Component*(const std::string&)> peers);
  void start_one(sdk::Component& c, const std::string& label);
  // Wall clock, between ticks: waits on the robots' sessions and serves lines as they come.
  void wait_for_input(std::chrono::steady_clock::time_point until);

  MessageLog messages_;  // before the hosts: their channels' observers write to it
  std::map<std::string, std::unique_ptr<Link>> links_;
  ComponentHandle store_;
  std::vector<std::pair<std::string, ComponentHandle>> components_;  // label, handle
  std::vector<std::unique_ptr<RoleHost>> hosts_;
  std::vector<RobotHost*> robots_;
  std::vector<sdk::Component*> started_;
  std::map<std::string, DelaySpec> delays_;  // changed while running
  bool stopped_ = false;
  double wall_time_s_ = 0;               // over every run_until
  std::vector<KeepOutCircle> keep_out_;  // report.map, read before the run
};

Runtime::Impl::Impl(const Graph& graph, const PluginLoader& loader, RunOptions options)
    : graph_(graph), options_(std::move(options)) {
  clock_ = std::make_unique<Clock>(
      graph.clock_mode == ClockMode::Wall ? Clock::Mode::Wall : Clock::Mode::Simulated,
      graph.step_s);
  executor_ = std::make_unique<Executor>(*clock_);
  if (options_.record && !graph.report.map.empty()) {
    try {
      keep_out_ = read_keepout_map(graph.report.map);
    } catch (const std::exception& e) {
      throw RuntimeError(std::string("report.map: ") + e.what());
    }
  }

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

  for (const RoleSpec* r : roles) {
    for (const std::string* link_name :
         {&r->serves_rcp, &r->connects_rcp, &r->serves_video, &r->connects_video}) {
      if (link_name->empty() || links_.count(*link_name)) continue;
      const LinkSpec* ls = graph.link(*link_name);
      auto link = std::make_unique<Link>();
      link->spec = ls;
      try {
        link->transport = loader.create(ls->transport.plugin, sdk::Kind::Transport);
      } catch (const LoadError& e) {
        throw RuntimeError("links." + ls->name + ": " + e.what());
      }
      link->api = link->transport.as<sdk::Transport>();
      link->version = link->transport.info().interface_version;
      links_[ls->name] = std::move(link);
    }
  }
  if (graph.store) {
    try {
      store_ = loader.create(graph.store->plugin, sdk::Kind::Store);
    } catch (const LoadError& e) {
      throw RuntimeError(std::string("store: ") + e.what());
    }
  }

  HostServices services;
  services.graph = &graph_;
  services.clock = clock_.get();
  services.executor = executor_.get();
  services.store = store_ ? store_.as<sdk::Store>() : nullptr;
  if (store_) services.store_version = store_.info().interface_version;
  services.delay_of = [this](const std::string& link) { return delay_of(link); };
  services.set_link_delay = [this](const std::string& link, const DelaySpec& d) {
    set_link_delay(link, d);
  };
  services.single_role = !options_.role.empty();
  services.record = options_.record;
  if (options_.record) services.messages = &messages_;
  for (const RoleSpec* r : roles) {
    auto host = make_role_host(*r, services);
    for (const auto& c : r->components) {
      sdk::Component* made = create(loader, c, r->name + "." + c.name);
      host->add(c, made, components_.back().second.info().interface_version);
    }
    for (const auto& c : r->components) {
      if (c.slot_kind) continue;
      // Reachable by name (DIRECT, find_peer) and ticked, but no slot: the role's own work
      // does not use it.
      host->log().debug(
          "component '{}' fills no slot of the role (name it after a kind, or "
          "give it kind:, for the role to use it)",
          c.name);
    }
    if (auto* robot = dynamic_cast<RobotHost*>(host.get())) robots_.push_back(robot);
    hosts_.push_back(std::move(host));
  }
  std::vector<RoleHost*> all;
  for (auto& h : hosts_) all.push_back(h.get());
  for (auto& h : hosts_) h->bind(all);
}

Runtime::Impl::~Impl() {
  stop();
  // Hosts hold channels and reference components; channels belong to transports.
  executor_.reset();
  hosts_.clear();
  components_.clear();
  store_ = ComponentHandle();
  links_.clear();
}

sdk::Component* Runtime::Impl::create(const PluginLoader& loader, const ComponentSpec& spec,
                                      const std::string& label) {
  try {
    ComponentHandle h = loader.create(spec.plugin, spec.kind);
    components_.emplace_back(label, std::move(h));
    return components_.back().second.get();
  } catch (const LoadError& e) {
    throw RuntimeError(label + ": " + e.what());
  }
}

RoleHost* Runtime::Impl::host(const std::string& role) const {
  for (const auto& h : hosts_) {
    if (h->name() == role) return h.get();
  }
  return nullptr;
}

void Runtime::Impl::configure(sdk::Component& c, const ComponentSpec& spec, const std::string& role,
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
}

void Runtime::Impl::start_one(sdk::Component& c, const std::string& label) {
  try {
    c.start();
  } catch (const std::exception& e) {
    throw RuntimeError(label + ": start failed: " + e.what());
  }
  started_.push_back(&c);
}

void Runtime::Impl::start() {
  // Configure everything first, so that no component starts before all are configured.
  if (store_) configure(*store_.get(), *graph_.store, "", "store", nullptr);
  for (auto& [name, link] : links_) {
    configure(*link->transport.get(), link->spec->transport, "", "links." + name, nullptr);
  }
  for (auto& host : hosts_) {
    RoleHost* hp = host.get();
    for (const auto& c : hp->spec().components) {
      configure(*hp->component(c.name), c, hp->name(), hp->name() + "." + c.name,
                [hp](const std::string& n) { return hp->component(n); });
    }
  }

  if (store_) start_one(*store_.get(), "store");
  for (auto& [name, link] : links_) start_one(*link->transport.get(), "links." + name);

  // Robots, then teachers, then operators: a served link exists before anyone connects.
  std::vector<RoleHost*> order;
  for (RoleKind k : {RoleKind::Robot, RoleKind::Teacher, RoleKind::Operator}) {
    for (auto& h : hosts_) {
      if (h->spec().kind == k) order.push_back(h.get());
    }
  }
  // The delay stages release messages on every clock step, before any role ticks, not only
  // when the roles at either end tick, so arrival times are exact to the step.
  executor_->add(
      "links.delay",
      [this](const sdk::TickContext&) {
        for (auto& h : hosts_) h->pump();
      },
      1.0 / graph_.step_s);
  for (RoleHost* h : order) {
    for (const auto& c : h->spec().components) {
      sdk::Component* comp = h->component(c.name);
      start_one(*comp, h->name() + "." + c.name);
      double rate = c.rate_hz > 0 ? c.rate_hz : comp->default_rate_hz();
      rate = std::min(rate, 1.0 / graph_.step_s);
      executor_->add(h->name() + "." + c.name, *comp, rate);
    }
    h->start(links_);
  }
}

DelaySpec Runtime::Impl::delay_of(const std::string& link) const {
  auto it = delays_.find(link);
  if (it != delays_.end()) return it->second;
  const LinkSpec* ls = graph_.link(link);
  return ls ? ls->delay : DelaySpec{};
}

void Runtime::Impl::set_link_delay(const std::string& link, const DelaySpec& delay) {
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
  for (auto& h : hosts_) h->set_delay(link, delay);
}

void Runtime::Impl::wait_for_input(std::chrono::steady_clock::time_point until) {
  using Steady = std::chrono::steady_clock;
  std::vector<pollfd> fds;
  std::vector<std::pair<RobotHost*, std::size_t>> owners;
  std::vector<RobotHost::WaitHandle> handles;
  // A session stopped at its limit: serve it again without waiting.
  bool busy = false;
  for (RobotHost* r : robots_) busy = r->take_input_waiting() || busy;
  for (;;) {
    const auto now = Steady::now();
    if (now >= until) return;
    fds.clear();
    owners.clear();
    for (RobotHost* r : robots_) {
      handles.clear();
      r->wait_handles(handles);
      for (const auto& w : handles) {
        fds.push_back(pollfd{w.fd, POLLIN, 0});
        owners.emplace_back(r, w.session);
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
      if (owners[k].first->take_lines(owners[k].second, t_s, kLinesPerWake)) busy = true;
    }
  }
}

Executor::Summary Runtime::Impl::run_until(double until_s) {
  Executor::Options opt;
  opt.until_s = std::min(until_s, options_.until_s);
  opt.stop = options_.stop;
  if (std::any_of(robots_.begin(), robots_.end(),
                  [](const RobotHost* r) { return r->command_server() != nullptr; })) {
    opt.wait_until = [this](std::chrono::steady_clock::time_point until) { wait_for_input(until); };
  }
  std::vector<const RoleHost*> consoles;
  for (const auto& h : hosts_) {
    if (h->slots().console) consoles.push_back(h.get());
  }
  if (!consoles.empty() && !std::isfinite(options_.until_s)) {
    opt.done = [consoles] {
      return std::all_of(consoles.begin(), consoles.end(),
                         [](const RoleHost* h) { return h->finished(); });
    };
  }
  const Executor::Summary s = executor_->run(opt);
  wall_time_s_ += s.wall_time_s;
  return s;
}

void Runtime::Impl::stop() noexcept {
  if (stopped_) return;
  stopped_ = true;
  for (auto& h : hosts_) h->close();
  for (auto it = started_.rbegin(); it != started_.rend(); ++it) (*it)->stop();
  started_.clear();
}

Runtime::Runtime(const Graph& graph, const PluginLoader& loader, RunOptions options)
    : impl_(std::make_unique<Impl>(graph, loader, std::move(options))) {}

Runtime::~Runtime() = default;

void Runtime::start() { impl_->start(); }

Executor::Summary Runtime::run() { return impl_->run_until(impl_->options_.until_s); }

Executor::Summary Runtime::run_until(double until_s) { return impl_->run_until(until_s); }

void Runtime::stop() noexcept { impl_->stop(); }

RunReport Runtime::report() const { return impl_->report(); }

RunReport Runtime::Impl::report() const {
  RunReport r;
  r.graph = graph_.name;
  r.sim_time_s = clock_->now();
  r.wall_time_s = wall_time_s_;
  for (const auto& h : hosts_) h->report(r);
  r.messages = messages_.records();
  r.messages_dropped = messages_.dropped();
  r.subtasks = judge_subtasks(graph_.report.subtasks, r.commands, r.robots);
  r.keep_out = keep_out_;
  return r;
}

sdk::Component* Runtime::component(const std::string& role, const std::string& name) const {
  RoleHost* h = impl_->host(role);
  return h ? h->component(name) : nullptr;
}

const Clock& Runtime::clock() const { return *impl_->clock_; }

void Runtime::set_link_delay(const std::string& link, const DelaySpec& delay) {
  impl_->set_link_delay(link, delay);
}

CommandServer* Runtime::command_server(const std::string& role) const {
  RobotHost* r = impl_->robot(role);
  return r ? r->command_server() : nullptr;
}

std::string Runtime::served_address(const std::string& role) const {
  RobotHost* r = impl_->robot(role);
  return r ? r->served_address() : "";
}

}  // namespace rhr::core
