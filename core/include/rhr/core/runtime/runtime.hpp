#pragma once
/// @file
/// The runtime: builds a checked graph's components, links and role hosts, drives the
/// lifecycle configure -> start -> run -> stop, and reports errors naming the component.

#include <atomic>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "rhr/core/graph/graph.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/runtime/executor.hpp"

namespace rhr::core {

struct RunOptions {
  /// Run only this role (one role per process); empty: every role of the graph.
  std::string role;
  double until_s = std::numeric_limits<double>::infinity();
  const std::atomic<bool>* stop = nullptr;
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
  /// Stops every started component in reverse order; never throws.
  void stop() noexcept;

  /// A component by role and name, or nullptr.
  sdk::Component* component(const std::string& role, const std::string& name) const;
  const Clock& clock() const { return *clock_; }

  struct Host;
  struct Link;

 private:
  const Graph& graph_;
  RunOptions options_;
  std::unique_ptr<Clock> clock_;
  std::unique_ptr<Executor> executor_;
  std::vector<std::unique_ptr<Host>> hosts_;
  std::map<std::string, std::unique_ptr<Link>> links_;
  std::vector<std::pair<std::string, ComponentHandle>> components_;  // label, handle
  std::vector<sdk::Component*> started_;
  bool stopped_ = false;
};

}  // namespace rhr::core
