#include "rcp_command.hpp"

#include <editline/readline.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

#include "rhr/core/roles/users.hpp"
#include "rhr/sdk/rcp.hpp"

namespace rhr::apps {

namespace {

namespace rcp = sdk::rcp;

constexpr int kOk = 0;
constexpr int kFailed = 1;
constexpr int kUsage = 2;

const char* const kRcpHelp = R"(usage: rhr rcp HOST:PORT [--script FILE] [--timeout SECONDS]

An RCP console on a robot's tcp link (the link's `framing: line`; `nc HOST PORT` works
too). Replies and notifications are printed as they arrive.

Interactive (no --script): type commands; line editing and history with libedit when
stdin is a terminal. End with DISCONNECT or Ctrl-D.

  --script FILE      send FILE's lines one by one, each after the previous command's final
                     reply (COMPLETED or KO); blank lines and lines starting with # are
                     skipped; a line starting with ! expects a KO. Exits 1 on an
                     unexpected KO, a timeout or a closed link.
  --timeout SECONDS  how long to wait for each final reply (default 10)
)";

const char* const kUserHelp = R"(usage: rhr user hash [--cost interactive|minimal]

Reads a password (the first line of stdin) and prints the line to put as a user's `hash`
in a users file: a salted Argon2id hash from libsodium's crypto_pwhash_str. The password
itself is stored nowhere. `--cost minimal` is for tests only.
)";

// One line-framed TCP connection: the socket, what has arrived, what is a whole line.
class LineSocket {
 public:
  explicit LineSocket(const std::string& host_port) {
    const auto colon = host_port.rfind(':');
    if (colon == std::string::npos || colon + 1 == host_port.size()) {
      throw std::runtime_error("address '" + host_port + "' is not HOST:PORT");
    }
    std::string host = host_port.substr(0, colon);
    if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
      host = host.substr(1, host.size() - 2);
    }
    const std::string port = host_port.substr(colon + 1);
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    addrinfo* list = nullptr;
    if (int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &list); rc != 0) {
      throw std::runtime_error(host_port + ": " + ::gai_strerror(rc));
    }
    std::string why = "no address";
    for (addrinfo* a = list; a; a = a->ai_next) {
      const int fd = ::socket(a->ai_family, a->ai_socktype, a->ai_protocol);
      if (fd < 0) continue;
      if (::connect(fd, a->ai_addr, a->ai_addrlen) == 0) {
        fd_ = fd;
        break;
      }
      why = std::strerror(errno);
      ::close(fd);
    }
    ::freeaddrinfo(list);
    if (fd_ < 0) throw std::runtime_error("cannot connect to " + host_port + ": " + why);
    int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  ~LineSocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  LineSocket(const LineSocket&) = delete;
  LineSocket& operator=(const LineSocket&) = delete;

  int fd() const { return fd_; }
  bool open() const { return open_; }

  bool send_line(const std::string& line) {
    const std::string out = line + "\n";
    std::size_t sent = 0;
    while (sent < out.size()) {
      const ssize_t n = ::send(fd_, out.data() + sent, out.size() - sent, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return open_ = false;
      sent += static_cast<std::size_t>(n);
    }
    return true;
  }
  // Reads what the socket has (call when poll says readable); false once closed.
  bool fill() {
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) return true;
    if (n <= 0) return open_ = false;
    in_.append(buf, static_cast<std::size_t>(n));
    return true;
  }
  std::optional<std::string> next_line() {
    const auto nl = in_.find('\n');
    if (nl == std::string::npos) return std::nullopt;
    std::string line = in_.substr(0, nl);
    in_.erase(0, nl + 1);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
  }

 private:
  int fd_ = -1;
  bool open_ = true;
  std::string in_;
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

int run_script(LineSocket& s, const std::string& file, double timeout_s) {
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
      if (::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000))) > 0 &&
          !s.fill()) {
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

LineSocket* g_socket = nullptr;  // NOLINT: libedit's callback takes no user data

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

int run_interactive(LineSocket& s) {
  const bool tty = ::isatty(STDIN_FILENO) != 0;
  g_socket = &s;
  if (tty) rl_callback_handler_install("rcp> ", on_edited_line);
  std::string typed;
  while (s.open() && g_socket) {
    pollfd p[2] = {{s.fd(), POLLIN, 0}, {STDIN_FILENO, POLLIN, 0}};
    if (::poll(p, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (p[0].revents) {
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
  std::string address, script;
  double timeout_s = 10;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") return std::printf("%s", kRcpHelp), kOk;
    if ((a == "--script" || a == "--timeout") && i + 1 < args.size()) {
      const std::string& v = args[++i];
      if (a == "--script") {
        script = v;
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
  if (address.rfind("tcp:", 0) == 0) address.erase(0, 4);
  try {
    LineSocket s(address);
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
