#pragma once
// Private to the command server's files: the limits they share, the account a user's
// commands outlive a lost link in, and the worker that checks passwords.

#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "rhr/core/roles/command_server.hpp"

namespace rhr::core {

namespace cs {

namespace rcp = sdk::rcp;

constexpr std::size_t kMaxHeldLines = 64;      // lines held while a login is checked
constexpr std::size_t kMaxPendingLogins = 16;  // each Argon2 check takes 64 MiB
constexpr std::size_t kMaxStrategies = 24;     // 24 names of 128 bytes fit in a line
constexpr std::size_t kMaxChoices = 16;        // USE commands waiting for a strategy

inline std::string object_ref(const std::string& id) { return "OBJECT(" + id + ")"; }

/// A figure as QUERY PARAM prints it.
std::string number(double v);

}  // namespace cs

// A user's commands outlive a lost link: a reconnecting session continues its ids and
// can ask for the state of what it sent before.
struct CommandServer::Account {
  std::uint64_t last_id = 0;
  std::map<std::uint64_t, Record> records;
  bool live = false;  // a connected session uses it
  void record(std::uint64_t id, std::string state, std::size_t keep) {
    last_id = std::max(last_id, id);
    records[id].state = std::move(state);
    while (records.size() > keep) records.erase(records.begin());
  }
};

// Checks passwords off the control thread: an Argon2id verification takes ~0.1 s and
// 64 MiB, far longer than a control tick. One worker, so a flood of logins costs one
// core and a bounded amount of memory.
class CommandServer::Verifier {
 public:
  struct Job {
    SessionId session;
    std::uint64_t id;
    std::string hash;
    std::string password;
    std::string name;
    bool observer;
  };
  struct Result {
    Job job;
    bool ok;
  };
  Verifier() : thread_([this] { run(); }) {}
  ~Verifier() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  bool submit(Job job) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (jobs_.size() + busy_ >= cs::kMaxPendingLogins) return false;
    jobs_.push_back(std::move(job));
    cv_.notify_all();
    return true;
  }
  std::vector<Result> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Result> out;
    out.swap(done_);
    return out;
  }

 private:
  void run() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      cv_.wait(lock, [this] { return quit_ || !jobs_.empty(); });
      if (quit_) return;
      Job job = std::move(jobs_.front());
      jobs_.pop_front();
      busy_ = 1;
      lock.unlock();
      const bool ok = !job.hash.empty() && verify_password(job.hash, job.password);
      std::fill(job.password.begin(), job.password.end(), '\0');
      lock.lock();
      busy_ = 0;
      done_.push_back({std::move(job), ok});
    }
  }
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  std::vector<Result> done_;
  std::size_t busy_ = 0;
  bool quit_ = false;
  std::thread thread_;
};

}  // namespace rhr::core
