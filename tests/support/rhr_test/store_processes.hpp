#pragma once
// Multi-process checks shared by the store backends' tests: real skill documents, child
// processes that write or subscribe through their own store instance and report over
// pipes, a SIGKILL in the middle of uploads, and a load of writers and subscribers.
// Children never return into GoogleTest: they _exit.

#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/store.hpp"

namespace rhr_test {

/// A valid skill document of `k` Gaussians over a `d`-D state (2d-D joint), varied by
/// `seed`; `note` goes into its metadata (and may make it as large as wanted).
inline std::string skill_document(int k, int d, unsigned seed, const std::string& note = "") {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  rhr::sdk::SkillModel m;
  m.method = "seds";
  for (int i = 0; i < d; ++i) m.state_names.push_back("q" + std::to_string(i));
  m.frame = "target";
  m.target = Eigen::VectorXd::Zero(d);
  m.priors = Eigen::VectorXd::Constant(k, 1.0 / k);
  for (int c = 0; c < k; ++c) {
    Eigen::VectorXd mean(2 * d);
    for (int i = 0; i < 2 * d; ++i) mean[i] = u(rng);
    m.means.push_back(mean);
    Eigen::MatrixXd a(2 * d, 2 * d);
    for (int i = 0; i < 2 * d; ++i)
      for (int j = 0; j < 2 * d; ++j) a(i, j) = u(rng);
    m.covariances.push_back(a * a.transpose() + Eigen::MatrixXd::Identity(2 * d, 2 * d));
    m.stability_margins.push_back(-0.1 - 0.01 * c);
  }
  m.metadata["learner"] = "seds_gmm";
  if (!note.empty()) m.metadata["note"] = note;
  return rhr::sdk::to_document(m);
}

/// Makes a configured store of the backend under test, in whichever process calls it.
using StoreFactory = std::function<std::shared_ptr<rhr::sdk::Store>()>;

/// A pipe a child writes lines to and the parent reads.
struct Pipe {
  int read_fd = -1, write_fd = -1;
  std::string pending;  // read by wait_for_data(), not yet returned by lines()
  Pipe() {
    int fds[2];
    if (::pipe(fds) == 0) {
      read_fd = fds[0];
      write_fd = fds[1];
    }
  }
  ~Pipe() {
    close_read();
    close_write();
  }
  Pipe(const Pipe&) = delete;
  Pipe& operator=(const Pipe&) = delete;
  void close_read() {
    if (read_fd >= 0) ::close(read_fd);
    read_fd = -1;
  }
  void close_write() {
    if (write_fd >= 0) ::close(write_fd);
    write_fd = -1;
  }
  // One write per line: a line shorter than PIPE_BUF arrives whole.
  void send(const std::string& line) const {
    const std::string text = line + "\n";
    ssize_t n = ::write(write_fd, text.data(), text.size());
    (void)n;
  }
  // Waits up to `timeout_ms` for something to read, and keeps it for lines().
  bool wait_for_data(int timeout_ms) {
    pollfd p{read_fd, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return false;
    char buf[512];
    const ssize_t n = ::read(read_fd, buf, sizeof buf);
    if (n <= 0) return false;
    pending.append(buf, static_cast<std::size_t>(n));
    return true;
  }
  // Everything until every writer closed its end.
  std::vector<std::string> lines() const {
    std::string all = pending;
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(read_fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      all.append(buf, static_cast<std::size_t>(n));
    }
    std::vector<std::string> out;
    std::istringstream in(all);
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
  }
  // One line, waiting at most `timeout`; empty on timeout or end.
  std::string line(std::chrono::milliseconds timeout) const {
    std::string out;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    char c;
    while (std::chrono::steady_clock::now() < deadline) {
      pollfd p{read_fd, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      if (::read(read_fd, &c, 1) != 1) break;
      if (c == '\n') return out;
      out += c;
    }
    return out;
  }
};

/// Runs `body` in a child process, which exits with its return value (1 on an exception,
/// whose message goes to stderr).
inline pid_t spawn(const std::function<int()>& body) {
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  int code = 1;
  try {
    code = body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "child %d: %s\n", static_cast<int>(::getpid()), e.what());
  }
  std::fflush(stderr);
  ::_exit(code);
}

/// The child's exit code; 128 + signal when a signal ended it.
inline int wait_for(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

inline rhr::sdk::Provenance provenance_of(const std::string& writer, int n) {
  rhr::sdk::Provenance p;
  p.taught_by = writer;
  p.robot = "hoap3";
  p.demonstrations = n;
  p.figures = {{"rmse", "0.01"}, {"upload", std::to_string(n)}, {"writer", writer}};
  return p;
}

/// Writers upload to one skill while a child is killed with SIGKILL mid-way, several
/// times; then: versions run 1..latest with no gap, every version a writer saw committed
/// is there, and every stored version is whole (document, provenance, figures, event).
/// `document(writer, n)` gives the document a writer uploads n-th.
inline void kill_writers_mid_upload(
    const StoreFactory& make, const std::string& object_id,
    const std::function<std::string(const std::string&, int)>& document, int rounds = 3) {
  auto store = make();
  rhr::sdk::ObjectRecord o{object_id, "killed writers' object", {{"test", "sigkill"}}};
  store->put_object(o);
  const std::string task = "feed";
  // writer name -> (n -> version), as the writers reported them after commit.
  std::map<std::string, std::map<int, std::int64_t>> committed;
  std::mt19937 rng(7);
  for (int round = 0; round < rounds; ++round) {
    Pipe report;
    std::vector<pid_t> pids;
    std::vector<std::string> names;
    for (int w = 0; w < 2; ++w) {
      const std::string name = "r" + std::to_string(round) + "w" + std::to_string(w);
      names.push_back(name);
      pids.push_back(spawn([&, name] {
        report.close_read();
        auto mine = make();
        for (int n = 0;; ++n) {
          const auto v =
              mine->upload_skill(object_id, task, document(name, n), provenance_of(name, n));
          report.send(name + " " + std::to_string(n) + " " + std::to_string(v));
        }
        return 0;
      }));
    }
    report.close_write();
    // Kill mid-way: after the first commit (a loaded machine may take a while to get there).
    EXPECT_TRUE(report.wait_for_data(60000)) << "no writer committed within 60 s";
    std::this_thread::sleep_for(std::chrono::milliseconds(50 + rng() % 200));
    ::kill(pids[0], SIGKILL);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ::kill(pids[1], SIGKILL);
    EXPECT_EQ(wait_for(pids[0]), 128 + SIGKILL);
    EXPECT_EQ(wait_for(pids[1]), 128 + SIGKILL);
    for (const auto& l : report.lines()) {
      std::istringstream in(l);
      std::string name;
      int n = -1;
      std::int64_t v = 0;
      if (in >> name >> n >> v) committed[name][n] = v;
    }
  }
  std::size_t reported = 0;
  for (const auto& w : committed) reported += w.second.size();
  ASSERT_GT(reported, 0u) << "the writers committed nothing before being killed";
  std::printf("%d rounds of 2 writers killed with SIGKILL after %zu reported commits\n", rounds,
              reported);

  auto check = make();
  const auto versions = check->skill_versions(object_id, task);
  ASSERT_FALSE(versions.empty());
  for (std::size_t i = 0; i < versions.size(); ++i) {
    ASSERT_EQ(versions[i], static_cast<std::int64_t>(i + 1)) << "a gap or a repeat in versions";
  }
  EXPECT_GE(versions.size(), reported) << "a committed version is missing";
  std::set<std::int64_t> seen;
  for (const auto& [name, uploads] : committed) {
    for (const auto& [n, v] : uploads) {
      EXPECT_TRUE(seen.insert(v).second) << "version " << v << " reported twice";
      const auto got = check->download_skill(object_id, task, v);
      ASSERT_TRUE(got.has_value())
          << name << " #" << n << " committed version " << v << " but the store does not have it";
      EXPECT_EQ(got->provenance.taught_by, name);
      EXPECT_EQ(got->provenance.demonstrations, n);
    }
  }
  // Whole versions only: each document is exactly what its writer sent, with all figures.
  for (const auto v : versions) {
    const auto got = check->download_skill(object_id, task, v);
    ASSERT_TRUE(got.has_value());
    EXPECT_TRUE(got->document ==
                document(got->provenance.taught_by, got->provenance.demonstrations))
        << "version " << v << " is not the document its writer uploaded";
    EXPECT_EQ(got->provenance.figures,
              provenance_of(got->provenance.taught_by, got->provenance.demonstrations).figures)
        << "version " << v;
  }
  std::size_t events = 0;
  for (const auto& e : check->events_since(0)) {
    if (e.object_id == object_id) ++events;
  }
  EXPECT_EQ(events, versions.size()) << "one event per stored version";
  // The store is usable after the kills: no lock left behind.
  EXPECT_EQ(check->upload_skill(object_id, task, document("after", 0), provenance_of("after", 0)),
            static_cast<std::int64_t>(versions.size() + 1));
}

/// A child imports one object with `versions` versions of large documents, a receipt and
/// a behaviour through Store::import_contents(), and is killed with SIGKILL after a random
/// delay (the last round: after its commit), `rounds` times. Then each round's records are
/// all there or none of them is: the object, every version (whole), its event, the
/// receipt and the behaviour. Prints how many rounds were cut off before the commit.
inline void kill_importer_mid_import(const StoreFactory& make, const std::string& prefix,
                                     int rounds = 4, int versions = 32) {
  std::mt19937 rng(11);
  int cut = 0, whole = 0;
  for (int round = 0; round < rounds; ++round) {
    const std::string id = prefix + "_r" + std::to_string(round);
    rhr::sdk::StoreContents c;
    c.objects = {{id, "imported object", {{"round", std::to_string(round)}}}};
    for (int v = 1; v <= versions; ++v) {
      c.versions.push_back(
          {id, "feed", v,
           id + "#" + std::to_string(v) + std::string(512 * 1024, static_cast<char>('a' + v % 26)),
           provenance_of(id, v), 1600000000.0 + v});
    }
    c.acknowledgements = {{"moon", id, "feed", versions, 1700000000.0}};
    c.behaviours = {{id + "_behaviour", "goal", {{id, "feed"}}}};
    Pipe report;
    const pid_t pid = spawn([&] {
      report.close_read();
      auto mine = make();
      report.send("importing");
      mine->import_contents(c);
      report.send("committed");
      ::pause();
      return 0;
    });
    report.close_write();
    EXPECT_EQ(report.line(std::chrono::seconds(60)), "importing");
    if (round + 1 < rounds) {
      std::this_thread::sleep_for(std::chrono::milliseconds(rng() % 60));
    } else {
      // The last one is killed after its commit.
      EXPECT_EQ(report.line(std::chrono::seconds(60)), "committed");
    }
    ::kill(pid, SIGKILL);
    EXPECT_EQ(wait_for(pid), 128 + SIGKILL);
    bool reported = round + 1 == rounds;
    for (const auto& l : report.lines()) reported = reported || l == "committed";

    auto check = make();
    const bool there = check->get_object(id).has_value();
    const auto stored = check->skill_versions(id, "feed");
    std::size_t events = 0;
    for (const auto& e : check->events_since(0)) events += e.object_id == id ? 1 : 0;
    EXPECT_TRUE(there || !reported) << "round " << round << ": committed but not there";
    if (!there) {
      EXPECT_TRUE(stored.empty()) << "round " << round << ": versions without their object";
      EXPECT_EQ(events, 0u) << "round " << round;
      EXPECT_FALSE(check->get_behaviour(id + "_behaviour").has_value()) << "round " << round;
      EXPECT_TRUE(check->acknowledgements(id, "feed").empty()) << "round " << round;
      ++cut;
      continue;
    }
    ++whole;
    ASSERT_EQ(stored.size(), static_cast<std::size_t>(versions)) << "round " << round;
    EXPECT_EQ(events, stored.size()) << "round " << round << ": one event per version";
    for (const auto& r : c.versions) {
      const auto got = check->download_skill(id, "feed", r.version);
      ASSERT_TRUE(got.has_value());
      EXPECT_TRUE(got->document == r.document) << "round " << round << " version " << r.version;
      EXPECT_EQ(got->provenance.figures, r.provenance.figures);
    }
    EXPECT_EQ(check->acknowledgements(id, "feed").size(), 1u) << "round " << round;
    EXPECT_TRUE(check->get_behaviour(id + "_behaviour").has_value()) << "round " << round;
  }
  std::printf("%d imports killed with SIGKILL: %d left nothing, %d were whole\n", rounds, cut,
              whole);
}

/// What a load run found.
struct LoadFigures {
  std::size_t uploads = 0;
  double seconds = 0;
};

/// `writers` processes upload to two shared skills for `seconds` while `readers`
/// processes, subscribed before the first upload, count what they are notified of. Checks:
/// every upload got a distinct version, versions run 1..N per skill, each version holds
/// what its writer sent (no lost update), and every subscriber saw every version once.
inline void load(const StoreFactory& make, const std::string& prefix, int writers, int readers,
                 double seconds, LoadFigures& figures) {
  const std::string object_id = prefix + "_shared";
  const std::vector<std::string> tasks = {"place", "pour"};
  {
    auto store = make();
    store->put_object({object_id, "load test object", {{"test", "load"}}});
  }
  const std::string document = skill_document(6, 7, 1);

  // `go` starts the writers all at once by closing; each subscriber has its own pipes for
  // the expected count and for its result.
  Pipe ready, go;
  std::vector<std::unique_ptr<Pipe>> reader_results, reader_controls;
  std::vector<pid_t> reader_pids, writer_pids;
  for (int r = 0; r < readers; ++r) {
    reader_results.push_back(std::make_unique<Pipe>());
    reader_controls.push_back(std::make_unique<Pipe>());
    Pipe& out = *reader_results.back();
    Pipe& done = *reader_controls.back();
    reader_pids.push_back(spawn([&, r] {
      ready.close_read();
      done.close_write();
      go.close_write();  // else the writers' start signal would wait for this process
      auto store = make();
      // (task, version) -> times seen
      std::map<std::pair<std::string, std::int64_t>, int> seen;
      store->subscribe([&](const rhr::sdk::StoreEvent& e) {
        if (e.object_id == object_id) ++seen[{e.task, e.version}];
      });
      ready.send("ready " + std::to_string(r));
      // Poll until the parent says how many to expect, then until that many arrived.
      long expected = -1;
      const auto limit = std::chrono::steady_clock::now() + std::chrono::seconds(120);
      while (std::chrono::steady_clock::now() < limit) {
        store->poll_notifications();
        if (expected < 0) {
          pollfd p{done.read_fd, POLLIN, 0};
          if (::poll(&p, 1, 0) > 0) {
            std::string l = done.line(std::chrono::milliseconds(1000));
            expected = std::atol(l.c_str());
          }
        } else if (static_cast<long>(seen.size()) >= expected) {
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(3));
      }
      int duplicates = 0;
      for (const auto& s : seen) duplicates += s.second - 1;
      out.send(std::to_string(seen.size()) + " " + std::to_string(duplicates));
      return 0;
    }));
    out.close_write();
    done.close_read();
  }
  ready.close_write();
  for (int r = 0; r < readers; ++r) {
    const std::string l = ready.line(std::chrono::milliseconds(60000));
    if (l.rfind("ready", 0) != 0) {
      ADD_FAILURE() << "subscriber " << r << " did not get ready";
      break;
    }
  }

  Pipe report;
  for (int w = 0; w < writers; ++w) {
    writer_pids.push_back(spawn([&, w] {
      report.close_read();
      go.close_write();
      auto store = make();
      const std::string name = "w" + std::to_string(w);
      (void)go.line(std::chrono::milliseconds(60000));
      const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
      for (int n = 0; std::chrono::steady_clock::now() < end; ++n) {
        const std::string& task = tasks[static_cast<std::size_t>(n) % tasks.size()];
        const auto v = store->upload_skill(object_id, task, document, provenance_of(name, n));
        report.send(name + " " + std::to_string(n) + " " + task + " " + std::to_string(v));
      }
      return 0;
    }));
  }
  report.close_write();
  go.close_read();
  const auto t0 = std::chrono::steady_clock::now();
  go.close_write();
  const auto lines = report.lines();
  for (const pid_t p : writer_pids) EXPECT_EQ(wait_for(p), 0) << "a writer failed";
  figures.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // (task, version) -> (writer, n)
  std::map<std::pair<std::string, std::int64_t>, std::pair<std::string, int>> by_version;
  for (const auto& l : lines) {
    std::istringstream in(l);
    std::string name, task;
    int n = -1;
    std::int64_t v = 0;
    if (!(in >> name >> n >> task >> v)) continue;
    const bool fresh = by_version.emplace(std::make_pair(task, v), std::make_pair(name, n)).second;
    EXPECT_TRUE(fresh) << task << " version " << v << " was given to two uploads";
  }
  figures.uploads = by_version.size();
  EXPECT_GT(figures.uploads, 0u);

  // Tell the subscribers how many versions there are, and collect their counts.
  for (auto& control : reader_controls) control->send(std::to_string(by_version.size()));
  for (int r = 0; r < readers; ++r) {
    const pid_t p = reader_pids[static_cast<std::size_t>(r)];
    EXPECT_EQ(wait_for(p), 0) << "subscriber " << r << " failed";
    const auto result = reader_results[static_cast<std::size_t>(r)]->lines();
    ASSERT_EQ(result.size(), 1u) << "subscriber " << r << " reported nothing";
    std::istringstream in(result[0]);
    std::size_t count = 0;
    int duplicates = -1;
    in >> count >> duplicates;
    EXPECT_EQ(count, by_version.size()) << "subscriber " << r << " missed versions";
    EXPECT_EQ(duplicates, 0) << "subscriber " << r << " was notified twice of a version";
  }

  auto store = make();
  for (const auto& task : tasks) {
    const auto versions = store->skill_versions(object_id, task);
    std::size_t reported = 0;
    for (const auto& entry : by_version) reported += entry.first.first == task;
    ASSERT_EQ(versions.size(), reported) << task << ": stored versions vs committed uploads";
    for (std::size_t i = 0; i < versions.size(); ++i) {
      ASSERT_EQ(versions[i], static_cast<std::int64_t>(i + 1)) << task << ": a gap or a repeat";
    }
  }
  // No lost update: each version holds the upload that was told it got that version.
  for (const auto& [key, who] : by_version) {
    const auto got = store->download_skill(object_id, key.first, key.second);
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(got->provenance.taught_by, who.first) << key.first << " v" << key.second;
    EXPECT_EQ(got->provenance.demonstrations, who.second) << key.first << " v" << key.second;
  }
}

}  // namespace rhr_test
