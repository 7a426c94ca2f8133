// The shared knowledge store on each backend: upload and download latency (p50, p99) of a
// typical skill (K = 6, 7-D), notification latency from commit to a subscriber in another
// process, and throughput under load (SQLite: 4 writers + 16 subscribers; PostgreSQL:
// 16 + 64). Peers, in the same run: a raw INSERT / SELECT of the same bytes through the
// database's own C API, a pipe between the same two processes, and as many raw writer
// processes. PostgreSQL runs when RHR_TEST_POSTGRES_URL names a server.
#if defined(RHR_BENCH_POSTGRES)
#include <libpq-fe.h>
#endif
#include <poll.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "bench_report.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/store.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using StoreFactory = std::function<std::shared_ptr<rhr::sdk::Store>()>;

double now_us() {
  return std::chrono::duration<double, std::micro>(Clock::now().time_since_epoch()).count();
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

// A typical learned skill: K = 6 Gaussians over a 7-D state (14-D joint), as skill_io
// writes it.
std::string typical_skill() {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  rhr::sdk::SkillModel m;
  m.method = "seds";
  const int d = 7, k = 6;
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
    m.stability_margins.push_back(-0.1);
  }
  m.metadata = {{"learner", "seds_gmm"}, {"demos", "7"}};
  return rhr::sdk::to_document(m);
}

rhr::sdk::Provenance provenance(int n) {
  rhr::sdk::Provenance p;
  p.taught_by = "operator";
  p.robot = "hoap3";
  p.demonstrations = n;
  p.figures = {{"rmse", "0.0125"}, {"certified", "true"}};
  return p;
}

pid_t spawn(const std::function<int()>& body) {
  std::fflush(stdout);
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  int code = 1;
  try {
    code = body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "store bench child: %s\n", e.what());
  }
  ::_exit(code);
}

// A connection from a forked child, tried three times: twenty processes connecting at
// once to a server on a loaded machine can meet its connect timeout.
std::shared_ptr<rhr::sdk::Store> connect_patiently(const StoreFactory& make) {
  for (int attempt = 1;; ++attempt) {
    try {
      return make();
    } catch (const std::exception& e) {
      if (attempt == 3) throw;
      std::fprintf(stderr, "store bench child: %s; trying again\n", e.what());
      std::this_thread::sleep_for(std::chrono::milliseconds(500 * attempt));
    }
  }
}

int wait_for(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

bool read_exact(int fd, void* buf, std::size_t n) {
  auto* p = static_cast<char*>(buf);
  while (n > 0) {
    const ssize_t r = ::read(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

void write_exact(int fd, const void* buf, std::size_t n) {
  ssize_t r = ::write(fd, buf, n);
  (void)r;
}

// A peer: the same bytes through the database's own API, without the store around them.
struct RawPeer {
  std::function<void(int n)> insert;                 // one row, in its own transaction
  std::function<void(int n)> select;                 // that row back
  std::function<std::function<void(int)>()> writer;  // a fresh connection's insert, after fork
};

// Upload and download latency, each beside the peer's.
// `suffix` tells runs apart (validation off); downloads are measured only without one.
void latency(const std::string& name, const std::string& suffix, rhr::sdk::Store& store,
             const RawPeer& peer, const std::string& doc, int n) {
  store.put_object({"bench_spoon", "spoon", {{"colour", "silver"}}});
  std::vector<double> up, raw_up, down, raw_down;
  std::vector<std::int64_t> versions;
  for (int i = 0; i < n; ++i) {
    // Interleaved, so that drift of the machine hits both alike.
    double t = now_us();
    versions.push_back(store.upload_skill("bench_spoon", "feed", doc, provenance(i)));
    up.push_back(now_us() - t);
    t = now_us();
    peer.insert(i);
    raw_up.push_back(now_us() - t);
  }
  for (int i = 0; i < n; ++i) {
    double t = now_us();
    const auto got =
        store.download_skill("bench_spoon", "feed", versions[static_cast<std::size_t>(i)]);
    down.push_back(now_us() - t);
    if (!got || got->document.size() != doc.size()) throw std::runtime_error("download mismatch");
    t = now_us();
    peer.select(i);
    raw_down.push_back(now_us() - t);
  }
  const std::string raw = name == "sqlite" ? "raw sqlite3 INSERT/SELECT of the same bytes"
                                           : "raw libpq INSERT/SELECT of the same bytes";
  for (double p : {0.5, 0.99}) {
    const std::string q = p == 0.5 ? "p50" : "p99";
    rhr::bench::emit("store_" + name, "upload_latency_" + q + suffix, percentile(up, p), "us", raw,
                     percentile(raw_up, p));
    if (!suffix.empty()) continue;
    rhr::bench::emit("store_" + name, "download_latency_" + q, percentile(down, p), "us", raw,
                     percentile(raw_down, p));
  }
}

// Commit -> callback in another process, beside a pipe between the same two processes.
void notification_latency(const std::string& name, const StoreFactory& make, rhr::sdk::Store& store,
                          const std::string& doc, int n) {
  store.put_object({"bench_notify", "notify", {}});
  int to_parent[2], to_child[2];
  if (::pipe(to_parent) != 0 || ::pipe(to_child) != 0) throw std::runtime_error("pipe");
  const pid_t child = spawn([&] {
    ::close(to_parent[0]);
    ::close(to_child[1]);
    auto mine = make();
    mine->subscribe([&](const rhr::sdk::StoreEvent& e) {
      if (e.object_id != "bench_notify") return;
      const double t = now_us();
      write_exact(to_parent[1], &t, sizeof t);
    });
    const double ready = 0;
    write_exact(to_parent[1], &ready, sizeof ready);
    // Poll as a busy subscriber would; stop when the parent closes its end.
    for (;;) {
      mine->poll_notifications();
      pollfd p{to_child[0], POLLIN, 0};
      if (::poll(&p, 1, 0) > 0) {
        double t = 0;
        if (!read_exact(to_child[0], &t, sizeof t)) break;
        const double back = now_us();
        write_exact(to_parent[1], &back, sizeof back);  // the pipe peer: parent -> child
        continue;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
    return 0;
  });
  ::close(to_parent[1]);
  ::close(to_child[0]);
  double t = 0;
  read_exact(to_parent[0], &t, sizeof t);  // subscribed
  std::vector<double> ours, pipe_peer;
  for (int i = 0; i < n; ++i) {
    store.upload_skill("bench_notify", "feed", doc, provenance(i));
    const double committed = now_us();
    double heard = 0;
    if (!read_exact(to_parent[0], &heard, sizeof heard)) break;
    ours.push_back(std::max(0.0, heard - committed));
    const double sent = now_us();
    write_exact(to_child[1], &sent, sizeof sent);
    double received = 0;
    if (!read_exact(to_parent[0], &received, sizeof received)) break;
    pipe_peer.push_back(received - sent);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::close(to_child[1]);
  wait_for(child);
  ::close(to_parent[0]);
  for (double p : {0.5, 0.99}) {
    rhr::bench::emit("store_" + name,
                     std::string("notification_latency_") + (p == 0.5 ? "p50" : "p99"),
                     percentile(ours, p), "us", "pipe between the same processes, polled alike",
                     percentile(pipe_peer, p));
  }
}

// `writers` processes upload to two shared skills for `seconds` while `readers`
// subscribed processes count versions; beside as many processes doing raw inserts.
void load(const std::string& name, const StoreFactory& make, const RawPeer& peer,
          const std::string& doc, int writers, int readers, double seconds) {
  const std::string object_id = "bench_load_" + std::to_string(::getpid());
  make()->put_object({object_id, "load", {}});
  int ready[2], counts[2], done[2];
  if (::pipe(ready) != 0 || ::pipe(counts) != 0 || ::pipe(done) != 0)
    throw std::runtime_error("pipe");
  std::vector<pid_t> reader_pids;
  for (int r = 0; r < readers; ++r) {
    reader_pids.push_back(spawn([&] {
      std::shared_ptr<rhr::sdk::Store> mine;
      try {
        mine = connect_patiently(make);
      } catch (...) {
        const char failed = 'x';  // the parent waits for every reader: say it will not come
        write_exact(ready[1], &failed, 1);
        throw;
      }
      std::map<std::pair<std::string, std::int64_t>, int> seen;
      mine->subscribe([&](const rhr::sdk::StoreEvent& e) {
        if (e.object_id == object_id) ++seen[{e.task, e.version}];
      });
      const char c = 'r';
      write_exact(ready[1], &c, 1);
      long expected = -1;
      const auto limit = Clock::now() + std::chrono::seconds(60);
      while (Clock::now() < limit) {
        mine->poll_notifications();
        if (expected < 0) {
          pollfd p{done[0], POLLIN, 0};
          if (::poll(&p, 1, 0) > 0) read_exact(done[0], &expected, sizeof expected);
        }
        if (expected >= 0 && static_cast<long>(seen.size()) >= expected) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(3));
      }
      const long got = static_cast<long>(seen.size());
      write_exact(counts[1], &got, sizeof got);
      return 0;
    }));
  }
  for (int r = 0; r < readers; ++r) {
    char c = 'x';
    if (!read_exact(ready[0], &c, 1) || c != 'r') {
      for (const pid_t pid : reader_pids) ::kill(pid, SIGKILL);
      for (const pid_t pid : reader_pids) wait_for(pid);
      throw std::runtime_error(name + ": a subscriber of the load phase could not connect");
    }
  }
  const auto run_writers = [&](bool raw) {
    int report[2];
    if (::pipe(report) != 0) throw std::runtime_error("pipe");
    std::vector<pid_t> pids;
    const auto start = Clock::now() + std::chrono::milliseconds(200);
    for (int w = 0; w < writers; ++w) {
      pids.push_back(spawn([&, w] {
        ::close(report[0]);
        std::shared_ptr<rhr::sdk::Store> mine;
        std::function<void(int)> insert;
        if (raw) {
          insert = peer.writer();
        } else {
          mine = connect_patiently(make);
        }
        std::this_thread::sleep_until(start);
        const auto end = start + std::chrono::duration<double>(seconds);
        long n = 0;
        while (Clock::now() < end) {
          if (raw) {
            insert(w * 1000000 + static_cast<int>(n));
          } else {
            mine->upload_skill(object_id, n % 2 ? "place" : "pour", doc, provenance(w));
          }
          ++n;
        }
        write_exact(report[1], &n, sizeof n);
        return 0;
      }));
    }
    ::close(report[1]);
    long total = 0, n = 0;
    while (read_exact(report[0], &n, sizeof n)) total += n;
    ::close(report[0]);
    for (pid_t p : pids) wait_for(p);
    return static_cast<double>(total) / seconds;
  };
  const double ours = run_writers(false);
  const double raw = run_writers(true);
  long uploads = static_cast<long>(make()->skill_versions(object_id, "place").size() +
                                   make()->skill_versions(object_id, "pour").size());
  for (int r = 0; r < readers; ++r) write_exact(done[1], &uploads, sizeof uploads);
  long missed = 0;
  for (int r = 0; r < readers; ++r) {
    long got = 0;
    read_exact(counts[0], &got, sizeof got);
    missed += uploads - got;
  }
  for (pid_t p : reader_pids) wait_for(p);
  const std::string shape = std::to_string(writers) + "w_" + std::to_string(readers) + "r";
  rhr::bench::emit("store_" + name, "load_uploads_per_s_" + shape, ours, "1/s",
                   "as many processes doing raw INSERTs of the same bytes", raw);
  rhr::bench::emit("store_" + name, "load_missed_notifications_" + shape,
                   static_cast<double>(missed), "count", "", 0);
}

// --- SQLite peer --------------------------------------------------------------------

std::function<void(int)> sqlite_inserter(const std::string& file, const std::string& doc) {
  sqlite3* db = nullptr;
  sqlite3_open(file.c_str(), &db);
  sqlite3_busy_timeout(db, 30000);
  sqlite3_exec(db,
               "PRAGMA journal_mode=WAL; PRAGMA synchronous=FULL; CREATE TABLE IF NOT EXISTS "
               "peer (n INTEGER PRIMARY KEY, doc BLOB)",
               nullptr, nullptr, nullptr);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, "INSERT OR REPLACE INTO peer (n, doc) VALUES (?1, ?2)", -1, &s, nullptr);
  return [db, s, doc](int n) {
    sqlite3_exec(db, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr);
    sqlite3_bind_int(s, 1, n);
    sqlite3_bind_blob(s, 2, doc.data(), static_cast<int>(doc.size()), SQLITE_STATIC);
    sqlite3_step(s);
    sqlite3_reset(s);
    sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
  };
}

RawPeer sqlite_peer(const std::string& file, const std::string& doc) {
  RawPeer p;
  p.insert = sqlite_inserter(file, doc);
  sqlite3* db = nullptr;
  sqlite3_open(file.c_str(), &db);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, "SELECT doc FROM peer WHERE n = ?1", -1, &s, nullptr);
  p.select = [s](int n) {
    sqlite3_bind_int(s, 1, n);
    if (sqlite3_step(s) == SQLITE_ROW) {
      volatile int bytes = sqlite3_column_bytes(s, 0);
      (void)bytes;
    }
    sqlite3_reset(s);
  };
  p.writer = [file, doc] { return sqlite_inserter(file, doc); };
  return p;
}

#if defined(RHR_BENCH_POSTGRES)
// --- PostgreSQL peer ----------------------------------------------------------------

std::function<void(int)> pg_inserter(const std::string& url, const std::string& doc) {
  PGconn* c = PQconnectdb(url.c_str());
  PQclear(PQexec(c, "SET client_min_messages TO warning"));
  PQclear(
      PQexec(c, "CREATE TABLE IF NOT EXISTS rhr_bench_peer (n INTEGER PRIMARY KEY, doc BYTEA)"));
  PQclear(PQprepare(c, "ins",
                    "INSERT INTO rhr_bench_peer (n, doc) VALUES ($1::int, $2) ON CONFLICT (n) DO "
                    "UPDATE SET doc = excluded.doc",
                    2, nullptr));
  return [c, doc](int n) {
    const std::string num = std::to_string(n);
    const char* values[] = {num.c_str(), doc.data()};
    const int lengths[] = {static_cast<int>(num.size()), static_cast<int>(doc.size())};
    const int formats[] = {0, 1};
    PQclear(PQexec(c, "BEGIN"));
    PQclear(PQexecPrepared(c, "ins", 2, values, lengths, formats, 0));
    PQclear(PQexec(c, "COMMIT"));
  };
}

RawPeer pg_peer(const std::string& url, const std::string& doc) {
  RawPeer p;
  p.insert = pg_inserter(url, doc);
  PGconn* c = PQconnectdb(url.c_str());
  PQclear(PQprepare(c, "sel", "SELECT doc FROM rhr_bench_peer WHERE n = $1::int", 1, nullptr));
  p.select = [c](int n) {
    const std::string num = std::to_string(n);
    const char* values[] = {num.c_str()};
    PGresult* r = PQexecPrepared(c, "sel", 1, values, nullptr, nullptr, 0);
    if (PQntuples(r) == 1) {
      std::size_t len = 0;
      unsigned char* b =
          PQunescapeBytea(reinterpret_cast<const unsigned char*>(PQgetvalue(r, 0, 0)), &len);
      PQfreemem(b);
    }
    PQclear(r);
  };
  p.writer = [url, doc] { return pg_inserter(url, doc); };
  return p;
}
#endif

// The load lasts 30 s per backend (and as long again for the raw peer);
// RHR_BENCH_LOAD_S shortens it for a quick look.
double load_seconds() {
  const char* v = std::getenv("RHR_BENCH_LOAD_S");
  const double s = v ? std::atof(v) : 30.0;
  return s > 0 ? s : 30.0;
}

}  // namespace

int main() {
  spdlog::set_level(spdlog::level::warn);
  rhr::core::SearchPath path;
  path.add(RHR_PLUGIN_DIR, "bench");
  auto loader = std::make_shared<rhr::core::PluginLoader>(rhr::core::PluginCatalog::discover(path));
  const auto factory = [loader](const std::string& plugin, rhr::sdk::Params p) -> StoreFactory {
    return [loader, plugin, p]() mutable {
      auto handle = std::make_shared<rhr::core::ComponentHandle>(
          loader->create(plugin, rhr::sdk::Kind::Store));
      rhr::sdk::Params q = p;
      q.apply_defaults(handle->info().parameters);
      rhr::sdk::ComponentContext ctx;
      ctx.role = "bench";
      ctx.name = plugin;
      ctx.logger = spdlog::default_logger();
      (*handle)->configure(ctx, q);
      return std::shared_ptr<rhr::sdk::Store>(handle, handle->as<rhr::sdk::Store>());
    };
  };
  const std::string doc = typical_skill();
  std::fprintf(stderr, "store bench: a typical skill document is %zu bytes\n", doc.size());

  const auto dir =
      std::filesystem::temp_directory_path() / ("rhr_store_bench_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    rhr::sdk::Params p;
    p.set("path", (dir / "bench.sqlite").string());
    p.set("busy_timeout_ms", std::int64_t{60000});
    const StoreFactory make = factory("sqlite", p);
    auto store = make();
    const RawPeer peer = sqlite_peer((dir / "peer.sqlite").string(), doc);
    latency("sqlite", "", *store, peer, doc, 120);
    // The same without skill validation: what the store itself costs.
    rhr::sdk::Params q = p;
    q.set("validate_documents", false);
    latency("sqlite", "_unvalidated", *factory("sqlite", q)(), peer, doc, 60);
    notification_latency("sqlite", make, *store, doc, 60);
    load("sqlite", make, peer, doc, 4, 16, load_seconds());
  }
  std::filesystem::remove_all(dir);

#if defined(RHR_BENCH_POSTGRES)
  const char* url = std::getenv("RHR_TEST_POSTGRES_URL");
  if (!url || !*url) {
    std::fprintf(stderr, "store bench: RHR_TEST_POSTGRES_URL is not set; postgres skipped\n");
    return 0;
  }
  rhr::sdk::Params p;
  p.set("url", std::string(url));
  p.set("schema", "bench_" + std::to_string(::getpid()));
  const StoreFactory make = factory("postgres", p);
  std::shared_ptr<rhr::sdk::Store> store;
  try {
    store = make();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "store bench: postgres skipped: %s\n", e.what());
    return 0;
  }
  const RawPeer peer = pg_peer(url, doc);
  latency("postgres", "", *store, peer, doc, 120);
  rhr::sdk::Params q = p;
  q.set("validate_documents", false);
  latency("postgres", "_unvalidated", *factory("postgres", q)(), peer, doc, 60);
  notification_latency("postgres", make, *store, doc, 60);
  load("postgres", make, peer, doc, 16, 64, load_seconds());
  PGconn* c = PQconnectdb(url);
  PQclear(PQexec(c, "SET client_min_messages TO warning"));
  PQclear(PQexec(c, ("DROP SCHEMA IF EXISTS bench_" + std::to_string(::getpid()) +
                     " CASCADE; DROP TABLE IF EXISTS rhr_bench_peer")
                        .c_str()));
  PQfinish(c);
#else
  std::fprintf(stderr, "store bench: built without libpq; postgres skipped\n");
#endif
  return 0;
}
