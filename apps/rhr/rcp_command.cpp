#include "rcp_command.hpp"

#include <editline/readline.h>
#include <poll.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <thread>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/roles/users.hpp"
#include "rhr/sdk/rcp.hpp"
#include "rhr/sdk/transport.hpp"

namespace rhr::apps {

namespace {

namespace rcp = sdk::rcp;

constexpr int kOk = 0;
constexpr int kFailed = 1;
constexpr int kUsage = 2;

const char* const kRcpHelp =
    R"(usage: rhr rcp [tcp:|tls:]HOST:PORT [--param NAME=VALUE ...] [--path DIRS]
               [--script FILE] [--timeout SECONDS]

An RCP console on a robot's tcp link (the link's `framing: line`; `nc HOST PORT` works
too), through the tcp transport plugin. Replies and notifications are printed as they
arrive.

A robot served over TLS: `tls:HOST:PORT --param tls_ca=ca.pem`, and for mutual TLS
`--param tls_client_cert=operator.pem --param tls_client_key=operator.key`; paths are
relative to the current directory. `rhr describe tcp` lists every parameter.

Interactive (no --script): type commands; line editing and history with libedit when
stdin is a terminal. End with DISCONNECT or Ctrl-D.

  --script FILE      send FILE's lines one by one, each after the previous command's final
                     reply (COMPLETED or KO); blank lines and lines starting with # are
                     skipped; a line starting with ! expects a KO. Exits 1 on an
                     unexpected KO, a timeout or a closed link.
  --timeout SECONDS  how long to wait for each final reply (default 10)
  --param NAME=VALUE a parameter of the tcp transport (framing is line)
  --path DIRS        where else to look for the tcp plugin (':'-separated)
)";

const char* const kUserHelp = R"(usage: rhr user hash [--cost interactive|minimal]

Reads a password (the first line of stdin) and prints the line to put as a user's `hash`
in a users file: a salted Argon2id hash from libsodium's crypto_pwhash_str. The password
itself is stored nowhere. `--cost minimal` is for tests only.
)";

// A parameter of the command line, typed as the transport declares it; nullopt when the
// text is not such a value.
std::optional<sdk::ParamValue> typed_value(const sdk::ParamSpec& spec, const std::string& text) {
  switch (spec.type) {
    case sdk::ParamType::Bool:
      if (text == "true" || text == "false") return text == "true";
      return std::nullopt;
    case sdk::ParamType::Int: {
      std::int64_t v = 0;
      const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
      if (r.ec != std::errc() || r.ptr != text.data() + text.size()) return std::nullopt;
      return v;
    }
    case sdk::ParamType::Double: {
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (text.empty() || *end || !std::isfinite(v)) return std::nullopt;
      return v;
    }
    case sdk::ParamType::String:
      return text;
    default:
      return std::nullopt;
  }
}

// One line-framed link to a robot through the `tcp` transport plugin (so TLS and every
// other option of the plugin come with it): what has arrived, what is a whole line.
// Declared before the try that uses it, so the plugin stays loaded while an exception it
// threw is reported.
class LineLink {
 public:
  void open(const std::string& address, const std::vector<std::string>& params,
            const std::string& plugin_path) {
    core::SearchPath path;
    path.add_list(plugin_path, "--path");
    auto standard = core::SearchPath::standard({});
    path.dirs.insert(path.dirs.end(), standard.dirs.begin(), standard.dirs.end());
    loader_ = std::make_unique<core::PluginLoader>(core::PluginCatalog::discover(path));
    handle_ = loader_->create("tcp", sdk::Kind::Transport);
    const auto& specs = handle_.info().parameters;
    sdk::Params p;
    p.set("framing", std::string("line"));
    for (const std::string& item : params) {
      const auto eq = item.find('=');
      const std::string name = item.substr(0, eq);
      if (name == "framing") {
        throw std::runtime_error("--param framing: rhr rcp speaks RCP lines (framing line)");
      }
      const auto spec = std::find_if(specs.begin(), specs.end(),
                                     [&](const sdk::ParamSpec& s) { return s.name == name; });
      if (eq == std::string::npos || spec == specs.end()) {
        throw std::runtime_error("--param '" + item + "': the tcp transport has no parameter '" +
                                 name + "' (rhr describe tcp lists them)");
      }
      const auto value = typed_value(*spec, item.substr(eq + 1));
      if (!value) {
        throw std::runtime_error("--param " + name + ": '" + item.substr(eq + 1) + "' is not a " +
                                 sdk::to_string(spec->type));
      }
      if (const std::string problem = spec->check(*value); !problem.empty()) {
        throw std::runtime_error("--param " + name + ": " + problem);
      }
      p.set(name, *value);
    }
    p.apply_defaults(specs);
    sdk::ComponentContext ctx;
    ctx.role = "rcp";
    ctx.name = "tcp";
    // Warnings only on stderr: stdout carries the robot's lines.
    ctx.logger = std::make_shared<spdlog::logger>(
        "rhr.rcp", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
    ctx.logger->set_level(spdlog::get_level() == spdlog::level::info ? spdlog::level::warn
                                                                     : spdlog::get_level());
    ctx.base_dir = std::filesystem::current_path();  // certificate paths as the user typed them
    auto* transport = handle_.as<sdk::Transport>();
    transport->configure(ctx, p);
    channel_ = transport->connect(address, std::chrono::seconds(5));
  }
  ~LineLink() {
    if (!channel_) return;
    channel_->close();
    // The transport goes with this object: let the goodbye (TLS close_notify, FIN) leave and
    // the robot close its end, for at most a second.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (std::chrono::steady_clock::now() < until &&
           channel_->receive(std::chrono::milliseconds(50)).status != sdk::Received::Closed) {
    }
  }

  // The descriptor to poll; -1 once the link is closed or while it reconnects
  // (`--param reconnect_ms=...`), when the caller must call fill() on a timer instead.
  int fd() const { return channel_ && open_ ? channel_->wait_handle() : -1; }
  // How long a poll may wait before fill() must be called anyway.
  int poll_ms(int wanted) const {
    if (fd() >= 0 || !open_) return wanted;
    return wanted < 0 ? 50 : std::min(wanted, 50);
  }
  bool open() const { return open_; }

  bool send_line(const std::string& line) {
    // The robot reads slowly or not at all: wait for room, but not for ever.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    for (;;) {
      const sdk::SendStatus st = channel_->send(line);
      if (st == sdk::SendStatus::Sent) return true;
      if (st == sdk::SendStatus::Closed || std::chrono::steady_clock::now() > deadline) {
        return open_ = false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  // Takes every line the link holds (call when poll says readable); false once closed.
  bool fill() {
    for (;;) {
      sdk::Received r = channel_->receive(std::chrono::milliseconds(0));
      if (r.status == sdk::Received::Message) {
        if (!r.message.empty() && r.message.back() == '\r') r.message.pop_back();
        lines_.push_back(std::move(r.message));
        continue;
      }
      if (r.status == sdk::Received::Closed) open_ = false;
      return open_;
    }
  }
  std::optional<std::string> next_line() {
    if (lines_.empty()) return std::nullopt;
    std::string line = std::move(lines_.front());
    lines_.pop_front();
    return line;
  }

 private:
  std::unique_ptr<core::PluginLoader> loader_;  // destroyed last: it holds the library
  core::ComponentHandle handle_;
  std::unique_ptr<sdk::Channel> channel_;
  bool open_ = true;
  std::deque<std::string> lines_;
};

// The reply a command waits for: its id once the first reply names it.
struct Waiting {
  std::optional<std::uint64_t> id;
  bool done = false;
  bool ko = false;
};

// Feeds one received line to `w`; returns true when it is the final reply. `last_id` is
// the id of the previous command: a later id in a reply is this command's.
bool track(const std::string& line, Waiting& w, std::uint64_t& last_id) {
  const rcp::ParseResult r = rcp::parse(line);
  if (!r) return false;
  if (const auto* ok = std::get_if<rcp::Ok>(&r.value())) {
    if (!w.id && ok->command_id > last_id) w.id = ok->command_id;
    if (w.id == ok->command_id && ok->progress == rcp::Progress::Completed) w.done = true;
  } else if (const auto* ko = std::get_if<rcp::Ko>(&r.value())) {
    if (!ko->command_id) {
      w.done = w.ko = true;  // a KO for no command: the connection itself was refused
    } else {
      if (!w.id && *ko->command_id > last_id) w.id = ko->command_id;
      if (w.id == ko->command_id) w.done = w.ko = true;
    }
  }
  if (w.done && w.id) last_id = *w.id;
  return w.done;
}

int run_script(LineLink& s, const std::string& file, double timeout_s) {
  std::ifstream in(file);
  if (!in) {
    std::fprintf(stderr, "rhr rcp: cannot read %s\n", file.c_str());
    return kUsage;
  }
  std::string line;
  int failures = 0;
  std::uint64_t last_id = 0;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const bool expect_ko = line[0] == '!';
    if (expect_ko) line.erase(0, 1);
    std::printf("> %s\n", line.c_str());
    std::fflush(stdout);
    if (!s.send_line(line)) {
      std::fprintf(stderr, "rhr rcp: the link closed\n");
      return kFailed;
    }
    Waiting w;
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(timeout_s));
    while (!w.done) {
      while (auto l = s.next_line()) {
        std::printf("%s\n", l->c_str());
        if (track(*l, w, last_id)) break;
      }
      if (w.done) break;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        std::fprintf(stderr, "rhr rcp: no final reply to '%s' within %g s\n", line.c_str(),
                     timeout_s);
        return kFailed;
      }
      pollfd p{s.fd(), POLLIN, 0};
      const int ms = s.poll_ms(static_cast<int>(std::min<long long>(left.count(), 1000)));
      if ((::poll(&p, 1, ms) > 0 || p.fd < 0) && !s.fill()) {
        while (auto l = s.next_line()) std::printf("%s\n", l->c_str());
        if (rcp::verb_of(line) == rcp::Verb::Disconnect) break;  // the robot closed after it
        std::fprintf(stderr, "rhr rcp: the link closed while waiting for '%s'\n", line.c_str());
        return kFailed;
      }
    }
    std::fflush(stdout);
    if (w.ko != expect_ko) {
      std::fprintf(stderr, "rhr rcp: '%s': %s\n", line.c_str(),
                   expect_ko ? "expected a KO, got OK" : "unexpected KO");
      ++failures;
    }
  }
  return failures ? kFailed : kOk;
}

LineLink* g_socket = nullptr;  // NOLINT: libedit's callback takes no user data

extern "C" void on_edited_line(char* text) {
  if (!text) {  // Ctrl-D
    rl_callback_handler_remove();
    g_socket = nullptr;
    return;
  }
  if (*text) add_history(text);
  if (g_socket) g_socket->send_line(text);
  std::free(text);
}

int run_interactive(LineLink& s) {
  const bool tty = ::isatty(STDIN_FILENO) != 0;
  g_socket = &s;
  if (tty) rl_callback_handler_install("rcp> ", on_edited_line);
  std::string typed;
  while (s.open() && g_socket) {
    pollfd p[2] = {{s.fd(), POLLIN, 0}, {STDIN_FILENO, POLLIN, 0}};
    if (::poll(p, 2, s.poll_ms(-1)) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (p[0].revents || p[0].fd < 0) {
      const bool open = s.fill();
      while (auto l = s.next_line()) {
        // Print above the line being edited, then redraw it.
        if (tty) std::printf("\r\033[K");
        std::printf("%s\n", l->c_str());
        if (tty) rl_forced_update_display();
        std::fflush(stdout);
      }
      if (!open) break;
    }
    if (p[1].revents) {
      if (tty) {
        rl_callback_read_char();
        continue;
      }
      char buf[4096];
      const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
      if (n <= 0) {
        // End of input: wait briefly for the last replies, then leave.
        pollfd q{s.fd(), POLLIN, 0};
        while (::poll(&q, 1, 500) > 0 && s.fill()) {
          while (auto l = s.next_line()) std::printf("%s\n", l->c_str());
        }
        break;
      }
      typed.append(buf, static_cast<std::size_t>(n));
      for (auto nl = typed.find('\n'); nl != std::string::npos; nl = typed.find('\n')) {
        s.send_line(typed.substr(0, nl));
        typed.erase(0, nl + 1);
      }
    }
  }
  if (tty && g_socket) rl_callback_handler_remove();
  g_socket = nullptr;
  std::fflush(stdout);
  return kOk;
}

}  // namespace

int run_rcp_command(const std::vector<std::string>& args) {
  std::string address, script, plugin_path;
  std::vector<std::string> params;
  double timeout_s = 10;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") return std::printf("%s", kRcpHelp), kOk;
    if ((a == "--script" || a == "--timeout" || a == "--param" || a == "--path") &&
        i + 1 < args.size()) {
      const std::string& v = args[++i];
      if (a == "--script") {
        script = v;
      } else if (a == "--param") {
        params.push_back(v);
      } else if (a == "--path") {
        plugin_path = v;
      } else {
        char* end = nullptr;
        timeout_s = std::strtod(v.c_str(), &end);
        if (end == v.c_str() || *end || !(timeout_s > 0)) {
          std::fprintf(stderr, "rhr rcp: --timeout needs seconds > 0, got '%s'\n", v.c_str());
          return kUsage;
        }
      }
    } else if (a.rfind("--", 0) != 0 && address.empty()) {
      address = a;
    } else {
      std::fprintf(stderr, "rhr rcp: unexpected '%s'\n%s", a.c_str(), kRcpHelp);
      return kUsage;
    }
  }
  if (address.empty()) {
    std::fprintf(stderr, "%s", kRcpHelp);
    return kUsage;
  }
  LineLink s;
  try {
    s.open(address, params, plugin_path);
    return script.empty() ? run_interactive(s) : run_script(s, script, timeout_s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rhr rcp: %s\n", e.what());
    return kFailed;
  }
}

int run_user_command(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::printf("%s", kUserHelp);
    return args.empty() ? kUsage : kOk;
  }
  if (args[0] != "hash") {
    std::fprintf(stderr, "rhr user: unknown subcommand '%s'\n%s", args[0].c_str(), kUserHelp);
    return kUsage;
  }
  core::HashCost cost = core::HashCost::Interactive;
  if (args.size() == 3 && args[1] == "--cost" &&
      (args[2] == "minimal" || args[2] == "interactive")) {
    cost = args[2] == "minimal" ? core::HashCost::Minimal : core::HashCost::Interactive;
  } else if (args.size() != 1) {
    std::fprintf(stderr, "%s", kUserHelp);
    return kUsage;
  }
  std::string password;
  if (!std::getline(std::cin, password) || password.empty()) {
    std::fprintf(stderr, "rhr user hash: no password on stdin\n");
    return kFailed;
  }
  if (!password.empty() && password.back() == '\r') password.pop_back();
  try {
    std::printf("%s\n", core::hash_password(password, cost).c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rhr user hash: %s\n", e.what());
    return kFailed;
  }
  return kOk;
}

}  // namespace rhr::apps
