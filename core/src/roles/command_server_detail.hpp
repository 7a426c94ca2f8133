#pragma once
// Private to the command server's files: the limits they share, the account a user's
// commands outlive a lost link in, the worker that checks passwords and the bookkeeping
// of failed logins.

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "rhr/core/roles/command_server.hpp"

namespace rhr::core {

namespace cs {

namespace rcp = sdk::rcp;

constexpr std::size_t kMaxStrategies = 24;  // 24 names of 128 bytes fit in a line
constexpr std::size_t kMaxChoices = 16;     // USE commands waiting for a strategy
// Memory bounds of the backoff bookkeeping: sources and user names with failures (beyond:
// the record whose last failure is oldest is forgotten), and the sources kept per user.
constexpr std::size_t kMaxFailureRecords = 4096;
constexpr std::size_t kMaxSourcesPerUser = 64;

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
// core and a bounded amount of memory; a bounded queue with a bounded share per source,
// so that one source cannot keep another's login waiting. An unknown user is checked
// against a decoy hash with the users' own parameters, a user who may not use the
// profile against the user's hash: every refusal costs the same work as a wrong password.
class CommandServer::Verifier {
 public:
  struct Job {
    SessionId session;
    std::uint64_t id;
    std::string hash;  // empty: an unknown user, checked against the decoy
    std::string password;
    std::string name;
    std::string source;
    bool observer;
    bool allowed;  // the user may use the profile
  };
  struct Result {
    Job job;
    bool ok;
  };
  enum class Taken { Queued, SourceBusy, Busy };

  Verifier(UserDirectory users, std::size_t capacity, std::size_t per_source)
      : capacity_(capacity),
        per_source_(per_source),
        thread_([this, u = std::move(users)] { run(u); }) {}
  ~Verifier() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
    for (auto& j : jobs_) wipe(j.password);
  }
  Taken submit(Job job) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (jobs_.size() + busy_ + done_.size() >= capacity_) return Taken::Busy;
    auto it = from_.find(job.source);
    if (!job.source.empty() && it != from_.end() && it->second >= per_source_) {
      return Taken::SourceBusy;
    }
    ++from_[job.source];
    jobs_.push_back(std::move(job));
    cv_.notify_all();
    return Taken::Queued;
  }
  // Drops the waiting logins of a session that went away; one being checked finishes.
  void cancel(SessionId session) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = jobs_.begin(); it != jobs_.end();) {
      if (it->session != session) {
        ++it;
        continue;
      }
      wipe(it->password);
      release(it->source);
      it = jobs_.erase(it);
    }
  }
  // Waits until no login waits or is being checked, or `limit` has passed; true when so.
  bool wait_idle(std::chrono::milliseconds limit) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, limit, [this] { return jobs_.empty() && busy_ == 0; });
  }
  // The checked logins; until taken here they count as being checked (not yet answered).
  std::vector<Result> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Result> out;
    out.swap(done_);
    for (const auto& r : out) release(r.job.source);
    return out;
  }

 private:
  static void wipe(std::string& s) { std::fill(s.begin(), s.end(), '\0'); }
  void release(const std::string& source) {
    auto it = from_.find(source);
    if (it != from_.end() && --it->second == 0) from_.erase(it);
  }
  void run(const UserDirectory& users) {
    // Made here, not on the control thread: it costs what one check costs.
    std::string decoy;
    try {
      decoy = decoy_hash(users);
    } catch (const std::exception&) {
      // Out of memory for a new hash: a user's own hash costs the same (the result is
      // ignored for an unknown user).
      if (!users.users.empty()) decoy = users.users.begin()->second.hash;
    }
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      cv_.wait(lock, [this] { return quit_ || !jobs_.empty(); });
      if (quit_) return;
      Job job = std::move(jobs_.front());
      jobs_.pop_front();
      busy_ = 1;
      lock.unlock();
      const bool known = !job.hash.empty();
      const bool match = verify_password(known ? job.hash : decoy, job.password);
      wipe(job.password);
      lock.lock();
      busy_ = 0;
      const bool ok = known && job.allowed && match;
      done_.push_back({std::move(job), ok});
      cv_.notify_all();  // wait_idle()
    }
  }
  const std::size_t capacity_;
  const std::size_t per_source_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  std::vector<Result> done_;
  std::map<std::string, std::size_t> from_;  // logins not yet taken back, per source
  std::size_t busy_ = 0;
  bool quit_ = false;
  std::thread thread_;  // last: it starts at once and uses the members above
};

// Failed logins per source and per user name (known or not, so that backoff tells no
// names apart), and the backoff they earn: after `login_failures` failures, each further
// one doubles the time a new CONNECT is refused, from backoff_s up to backoff_max_s. A
// user's backoff holds back the sources that failed for that user, not one that has never
// failed for it or has logged in as it: an attacker guessing alice's password from one
// address does not lock alice out at her console. A record is forgotten backoff_max_s
// after its backoff ended with no new failure.
class CommandServer::LoginGuard {
 public:
  explicit LoginGuard(const RcpServing& limits) : limits_(limits) {}

  struct Refusal {
    double retry_in_s;
    std::string why;
  };
  std::optional<Refusal> refusal(const std::string& user, const std::string& source, double t_s) {
    if (!source.empty()) {
      auto it = sources_.find(source);
      if (it != sources_.end() && stale(it->second, t_s)) {
        sources_.erase(it);
        it = sources_.end();
      }
      if (it != sources_.end() && t_s < it->second.until_s) {
        return Refusal{it->second.until_s - t_s, "too many failed logins from " + source};
      }
    }
    auto it = users_.find(user);
    if (it == users_.end()) return std::nullopt;
    UserRecord& u = it->second;
    if (stale(u, t_s)) forget_failures(u);
    const bool held_back =
        u.failed_from.count(source) > 0 || u.failed_from.size() >= cs::kMaxSourcesPerUser;
    if (t_s < u.until_s && held_back && !u.trusted.count(source)) {
      return Refusal{u.until_s - t_s, "too many failed logins for " + user};
    }
    return std::nullopt;
  }
  void failed(const std::string& user, const std::string& source, double t_s) {
    if (!source.empty()) {
      Record& r = sources_[source];
      if (stale(r, t_s)) r = Record{};
      count(r, t_s);
      bound(sources_);
    }
    UserRecord& u = users_[user];
    if (stale(u, t_s)) forget_failures(u);
    count(u, t_s);
    if (u.failed_from.size() < cs::kMaxSourcesPerUser) u.failed_from.insert(source);
    bound(users_);
  }
  void succeeded(const std::string& user, const std::string& source, double t_s) {
    sources_.erase(source);
    UserRecord& u = users_[user];
    u.last_s = std::max(u.last_s, t_s);  // kept over records of older failures
    u.failed_from.erase(source);
    if (u.trusted.size() < cs::kMaxSourcesPerUser) u.trusted.insert(source);
    bound(users_);
  }

 private:
  struct Record {
    std::size_t failures = 0;
    double last_s = 0;
    double until_s = 0;  // a CONNECT before this is refused
  };
  struct UserRecord : Record {
    std::set<std::string> failed_from;  // sources that failed for this user
    std::set<std::string> trusted;      // sources that logged in as this user
  };
  bool stale(const Record& r, double t_s) const {
    return r.failures > 0 && t_s > std::max(r.last_s, r.until_s) + limits_.backoff_max_s;
  }
  static void forget_failures(UserRecord& u) {
    static_cast<Record&>(u) = Record{};
    u.failed_from.clear();
  }
  void count(Record& r, double t_s) const {
    ++r.failures;
    r.last_s = t_s;
    const std::size_t free = std::max<std::size_t>(1, limits_.login_failures);
    if (r.failures < free || limits_.backoff_s <= 0) return;
    const double doubled =
        limits_.backoff_s *
        std::ldexp(1.0, static_cast<int>(std::min<std::size_t>(r.failures - free, 40)));
    r.until_s = t_s + std::min(doubled, limits_.backoff_max_s);
  }
  // Keeps a map within kMaxFailureRecords: the record whose last failure is oldest goes.
  template <class Map>
  static void bound(Map& m) {
    while (m.size() > cs::kMaxFailureRecords) {
      auto oldest = m.begin();
      for (auto it = m.begin(); it != m.end(); ++it) {
        if (it->second.last_s < oldest->second.last_s) oldest = it;
      }
      m.erase(oldest);
    }
  }
  const RcpServing& limits_;
  std::map<std::string, Record> sources_;
  std::map<std::string, UserRecord> users_;
};

}  // namespace rhr::core
