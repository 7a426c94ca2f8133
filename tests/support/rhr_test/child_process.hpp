#pragma once
// A child process (`rhr run --role ...`) with its output in a file, for the tests that run
// roles in processes of their own; and a free loopback port for its links.

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace rhr_test {

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A loopback TCP port no one listens on now (the system's choice for a bind to port 0).
inline int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

/// Runs `argv` (argv[0] a path) with stdout and stderr in `log_file`; SIGTERM, then SIGKILL
/// after 10 s, when destroyed while it runs.
struct Child {
  pid_t pid = -1;
  std::filesystem::path log;
  Child(const std::vector<std::string>& argv, const std::filesystem::path& log_file,
        const std::filesystem::path& stdin_file = {})
      : log(log_file) {
    pid = ::fork();
    if (pid == 0) {
      const int out = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(out, 1);
      ::dup2(out, 2);
      if (!stdin_file.empty()) {
        const int in = ::open(stdin_file.c_str(), O_RDONLY);
        ::dup2(in, 0);
      }
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  /// The exit code (128 + signal when killed), or -1 after `timeout` (it is then killed).
  int wait(std::chrono::seconds timeout = std::chrono::seconds(60)) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (std::chrono::steady_clock::now() < until) {
      if (::waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    pid = -1;
    return -1;
  }
  bool alive() const {
    return pid > 0 && ::kill(pid, 0) == 0 && ::waitpid(pid, nullptr, WNOHANG) == 0;
  }
  /// Kills it at once, as a crash or a power cut would end it.
  void kill_now() {
    if (pid <= 0) return;
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
    pid = -1;
  }
  ~Child() {
    if (pid > 0) {
      ::kill(pid, SIGTERM);
      wait(std::chrono::seconds(10));
    }
  }
};

}  // namespace rhr_test
