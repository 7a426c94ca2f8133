#pragma once
/// @file
/// The runtime: builds a checked graph's components, links and role hosts, drives the
/// lifecycle configure -> start -> run -> stop, and reports errors naming the component.

#include <atomic>
#include <limits>
#include <memory>
#include <string>

#include "rhr/core/graph/graph.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/runtime/executor.hpp"
#include "rhr/core/runtime/run_report.hpp"

namespace rhr::core {

class CommandServer;

struct RunOptions {
  /// Run only this role (one role per process); empty: every role of the graph.
  std::string role;
  double until_s = std::numeric_limits<double>::infinity();
  const std::atomic<bool>* stop = nullptr;
  /// Record what report() gives: the robots' ground truth and the operators' commands.
  bool record = false;
};

class Runtime {
 public:
  /// Creates every component of the selected roles, their links and the store.
  /// Throws RuntimeError (naming the component) or LoadError.
  Runtime(const Graph& graph, const PluginLoader& loader, RunOptions options);
  ~Runtime();
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;

  /// Configures every component, then starts them (robots first, then teachers, then
  /// operators, so that served links exist before anyone connects).
  void start();
  /// Runs until the time limit, a stop request, or every operator console is finished.
  Executor::Summary run();
  /// Runs until clock time `until_s` (or the end run() would reach first); run again to
  /// go on, e.g. after set_link_delay.
  Executor::Summary run_until(double until_s);
  /// Stops every started component in reverse order; never throws.
  void stop() noexcept;

  /// What happened so far: clock and wall time of the runs, and (with RunOptions::record)
  /// each robot's ground-truth body and each operator's commands with their outcomes.
  RunReport report() const;

  /// A component by role and name, or nullptr.
  sdk::Component* component(const std::string& role, const std::string& name) const;
  const Clock& clock() const;

  /// Changes the delay stage of a link while running (seed §3.3.1), on every end of it
  /// this process holds and for connections made later; messages in flight keep their
  /// release time. Throws RuntimeError for an unknown link or a negative figure.
  void set_link_delay(const std::string& link, const DelaySpec& delay);
  /// The command server of a robot role (after start()), e.g. for a local override; or
  /// nullptr.
  CommandServer* command_server(const std::string& role) const;
  /// The address a robot role serves RCP on (after start(); with any port the system
  /// chose), or "".
  std::string served_address(const std::string& role) const;

 private:
  class Impl;  // the links, the store, the role hosts and the executor
  std::unique_ptr<Impl> impl_;
};

}  // namespace rhr::core
