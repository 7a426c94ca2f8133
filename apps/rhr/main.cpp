// The `rhr` command: run, validate and inspect role graphs and plugins.
#include <dlfcn.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "experiment_command.hpp"
#include "perceive_command.hpp"
#include "rcp_command.hpp"
#include "rhr/core/graph/graph.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/runtime/runtime.hpp"
#include "rhr/sdk/version.hpp"
#include "skill_command.hpp"
#include "store_command.hpp"

namespace {

using rhr::core::GraphError;
using rhr::core::LoadError;

std::atomic<bool> g_stop{false};

extern "C" void on_signal(int) { g_stop.store(true); }

constexpr int kOk = 0;
constexpr int kFailed = 1;
constexpr int kUsage = 2;

const char* const kMainHelp = R"(rhr - human-robot remote collaboration and skill learning

usage: rhr [--log-level LEVEL] <command> [options]

commands:
  run GRAPH        run a role graph (all roles, or one with --role)
  validate GRAPH   check a role graph without starting anything
  plugins          list the plugins on the search path
  describe PLUGIN  show a plugin's kind, versions and parameters
  skill ...        learn, reproduce and plot skills (`rhr skill --help`)
  store ...        list, show, export, import and remove store contents (`rhr store --help`)
  rcp HOST:PORT    an RCP console on a robot's tcp link (`rhr rcp --help`)
  perceive ...     run perception on a scene's head-camera frames (`rhr perceive --help`)
  experiment TASK  the seed's teaching experiments in the Simbody lab (`rhr experiment --help`)
  user hash        the users-file hash of a password read from stdin

options:
  --log-level LEVEL  trace, debug, info, warn, error, off (default: info)
  --version          print the version and exit
  --help             this text; `rhr <command> --help` for a command's own
)";

const char* const kRunHelp = R"(usage: rhr run GRAPH [--role ROLE] [--until SECONDS] [--report FILE]
               [--report-html FILE] [--set PATH=VALUE]... [--path DIRS]

Validates GRAPH, then creates, configures and starts its components and runs them on the
graph's clock. Without --until the run ends when every operator console is finished (or
on SIGINT/SIGTERM).

  --role ROLE      run only this role (one role per process)
  --until SECONDS  stop at this clock time
  --report FILE    when the run ends, write a JSON report of it to FILE: each robot's
                   ground-truth pose, whether it fell, the distance it walked, and every
                   command each operator sent with its outcome, each robot's path and
                   every line on every link (README.md, "Run reports")
  --report-html FILE  the same report as a page: a sequence diagram of the messages
                   between the roles with their delays, each robot's path, the commands
  --set PATH=VALUE put VALUE (read as YAML) at PATH of the graph before it is checked,
                   so one file serves several deployments: keys from the top, joined
                   by dots, e.g. --set store.params.url=postgresql://... or
                   --set links.earth_moon.delay.one_way_s=600 (repeatable, in order)
  --path DIRS      extra plugin directories (colon-separated), searched first
)";

const char* const kValidateHelp = R"(usage: rhr validate GRAPH [--set PATH=VALUE]... [--path DIRS]

Checks GRAPH: its structure, the plugins it names, their kinds and every parameter, then
what the parameters name (scene and model files, addresses, users files) as each plugin
checks it. Reports all problems at once as file:line:col: path: message, and exits
non-zero if there is any. Nothing is started.
)";

const char* const kPluginsHelp = R"(usage: rhr plugins [--path DIRS]

Lists every plugin on the search path (--path, then RHR_PLUGIN_PATH, then the install
prefix) with its kind, versions, library and whether it loads.
)";

const char* const kDescribeHelp = R"(usage: rhr describe PLUGIN [--path DIRS]

Prints a plugin's kind, interface and plugin versions, library and parameters.
)";

struct Args {
  std::string command;
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;
  std::vector<rhr::core::GraphOverride> sets;  ///< every --set PATH=VALUE, in order
  bool help = false;
};

std::optional<Args> parse(int argc, char** argv, std::string& error) {
  Args a;
  static const std::vector<std::string> with_value = {
      "--role", "--until", "--path", "--log-level", "--report", "--report-html", "--set"};
  for (int i = 1; i < argc; ++i) {
    std::string s = argv[i];
    if (s == "--help" || s == "-h") {
      a.help = true;
    } else if (s == "--version") {
      a.options["--version"] = "1";
    } else if (s.rfind("--", 0) == 0) {
      std::string key = s, value;
      if (auto eq = s.find('='); eq != std::string::npos) {
        key = s.substr(0, eq);
        value = s.substr(eq + 1);
      } else if (std::find(with_value.begin(), with_value.end(), s) != with_value.end()) {
        if (i + 1 >= argc) {
          error = s + " needs a value";
          return std::nullopt;
        }
        value = argv[++i];
      }
      if (std::find(with_value.begin(), with_value.end(), key) == with_value.end()) {
        error = "unknown option " + key;
        return std::nullopt;
      }
      if (key == "--set") {
        const auto eq = value.find('=');
        if (eq == std::string::npos || eq == 0) {
          error = "--set needs PATH=VALUE (e.g. --set store.params.url=postgresql://...), got '" +
                  value + "'";
          return std::nullopt;
        }
        a.sets.push_back({value.substr(0, eq), value.substr(eq + 1)});
        continue;
      }
      a.options[key] = value;
    } else if (a.command.empty()) {
      a.command = s;
    } else {
      a.positional.push_back(s);
    }
  }
  return a;
}

std::vector<std::filesystem::path> split_dirs(const std::string& list) {
  std::vector<std::filesystem::path> out;
  std::size_t start = 0;
  while (start <= list.size()) {
    std::size_t end = list.find(':', start);
    if (end == std::string::npos) end = list.size();
    if (end > start) out.emplace_back(list.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

rhr::core::PluginCatalog catalog_for(const Args& a,
                                     const std::vector<std::filesystem::path>& graph_dirs) {
  rhr::core::SearchPath path;
  auto it = a.options.find("--path");
  if (it != a.options.end()) {
    for (const auto& d : split_dirs(it->second)) path.add(d, "--path");
  }
  for (const auto& d : graph_dirs) path.add(d, "graph");
  auto standard = rhr::core::SearchPath::standard({});
  path.dirs.insert(path.dirs.end(), standard.dirs.begin(), standard.dirs.end());
  return rhr::core::PluginCatalog::discover(path);
}

void report_graph_error(const GraphError& e) {
  for (const auto& d : e.diagnostics()) std::fprintf(stderr, "%s\n", d.str().c_str());
  std::fprintf(stderr, "%zu problem%s; nothing was started\n", e.diagnostics().size(),
               e.diagnostics().size() == 1 ? "" : "s");
}

// Parses and checks a graph, returning it with the loader that resolved its plugins. The
// components' own checks run for `role` (every role when empty), as `rhr run` would start.
std::pair<rhr::core::Graph, std::unique_ptr<rhr::core::PluginLoader>> load_checked(
    const Args& a, const std::string& file, const std::string& role = "") {
  rhr::core::Graph g = rhr::core::parse_graph(file, a.sets);
  auto loader = std::make_unique<rhr::core::PluginLoader>(catalog_for(a, g.plugin_paths));
  rhr::core::check_components(g, *loader);
  rhr::core::check_roles(g);
  if (!role.empty() && !g.role(role)) return {std::move(g), std::move(loader)};  // Runtime says so
  rhr::core::validate_components(g, *loader, role);
  return {std::move(g), std::move(loader)};
}

int cmd_validate(const Args& a) {
  if (a.help) return std::printf("%s", kValidateHelp), kOk;
  if (a.positional.size() != 1) {
    std::fprintf(stderr, "%s", kValidateHelp);
    return kUsage;
  }
  auto [g, loader] = load_checked(a, a.positional[0]);
  std::size_t components = 0;
  for (const auto& r : g.roles) components += r.components.size();
  std::printf("%s: valid: %zu role%s, %zu component%s, %zu link%s%s\n", a.positional[0].c_str(),
              g.roles.size(), g.roles.size() == 1 ? "" : "s", components,
              components == 1 ? "" : "s", g.links.size(), g.links.size() == 1 ? "" : "s",
              g.store ? ", a store" : "");
  // What fills each role's slots, so a reader sees which component the role will use.
  for (const auto& r : g.roles) {
    std::string line;
    for (const auto& slot : rhr::core::slots_of(r.kind)) {
      for (const auto& c : r.components) {
        if (c.slot_kind != slot.kind) continue;
        line += (line.empty() ? "" : ", ") + std::string(rhr::sdk::to_string(slot.kind)) + " = " +
                c.name + " (" + c.plugin + ")";
      }
    }
    for (const auto& c : r.components) {
      if (!c.slot_kind)
        line += (line.empty() ? "" : ", ") + c.name + " (" + c.plugin + ", no slot)";
    }
    std::printf("  %s (%s): %s\n", r.name.c_str(), rhr::core::to_string(r.kind),
                line.empty() ? "no components" : line.c_str());
  }
  return kOk;
}

// Written beside the target and renamed over it, so a reader never sees half a report.
void write_text(const std::string& text, const std::string& file) {
  const std::string tmp = file + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "w");
  bool ok = f && std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (f) ok = std::fclose(f) == 0 && ok;
  if (!ok || std::rename(tmp.c_str(), file.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write the run report to '" + file + "': " + why);
  }
}

struct ReportFiles {
  std::string json, html;
  bool any() const { return !json.empty() || !html.empty(); }
  void write(const rhr::core::RunReport& report) const {
    if (!json.empty()) write_text(report.to_json(), json);
    if (!html.empty()) write_text(report.to_html(), html);
  }
};

// Found out before the run, not after a long one.
bool writable(const std::string& option, const std::string& file) {
  const std::string probe = file + ".tmp";
  FILE* f = std::fopen(probe.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "rhr run: cannot write the %s file '%s': %s\n", option.c_str(),
                 file.c_str(), std::strerror(errno));
    return false;
  }
  std::fclose(f);
  std::remove(probe.c_str());
  return true;
}

int cmd_run(const Args& a) {
  if (a.help) return std::printf("%s", kRunHelp), kOk;
  if (a.positional.size() != 1) {
    std::fprintf(stderr, "%s", kRunHelp);
    return kUsage;
  }
  rhr::core::RunOptions opt;
  if (auto it = a.options.find("--role"); it != a.options.end()) opt.role = it->second;
  if (auto it = a.options.find("--until"); it != a.options.end()) {
    char* end = nullptr;
    opt.until_s = std::strtod(it->second.c_str(), &end);
    if (end == it->second.c_str() || *end != '\0' || !(opt.until_s >= 0)) {
      std::fprintf(stderr, "rhr run: --until needs a number of seconds >= 0, got '%s'\n",
                   it->second.c_str());
      return kUsage;
    }
  }
  ReportFiles report;
  if (auto it = a.options.find("--report"); it != a.options.end()) report.json = it->second;
  if (auto it = a.options.find("--report-html"); it != a.options.end()) report.html = it->second;
  if (!report.json.empty() && !writable("--report", report.json)) return kUsage;
  if (!report.html.empty() && !writable("--report-html", report.html)) return kUsage;
  opt.record = report.any();
  auto [g, loader] = load_checked(a, a.positional[0], opt.role);
  opt.stop = &g_stop;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  rhr::core::Runtime runtime(g, *loader, opt);
  runtime.start();
  rhr::core::Executor::Summary s;
  try {
    s = runtime.run();
  } catch (const std::exception& e) {
    runtime.stop();
    if (report.any()) {
      rhr::core::RunReport r = runtime.report();
      r.error = e.what();
      report.write(r);
    }
    throw;
  }
  runtime.stop();
  if (report.any()) report.write(runtime.report());
  const double factor = s.wall_time_s > 0 ? s.sim_time_s / s.wall_time_s : 0;
  std::printf("%s: ran %.3f s of clock time in %.3f s (%.1fx real time), %llu component ticks%s\n",
              a.positional[0].c_str(), s.sim_time_s, s.wall_time_s, factor,
              static_cast<unsigned long long>(s.component_ticks),
              s.stopped_by_signal ? ", stopped by signal" : "");
  return kOk;
}

int cmd_plugins(const Args& a) {
  if (a.help) return std::printf("%s", kPluginsHelp), kOk;
  rhr::core::PluginLoader loader(catalog_for(a, {}));
  const auto& cat = loader.catalog();
  std::printf("search path:\n");
  for (const auto& s : cat.searched()) {
    std::printf("  %s (%s): %s\n", s.dir.c_str(), s.origin.c_str(), s.status.c_str());
  }
  std::printf("%-20s %-13s %-8s %-9s %-9s %s\n", "NAME", "KIND", "VERSION", "INTERFACE", "STATUS",
              "LIBRARY");
  int failures = 0;
  for (const auto& e : cat.entries()) {
    std::string status = "ok", iface = "-";
    try {
      auto info = loader.describe(e.name);
      iface = info.interface_version.str();
    } catch (const LoadError& err) {
      status = rhr::core::to_string(err.code());
      ++failures;
      std::fprintf(stderr, "%s\n", err.what());
    }
    std::printf("%-20s %-13s %-8s %-9s %-9s %s\n", e.name.c_str(), e.kind.c_str(),
                e.plugin_version.c_str(), iface.c_str(), status.c_str(), e.library.c_str());
  }
  for (const auto& p : cat.problems()) {
    std::fprintf(stderr, "%s\n", p.what());
    ++failures;
  }
  return failures ? kFailed : kOk;
}

int cmd_describe(const Args& a) {
  if (a.help) return std::printf("%s", kDescribeHelp), kOk;
  if (a.positional.size() != 1) {
    std::fprintf(stderr, "%s", kDescribeHelp);
    return kUsage;
  }
  rhr::core::PluginLoader loader(catalog_for(a, {}));
  rhr::core::ComponentInfo info;
  try {
    info = loader.describe(a.positional[0]);
  } catch (const LoadError& e) {
    // What "N invalid" in the search path's summary means, with each manifest's place.
    std::fprintf(stderr, "%s\n", e.what());
    for (const auto& p : loader.catalog().problems()) std::fprintf(stderr, "%s\n", p.what());
    return kFailed;
  }
  std::printf("%s: %s %s (interface %s %s, SDK %s, ABI %s)\n  library: %s\n", info.name.c_str(),
              rhr::sdk::to_string(info.kind), info.plugin_version.c_str(),
              info.interface_name.c_str(), info.interface_version.str().c_str(),
              info.sdk_version.str().c_str(), info.abi_tag.c_str(),
              info.library.empty() ? "(linked)" : info.library.c_str());
  if (info.parameters.empty()) {
    std::printf("  no parameters\n");
    return kOk;
  }
  std::printf("  parameters:\n");
  for (const auto& p : info.parameters) {
    std::string constraint;
    if (p.min || p.max) {
      constraint = " range [" +
                   (p.min ? rhr::sdk::to_string(rhr::sdk::ParamValue{*p.min}) : "-inf") + ", " +
                   (p.max ? rhr::sdk::to_string(rhr::sdk::ParamValue{*p.max}) : "inf") + "]";
    }
    if (!p.choices.empty()) {
      constraint = " one of:";
      for (const auto& c : p.choices) constraint += " " + c;
    }
    if (p.size) constraint += " length " + std::to_string(*p.size);
    std::printf(
        "    %-20s %-11s %s%s%s\n      %s\n", p.name.c_str(), rhr::sdk::to_string(p.type),
        p.default_value ? ("default " + rhr::sdk::to_string(*p.default_value)).c_str() : "required",
        p.unit.empty() ? "" : (" " + p.unit).c_str(), constraint.c_str(), p.doc.c_str());
  }
  return kOk;
}

// `rhr perceive` is a module beside the executable's libraries (it handles images, which
// no other command needs at start-up).
int run_perceive(const std::vector<std::string>& args) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) {
    std::fprintf(stderr, "rhr perceive: cannot find the rhr executable's directory: %s\n",
                 ec.message().c_str());
    return kFailed;
  }
  const std::filesystem::path module = (exe.parent_path() / RHR_PERCEIVE_MODULE).lexically_normal();
  void* lib = ::dlopen(module.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!lib) {
    std::fprintf(stderr, "rhr perceive: cannot load %s: %s\n", module.c_str(), ::dlerror());
    return kFailed;
  }
  const auto fn =
      reinterpret_cast<rhr::apps::PerceiveMainFn>(::dlsym(lib, rhr::apps::kPerceiveMainSymbol));
  if (!fn) {
    std::fprintf(stderr, "rhr perceive: %s has no %s\n", module.c_str(),
                 rhr::apps::kPerceiveMainSymbol);
    return kFailed;
  }
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  return fn(static_cast<int>(argv.size()), argv.data());
}

}  // namespace

int main(int argc, char** argv) {
  // `rhr [--log-level L] skill|store ...` have their own options.
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "skill" || word == "store" || word == "rcp" || word == "user" ||
        word == "perceive" || word == "experiment") {
      if (i > 1 && std::string(argv[1]) == "--log-level" && i == 3) {
        spdlog::set_level(spdlog::level::from_str(argv[2]));
      } else if (i != 1) {
        break;
      }
      const std::vector<std::string> rest(argv + i + 1, argv + argc);
      if (word == "rcp") return rhr::apps::run_rcp_command(rest);
      if (word == "perceive") return run_perceive(rest);
      if (word == "experiment") return rhr::apps::run_experiment_command(rest);
      if (word == "user") return rhr::apps::run_user_command(rest);
      return word == "skill" ? rhr::apps::run_skill_command(rest)
                             : rhr::apps::run_store_command(rest);
    }
    if (std::string(argv[i]) == "--log-level") ++i;
  }
  std::string error;
  auto args = parse(argc, argv, error);
  if (!args) {
    std::fprintf(stderr, "rhr: %s\n%s", error.c_str(), kMainHelp);
    return kUsage;
  }
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>("rhr", sink);
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  spdlog::set_default_logger(logger);
  std::string level = "info";
  if (auto it = args->options.find("--log-level"); it != args->options.end()) level = it->second;
  auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off") {
    std::fprintf(stderr, "rhr: unknown log level '%s' (trace, debug, info, warn, error, off)\n",
                 level.c_str());
    return kUsage;
  }
  spdlog::set_level(lvl);
  logger->set_level(lvl);

  if (args->options.count("--version")) {
    std::printf("rhr %s (SDK %d.%d.%d)\n", RHR_VERSION, RHR_SDK_VERSION_MAJOR,
                RHR_SDK_VERSION_MINOR, RHR_SDK_VERSION_PATCH);
    return kOk;
  }
  if (args->command.empty()) {
    std::printf("%s", kMainHelp);
    return args->help ? kOk : kUsage;
  }
  try {
    if (args->command == "run") return cmd_run(*args);
    if (args->command == "validate") return cmd_validate(*args);
    if (args->command == "plugins") return cmd_plugins(*args);
    if (args->command == "describe") return cmd_describe(*args);
    std::fprintf(stderr, "rhr: unknown command '%s'\n%s", args->command.c_str(), kMainHelp);
    return kUsage;
  } catch (const GraphError& e) {
    report_graph_error(e);
  } catch (const LoadError& e) {
    std::fprintf(stderr, "%s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rhr %s: %s\n", args->command.c_str(), e.what());
  }
  return kFailed;
}
