// postgres: the shared knowledge store in a PostgreSQL schema, for a fleet of robots on
// several hosts. Every value goes through a parameter of a prepared statement (documents
// as binary bytea). Versions come from an upsert on the skill's head row, whose lock
// orders concurrent uploads of one skill; event sequences from a one-row counter taken
// last, so they become visible in commit order.
//
// Notifications: each commit sends NOTIFY on the store's channel; a second connection
// LISTENs once someone subscribes. NOTIFY is not replayed, so it only says "look": what a
// subscriber receives always comes from the events table, after the last sequence it saw,
// and a periodic catch-up covers a lost listening connection. See README.md.

#include <libpq-fe.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <regex>
#include <string>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include "postgres_schema.hpp"
#include "rhr/sdk/plugin.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/store.hpp"

namespace rhr::plugins::postgres_store {

namespace {

using sdk::Acknowledgement;
using sdk::Behaviour;
using sdk::ObjectRecord;
using sdk::ParamSpec;
using sdk::Provenance;
using sdk::SkillRecord;
using sdk::StoreError;
using sdk::StoreEvent;
using Clock = std::chrono::steady_clock;

double now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// A failed statement, with its SQLSTATE so that writers can retry deadlocks.
class PgError : public StoreError {
 public:
  PgError(const std::string& message, std::string sqlstate)
      : StoreError(message), sqlstate_(std::move(sqlstate)) {}
  bool retryable() const { return sqlstate_ == "40001" || sqlstate_ == "40P01"; }

 private:
  std::string sqlstate_;
};

// The conninfo or URL without its password, for messages.
std::string redact(const std::string& url) {
  static const std::regex uri_password(R"(^([a-z]+://[^:/@]*):[^@]*@)");
  static const std::regex kv_password(R"((password\s*=\s*)('[^']*'|\S+))");
  std::string out = std::regex_replace(url, uri_password, "$1:***@");
  return std::regex_replace(out, kv_password, "$1***");
}

std::string format_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Statement parameters: texts, or binary bytes for bytea.
class Args {
 public:
  Args& text(std::string v) {
    values_.push_back(std::move(v));
    binary_.push_back(0);
    return *this;
  }
  Args& text(std::int64_t v) { return text(std::to_string(v)); }
  Args& text(double v) { return text(format_double(v)); }
  Args& bytes(const std::string& v) {
    values_.push_back(v);
    binary_.push_back(1);
    return *this;
  }
  int size() const { return static_cast<int>(values_.size()); }
  std::vector<const char*> pointers() const {
    std::vector<const char*> p;
    for (const auto& v : values_) p.push_back(v.data());
    return p;
  }
  std::vector<int> lengths() const {
    std::vector<int> n;
    for (const auto& v : values_) n.push_back(static_cast<int>(v.size()));
    return n;
  }
  const std::vector<int>& formats() const { return binary_; }

 private:
  std::vector<std::string> values_;
  std::vector<int> binary_;
};

class Result {
 public:
  explicit Result(PGresult* r) : r_(r) {}
  Result(Result&& o) noexcept : r_(o.r_) { o.r_ = nullptr; }
  Result& operator=(Result&&) = delete;
  Result(const Result&) = delete;
  ~Result() {
    if (r_) PQclear(r_);
  }
  const PGresult* get() const { return r_; }
  int rows() const { return PQntuples(r_); }
  // Rows an INSERT, UPDATE or DELETE touched.
  std::int64_t affected() const { return std::strtoll(PQcmdTuples(r_), nullptr, 10); }
  bool null(int row, int col) const { return PQgetisnull(r_, row, col) != 0; }
  std::string text(int row, int col) const {
    return std::string(PQgetvalue(r_, row, col),
                       static_cast<std::size_t>(PQgetlength(r_, row, col)));
  }
  std::int64_t integer(int row, int col) const {
    return std::strtoll(PQgetvalue(r_, row, col), nullptr, 10);
  }
  double real(int row, int col) const { return std::strtod(PQgetvalue(r_, row, col), nullptr); }
  // A bytea column in text form ("\x...") as its bytes.
  std::string bytes(int row, int col) const {
    std::size_t n = 0;
    unsigned char* p =
        PQunescapeBytea(reinterpret_cast<const unsigned char*>(PQgetvalue(r_, row, col)), &n);
    if (!p) throw StoreError("out of memory decoding a document");
    std::string out(reinterpret_cast<const char*>(p), n);
    PQfreemem(p);
    return out;
  }

 private:
  PGresult* r_;
};

// One connection, its prepared statements and the schema it works in.
class Connection {
 public:
  Connection() = default;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  ~Connection() { close(); }

  void open(const std::string& url, int connect_timeout_s, const std::string& schema,
            const std::string& where) {
    close();
    where_ = where;
    const std::string timeout = std::to_string(connect_timeout_s);
    // Ours first: the URL's own settings, expanded from dbname, override them.
    const char* keys[] = {"connect_timeout", "application_name", "dbname", nullptr};
    const char* values[] = {timeout.c_str(), "rhr-store", url.c_str(), nullptr};
    conn_ = PQconnectdbParams(keys, values, 1);
    if (!conn_ || PQstatus(conn_) != CONNECTION_OK) {
      std::string why = conn_ ? PQerrorMessage(conn_) : "out of memory";
      while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
      close();
      throw StoreError(where_ + ": cannot connect: " + why);
    }
    // The schema is an identifier, which cannot be a parameter: it is checked against
    // [a-z_][a-z0-9_]* at configure time and quoted here.
    char* quoted = PQescapeIdentifier(conn_, schema.c_str(), schema.size());
    if (!quoted) fail("quoting the schema name", nullptr);
    quoted_schema_ = quoted;
    PQfreemem(quoted);
    session();
  }

  // A connection that broke (server restart, network) is reset once before the next
  // statement; its prepared statements went with it.
  void ensure() {
    if (!conn_) throw StoreError(where_ + ": the store is not open (stopped?)");
    if (PQstatus(conn_) == CONNECTION_OK) return;
    PQreset(conn_);
    prepared_.clear();
    if (PQstatus(conn_) != CONNECTION_OK) {
      std::string why = PQerrorMessage(conn_);
      while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
      throw StoreError(where_ + ": lost the connection and cannot reconnect: " + why);
    }
    session();
  }

  void close() noexcept {
    if (conn_) PQfinish(conn_);
    conn_ = nullptr;
    prepared_.clear();
  }

  bool is_open() const { return conn_ != nullptr; }
  PGconn* handle() const { return conn_; }
  const std::string& quoted_schema() const { return quoted_schema_; }

  // Fixed SQL text: session settings, DDL, transaction control; never user data.
  Result simple(const std::string& sql, const char* what) {
    Result r(PQexec(conn_, sql.c_str()));
    check(r, what);
    return r;
  }

  // `sql`, prepared on first use, with `args` bound.
  Result run(const std::string& sql, const Args& args, const char* what) {
    auto it = prepared_.find(sql);
    if (it == prepared_.end()) {
      const std::string name = "rhr_" + std::to_string(prepared_.size() + 1);
      Result p(PQprepare(conn_, name.c_str(), sql.c_str(), args.size(), nullptr));
      check(p, "preparing a statement");
      it = prepared_.emplace(sql, name).first;
    }
    const auto values = args.pointers();
    const auto lengths = args.lengths();
    Result r(PQexecPrepared(conn_, it->second.c_str(), args.size(), values.data(), lengths.data(),
                            args.formats().data(), 0));
    check(r, what);
    return r;
  }

  [[noreturn]] void fail(const char* what, const PGresult* r) const {
    std::string why = r ? PQresultErrorMessage(r) : "";
    if (why.empty() && conn_) why = PQerrorMessage(conn_);
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    const char* state = r ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
    throw PgError(where_ + ": " + what + ": " + why, state ? state : "");
  }

 private:
  void check(const Result& r, const char* what) const {
    const ExecStatusType status = r.get() ? PQresultStatus(r.get()) : PGRES_FATAL_ERROR;
    if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) fail(what, r.get());
  }

  void session() {
    // Notices (e.g. ROLLBACK outside a transaction) would go to stderr; keep errors only.
    simple("SET client_min_messages TO error", "configuring the session");
    simple("SET search_path TO " + quoted_schema_, "selecting the schema");
  }

  PGconn* conn_ = nullptr;
  std::string where_;
  std::string quoted_schema_;
  std::unordered_map<std::string, std::string> prepared_;  // SQL -> statement name
};

class PostgresStore : public sdk::Store {
 public:
  static std::vector<ParamSpec> parameters() {
    return {
        ParamSpec::required("url", sdk::ParamType::String)
            .describe("libpq connection string or URL, e.g. postgresql://user@host:5432/db"),
        ParamSpec::text("schema", "rhr")
            .describe("PostgreSQL schema holding this store's tables ([a-z_][a-z0-9_]*, at "
                      "most 40 characters); several stores may share a database"),
        ParamSpec::integer("connect_timeout_s", 5)
            .range(1, 600)
            .in("s")
            .describe("how long connecting may take"),
        ParamSpec::integer("max_document_bytes", std::int64_t{4} << 20)
            .range(1, static_cast<double>(sdk::kMaxSkillDocumentBytes))
            .in("B")
            .describe("largest skill document accepted; larger uploads are refused"),
        ParamSpec::boolean("validate_documents", true)
            .describe("refuse uploads that are not valid skill documents (skill_io.hpp)"),
        ParamSpec::integer("catchup_interval_ms", 1000)
            .range(10, 3600000)
            .in("ms")
            .describe("poll_notifications reads the event log at least this often even "
                      "without a NOTIFY, in case the listening connection was lost"),
    };
  }

  ~PostgresStore() override = default;

  void configure(const sdk::ComponentContext& context, const sdk::Params& params) override {
    Store::configure(context, params);
    url_ = params.get_string("url");
    schema_ = params.get_string("schema");
    where_ = "postgres:" + redact(url_) + " (schema " + schema_ + ")";
    static const std::regex identifier("[a-z_][a-z0-9_]{0,39}");
    if (!std::regex_match(schema_, identifier)) {
      throw StoreError(where_ +
                       ": schema must match [a-z_][a-z0-9_]* and have at most 40 "
                       "characters");
    }
    channel_ = "rhr_store_" + schema_;
    connect_timeout_s_ = static_cast<int>(params.get_int("connect_timeout_s"));
    max_document_bytes_ = static_cast<std::size_t>(params.get_int("max_document_bytes"));
    validate_ = params.get_bool("validate_documents");
    catchup_interval_ = std::chrono::milliseconds(params.get_int("catchup_interval_ms"));
    std::lock_guard<std::mutex> lock(mutex_);
    listen_.close();
    db_.open(url_, connect_timeout_s_, schema_, where_);
    try {
      migrate();
    } catch (...) {
      db_.close();
      throw;
    }
    log().info("{}: schema version {}", where_, kSchemaVersion);
  }

  void stop() noexcept override {
    std::lock_guard<std::mutex> lock(mutex_);
    listen_.close();
    db_.close();
  }

  void put_object(const ObjectRecord& object) override {
    if (object.id.empty()) throw StoreError(where_ + ": an object needs an id");
    std::lock_guard<std::mutex> lock(mutex_);
    write([&] {
      db_.run(
          "INSERT INTO objects (id, name) VALUES ($1, $2) "
          "ON CONFLICT (id) DO UPDATE SET name = excluded.name",
          Args().text(object.id).text(object.name), "storing an object");
      db_.run("DELETE FROM object_attributes WHERE object_id = $1", Args().text(object.id),
              "replacing attributes");
      for (const auto& [key, value] : object.attributes) {
        db_.run("INSERT INTO object_attributes (object_id, key, value) VALUES ($1, $2, $3)",
                Args().text(object.id).text(key).text(value), "storing an attribute");
      }
      return 0;
    });
  }

  std::optional<ObjectRecord> get_object(const std::string& id) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    db_.ensure();
    auto objects = objects_from(
        db_.run("SELECT o.id, o.name, a.key, a.value FROM objects o LEFT JOIN object_attributes "
                "a ON a.object_id = o.id WHERE o.id = $1",
                Args().text(id), "reading an object"));
    if (objects.empty()) return std::nullopt;
    return objects.front();
  }

  std::vector<ObjectRecord> find_objects(
      const std::map<std::string, std::string>& attributes) const override {
    // One EXISTS per attribute; the text holds placeholders only, values are bound.
    std::string sql =
        "SELECT o.id, o.name, a.key, a.value FROM objects o LEFT JOIN object_attributes a ON "
        "a.object_id = o.id WHERE TRUE";
    Args args;
    int n = 1;
    for (const auto& [key, value] : attributes) {
      sql +=
          " AND EXISTS (SELECT 1 FROM object_attributes m WHERE m.object_id = o.id AND m.key = $" +
          std::to_string(n) + " AND m.value = $" + std::to_string(n + 1) + ")";
      n += 2;
      args.text(key).text(value);
    }
    sql += " ORDER BY o.id";
    std::lock_guard<std::mutex> lock(mutex_);
    db_.ensure();
    return objects_from(db_.run(sql, args, "finding objects"));
  }

  bool remove_object(const std::string& id) override {
    std::lock_guard<std::mutex> lock(mutex_);
    return write([&] {
      db_.run("DELETE FROM acknowledgements WHERE object_id = $1", Args().text(id),
              "removing acknowledgements");
      // Figures and attributes go by cascade; skill_heads stay, so versions never repeat.
      db_.run("DELETE FROM skills WHERE object_id = $1", Args().text(id), "removing skills");
      return db_.run("DELETE FROM objects WHERE id = $1", Args().text(id), "removing an object")
                 .affected() > 0;
    });
  }

  std::int64_t upload_skill(const std::string& object_id, const std::string& task,
                            const std::string& document, const Provenance& provenance) override {
    check_document(object_id, task, document);
    SkillRecord record;
    record.object_id = object_id;
    record.task = task;
    record.document = document;
    record.provenance = provenance;
    std::lock_guard<std::mutex> lock(mutex_);
    const std::int64_t version = write([&] {
      require_object(object_id, task);
      // The upsert locks the head row until commit: concurrent uploads of this skill wait
      // here and each gets the next number.
      record.version =
          db_.run(
                 "INSERT INTO skill_heads (object_id, task, latest) VALUES ($1, $2, 1) "
                 "ON CONFLICT (object_id, task) DO UPDATE SET latest = skill_heads.latest + 1 "
                 "RETURNING latest",
                 Args().text(object_id).text(task), "assigning a version")
              .integer(0, 0);
      record.created_s = now_s();
      insert_version(record);
      return record.version;
    });
    wrote_ = true;
    log().debug("{}: stored {}/{} version {}", where_, object_id, task, version);
    return version;
  }

  void restore_skill(const SkillRecord& record) override {
    check_document(record.object_id, record.task, record.document);
    if (record.version < 1) {
      throw StoreError(where_ + ": cannot restore " + record.object_id + "/" + record.task +
                       " version " + std::to_string(record.version) + ": versions start at 1");
    }
    std::lock_guard<std::mutex> lock(mutex_);
    write([&] {
      require_object(record.object_id, record.task);
      const Result head =
          db_.run("SELECT latest FROM skill_heads WHERE object_id = $1 AND task = $2 FOR UPDATE",
                  Args().text(record.object_id).text(record.task), "reading a version");
      const std::int64_t latest = head.rows() ? head.integer(0, 0) : 0;
      if (record.version <= latest) {
        throw StoreError(where_ + ": cannot restore " + record.object_id + "/" + record.task +
                         " version " + std::to_string(record.version) +
                         ": the store is already at version " + std::to_string(latest));
      }
      db_.run(
          "INSERT INTO skill_heads (object_id, task, latest) VALUES ($1, $2, $3) "
          "ON CONFLICT (object_id, task) DO UPDATE SET latest = excluded.latest",
          Args().text(record.object_id).text(record.task).text(record.version),
          "restoring a version");
      insert_version(record);
      return 0;
    });
    wrote_ = true;
  }

  std::optional<SkillRecord> download_skill(const std::string& object_id, const std::string& task,
                                            std::optional<std::int64_t> version) const override {
    Args args;
    args.text(object_id).text(task);
    if (version) args.text(*version);
    std::lock_guard<std::mutex> lock(mutex_);
    db_.ensure();
    auto skills = skills_from(db_.run(
        skills_query(version ? "WHERE object_id = $1 AND task = $2 AND version = $3"
                             : "WHERE object_id = $1 AND task = $2 ORDER BY version DESC LIMIT 1"),
        args, "reading a skill"));
    if (skills.empty()) return std::nullopt;
    return std::move(skills.front());
  }

  std::vector<std::int64_t> skill_versions(const std::string& object_id,
                                           const std::string& task) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    db_.ensure();
    const Result r =
        db_.run("SELECT version FROM skills WHERE object_id = $1 AND task = $2 ORDER BY version",
                Args().text(object_id).text(task), "listing versions");
    std::vector<std::int64_t> out;
    for (int i = 0; i < r.rows(); ++i) out.push_back(r.integer(i, 0));
    return out;
  }

  std::vector<SkillRecord> list_skills(const std::string& object_id) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    db_.ensure();
    return skills_from(db_.run(
        "WITH s AS MATERIALIZED (SELECT DISTINCT ON (task) object_id, task, version, document, "
        "taught_by, robot, demonstrations, created_s FROM skills WHERE object_id = $1 "
        "ORDER BY task, version DESC) " +
            std::string(kSkillsUnion),
        Args().text(object_id), "listing skills"));
  }

  void put_behaviour(const Behaviour& behaviour) override {
    if (behaviour.name.empty()) throw StoreError(where_ + ": a behaviour needs a name");
    std::lock_guard<std::mutex> lock(mutex_);
    write([&] {
      db_.run(
          "INSERT INTO behaviours (name, goal) VALUES ($1, $2) "
          "ON CONFLICT (name) DO UPDATE SET goal = excluded.goal",
          Args().text(behaviour.name).text(behaviour.goal), "storing a behaviour");
      db_.run("DELETE FROM behaviour_steps WHERE behaviour = $1", Args().text(behaviour.name),
              "replacing steps");
      std::int64_t position = 0;
      for (const auto& step : behaviour.steps) {
        db_.run(
            "INSERT INTO behaviour_steps (behaviour, position, object_id, task) "
            "VALUES ($1, $2, $3, $4)",
            Args().text(behaviour.name).text(position++).text(step.object_id).text(step.task),
            "storing a step");
      }
      return 0;
    });
  }

  std::optional<Behaviour> get_behaviour(const std::string& name) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    db_.ensure();
    auto found = behaviours_from(
        db_.run(std::string(kSelectBehaviours) + " WHERE b.name = $1 ORDER BY b.name, s.position",
                Args().text(name), "reading a behaviour"));
    if (found.empty()) return std::nullopt;
    return found.front();
  }

  bool remove_behaviour(const std::string& name) override {
    std::lock_guard<std::mutex> lock(mutex_);
    db_.ensure();
    // One statement: the steps go by cascade in the same implicit transaction.
    return db_.run("DELETE FROM behaviours WHERE name = $1", Args().text(name),
                   "removing a behaviour")
               .affected() > 0;
  }

  std::vector<Behaviour> list_behaviours() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    db_.ensure();
    return behaviours_from(db_.run(std::string(kSelectBehaviours) + " ORDER BY b.name, s.position",
                                   Args(), "listing behaviours"));
  }

  std::vector<StoreEvent> events_since(std::int64_t after) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    db_.ensure();
    return read_events(after);
  }

  int subscribe(std::function<void(const StoreEvent&)> callback) override {
    std::lock_guard<std::mutex> lock(mutex_);
    db_.ensure();
    // LISTEN before reading the last sequence: anything committed after that read is
    // announced to a connection that already listens.
    if (!listen_.is_open()) start_listening();
    const int id = next_subscription_++;
    subscriptions_[id] = Subscription{std::move(callback), max_sequence()};
    return id;
  }

  void unsubscribe(int subscription) override {
    std::lock_guard<std::mutex> lock(mutex_);
    subscriptions_.erase(subscription);
  }

  std::size_t poll_notifications() override {
    std::vector<std::pair<int, std::vector<StoreEvent>>> due;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (subscriptions_.empty() || !db_.is_open()) return 0;
      bool look = wrote_ || drain_notifications();
      const auto now = Clock::now();
      if (!look && now - last_catchup_ < catchup_interval_) return 0;
      last_catchup_ = now;
      wrote_ = false;
      db_.ensure();
      std::int64_t oldest = std::numeric_limits<std::int64_t>::max();
      for (const auto& entry : subscriptions_) oldest = std::min(oldest, entry.second.seen);
      const std::vector<StoreEvent> events = read_events(oldest);
      for (auto& [id, sub] : subscriptions_) {
        std::vector<StoreEvent> mine;
        for (const auto& e : events) {
          if (e.sequence > sub.seen) mine.push_back(e);
        }
        if (mine.empty()) continue;
        sub.seen = mine.back().sequence;
        due.emplace_back(id, std::move(mine));
      }
    }
    // Callbacks run unlocked, so they may call the store; one unsubscribed meanwhile
    // hears nothing more.
    std::size_t delivered = 0;
    for (const auto& [id, events] : due) {
      std::function<void(const StoreEvent&)> callback;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        auto it = subscriptions_.find(id);
        if (it == subscriptions_.end()) continue;
        callback = it->second.callback;
      }
      for (const auto& e : events) {
        callback(e);
        ++delivered;
      }
    }
    return delivered;
  }

  void acknowledge(const Acknowledgement& ack) override {
    std::lock_guard<std::mutex> lock(mutex_);
    db_.ensure();
    // One statement: stored only if that version exists; a repeated receipt updates the
    // time.
    const auto stored =
        db_.run(
               "INSERT INTO acknowledgements (robot, object_id, task, version, time_s) "
               "SELECT $1, $2, $3, $4::bigint, $5::double precision WHERE EXISTS (SELECT 1 FROM "
               "skills WHERE object_id = $2 AND task = $3 AND version = $4::bigint) "
               "ON CONFLICT (object_id, task, version, robot) DO UPDATE SET time_s = "
               "excluded.time_s",
               Args()
                   .text(ack.robot)
                   .text(ack.object_id)
                   .text(ack.task)
                   .text(ack.version)
                   .text(ack.time_s),
               "storing an acknowledgement")
            .affected();
    if (stored == 0) {
      throw StoreError(where_ + ": cannot acknowledge " + ack.object_id + "/" + ack.task +
                       " version " + std::to_string(ack.version) + ": no such version");
    }
  }

  std::vector<Acknowledgement> acknowledgements(const std::string& object_id,
                                                const std::string& task) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    db_.ensure();
    const Result r = db_.run(
        "SELECT robot, version, time_s FROM acknowledgements WHERE object_id = $1 AND task = $2 "
        "ORDER BY version, robot",
        Args().text(object_id).text(task), "reading acknowledgements");
    std::vector<Acknowledgement> out;
    for (int i = 0; i < r.rows(); ++i) {
      out.push_back(Acknowledgement{r.text(i, 0), object_id, task, r.integer(i, 1), r.real(i, 2)});
    }
    return out;
  }

 private:
  // The rows of `s` (skills) followed by their figures, in one statement and one snapshot.
  static constexpr const char* kSkillsUnion =
      "SELECT 0 AS part, object_id, task, version, document, taught_by, robot, demonstrations, "
      "created_s, NULL::text AS key, NULL::text AS value FROM s UNION ALL SELECT 1, f.object_id, "
      "f.task, f.version, NULL, NULL, NULL, NULL, NULL, f.key, f.value FROM skill_figures f "
      "JOIN s USING (object_id, task, version) ORDER BY part, task, version";
  static constexpr const char* kSelectBehaviours =
      "SELECT b.name, b.goal, s.object_id, s.task FROM behaviours b LEFT JOIN behaviour_steps s "
      "ON s.behaviour = b.name";

  struct Subscription {
    std::function<void(const StoreEvent&)> callback;
    std::int64_t seen = 0;
  };

  static std::string skills_query(const std::string& where) {
    return "WITH s AS MATERIALIZED (SELECT object_id, task, version, document, taught_by, robot, "
           "demonstrations, created_s FROM skills " +
           where + ") " + kSkillsUnion;
  }

  // Runs `body` in a transaction, again when the server reports a deadlock or a
  // serialisation failure (nothing of the failed attempt is kept).
  template <class F>
  auto write(F&& body) -> decltype(body()) {
    for (int attempt = 1;; ++attempt) {
      db_.ensure();
      db_.simple("BEGIN", "starting a write");
      try {
        auto result = body();
        db_.simple("COMMIT", "committing");
        return result;
      } catch (const PgError& e) {
        rollback();
        if (!e.retryable() || attempt >= 8) throw;
        log().debug("{}: retrying after {}", where_, e.what());
        std::this_thread::sleep_for(std::chrono::milliseconds(2 * attempt));
      } catch (...) {
        rollback();
        throw;
      }
    }
  }

  void rollback() noexcept {
    if (db_.handle() && PQstatus(db_.handle()) == CONNECTION_OK) {
      PQclear(PQexec(db_.handle(), "ROLLBACK"));
    }
  }

  // Creates or upgrades the schema under an advisory lock, so processes that start
  // together do not race; refuses tables that are not an rhr store, or a newer schema.
  void migrate() {
    write([&] {
      db_.simple("SELECT pg_advisory_xact_lock(7358261946211)", "locking the schema");
      db_.simple("CREATE SCHEMA IF NOT EXISTS " + db_.quoted_schema(), "creating the schema");
      const Result tables =
          db_.run("SELECT table_name FROM information_schema.tables WHERE table_schema = $1",
                  Args().text(schema_), "reading the schema");
      bool has_meta = false;
      for (int i = 0; i < tables.rows(); ++i) has_meta |= tables.text(i, 0) == "rhr_meta";
      int version = 0;
      if (has_meta) {
        std::string format;
        const Result meta =
            db_.run("SELECT key, value FROM rhr_meta WHERE key IN ('format', 'schema_version')",
                    Args(), "reading the schema version");
        for (int i = 0; i < meta.rows(); ++i) {
          if (meta.text(i, 0) == "format") format = meta.text(i, 1);
          if (meta.text(i, 0) == "schema_version") version = std::atoi(meta.text(i, 1).c_str());
        }
        if (format != kStoreFormat || version < 1) {
          throw StoreError(where_ + ": not an rhr store (rhr_meta says format '" + format +
                           "', schema version " + std::to_string(version) + ")");
        }
      } else if (tables.rows() > 0) {
        throw StoreError(where_ + ": not an rhr store (the schema has " +
                         std::to_string(tables.rows()) + " tables of its own and no rhr_meta)");
      }
      if (version > kSchemaVersion) {
        throw StoreError(where_ + ": schema version " + std::to_string(version) +
                         " is newer than this plugin's " + std::to_string(kSchemaVersion) +
                         "; open it with a newer rhr");
      }
      for (int v = version; v < kSchemaVersion; ++v) {
        db_.simple(kMigrations[v], "migrating the schema");
        db_.run(
            "INSERT INTO rhr_meta (key, value) VALUES ('schema_version', $1) "
            "ON CONFLICT (key) DO UPDATE SET value = excluded.value",
            Args().text(std::to_string(v + 1)), "recording the schema version");
      }
      if (version != kSchemaVersion) {
        log().info("{}: schema {} -> {}", where_, version, kSchemaVersion);
      }
      return 0;
    });
  }

  void start_listening() {
    listen_.open(url_, connect_timeout_s_, schema_, where_ + " (listening)");
    char* quoted = PQescapeIdentifier(listen_.handle(), channel_.c_str(), channel_.size());
    if (!quoted) throw StoreError(where_ + ": cannot quote the channel name");
    const std::string sql = std::string("LISTEN ") + quoted;
    PQfreemem(quoted);
    listen_.simple(sql, "listening for notifications");
    last_catchup_ = Clock::now();
  }

  // Reads what NOTIFYs arrived; true if any did, or if the listening connection had to be
  // re-established (anything may have been missed meanwhile).
  bool drain_notifications() {
    if (!listen_.is_open()) return false;
    PGconn* c = listen_.handle();
    if (PQstatus(c) != CONNECTION_OK || PQconsumeInput(c) == 0) {
      log().warn("{}: the listening connection broke ({}); reconnecting", where_,
                 PQerrorMessage(c));
      try {
        listen_.close();
        start_listening();
      } catch (const StoreError& e) {
        log().warn("{}", e.what());  // the periodic catch-up keeps subscribers served
      }
      return true;
    }
    bool any = false;
    while (PGnotify* n = PQnotifies(c)) {
      any = true;
      PQfreemem(n);
    }
    return any;
  }

  void check_document(const std::string& object_id, const std::string& task,
                      const std::string& document) const {
    const std::string skill = "'" + object_id + "'/'" + task + "'";
    if (object_id.empty() || task.empty()) {
      throw StoreError(where_ + ": a skill needs an object id and a task (got " + skill + ")");
    }
    if (document.size() > max_document_bytes_) {
      throw StoreError(where_ + ": skill document for " + skill + " is " +
                       std::to_string(document.size()) + " bytes, above max_document_bytes (" +
                       std::to_string(max_document_bytes_) + ")");
    }
    if (!validate_) return;
    try {
      (void)sdk::from_document(document, object_id + "/" + task);
    } catch (const sdk::SkillDocumentError& e) {
      throw StoreError(where_ + ": refused a malformed skill document: " + e.what());
    }
  }

  void require_object(const std::string& object_id, const std::string& task) {
    // KEY SHARE: the object cannot be removed until this transaction ends.
    if (db_.run("SELECT 1 FROM objects WHERE id = $1 FOR KEY SHARE", Args().text(object_id),
                "checking the object")
            .rows() == 0) {
      throw StoreError(where_ + ": cannot store skill '" + task + "' for unknown object '" +
                       object_id + "' (put_object it first)");
    }
  }

  void insert_version(const SkillRecord& r) {
    db_.run(
        "INSERT INTO skills (object_id, task, version, document, taught_by, robot, "
        "demonstrations, created_s) VALUES ($1, $2, $3, $4, $5, $6, $7, $8)",
        Args()
            .text(r.object_id)
            .text(r.task)
            .text(r.version)
            .bytes(r.document)
            .text(r.provenance.taught_by)
            .text(r.provenance.robot)
            .text(static_cast<std::int64_t>(r.provenance.demonstrations))
            .text(r.created_s),
        "storing a skill version");
    for (const auto& [key, value] : r.provenance.figures) {
      db_.run(
          "INSERT INTO skill_figures (object_id, task, version, key, value) "
          "VALUES ($1, $2, $3, $4, $5)",
          Args().text(r.object_id).text(r.task).text(r.version).text(key).text(value),
          "storing a training figure");
    }
    // Last, so the counter's lock is held only until the commit that follows.
    db_.run(
        "WITH c AS (UPDATE event_counter SET value = value + 1 RETURNING value), "
        "e AS (INSERT INTO events (sequence, object_id, task, version) "
        "SELECT value, $1, $2, $3 FROM c RETURNING sequence) "
        "SELECT pg_notify($4, sequence::text) FROM e",
        Args().text(r.object_id).text(r.task).text(r.version).text(channel_), "logging the event");
  }

  static std::vector<ObjectRecord> objects_from(const Result& r) {
    std::vector<ObjectRecord> out;
    for (int i = 0; i < r.rows(); ++i) {
      const std::string id = r.text(i, 0);
      if (out.empty() || out.back().id != id) out.push_back(ObjectRecord{id, r.text(i, 1), {}});
      if (!r.null(i, 2)) out.back().attributes[r.text(i, 2)] = r.text(i, 3);
    }
    return out;
  }

  static std::vector<SkillRecord> skills_from(const Result& r) {
    std::vector<SkillRecord> out;
    for (int i = 0; i < r.rows(); ++i) {
      if (r.integer(i, 0) == 0) {
        SkillRecord s;
        s.object_id = r.text(i, 1);
        s.task = r.text(i, 2);
        s.version = r.integer(i, 3);
        s.document = r.bytes(i, 4);
        s.provenance.taught_by = r.text(i, 5);
        s.provenance.robot = r.text(i, 6);
        s.provenance.demonstrations = static_cast<int>(r.integer(i, 7));
        s.created_s = r.real(i, 8);
        out.push_back(std::move(s));
        continue;
      }
      const std::string object_id = r.text(i, 1), task = r.text(i, 2);
      const std::int64_t version = r.integer(i, 3);
      for (auto& s : out) {
        if (s.object_id == object_id && s.task == task && s.version == version) {
          s.provenance.figures[r.text(i, 9)] = r.text(i, 10);
        }
      }
    }
    return out;
  }

  static std::vector<Behaviour> behaviours_from(const Result& r) {
    std::vector<Behaviour> out;
    for (int i = 0; i < r.rows(); ++i) {
      const std::string name = r.text(i, 0);
      if (out.empty() || out.back().name != name) out.push_back(Behaviour{name, r.text(i, 1), {}});
      if (!r.null(i, 2)) out.back().steps.push_back({r.text(i, 2), r.text(i, 3)});
    }
    return out;
  }

  std::vector<StoreEvent> read_events(std::int64_t after) const {
    const Result r = db_.run(
        "SELECT sequence, object_id, task, version FROM events WHERE sequence > $1 "
        "ORDER BY sequence",
        Args().text(after), "reading events");
    std::vector<StoreEvent> out;
    out.reserve(static_cast<std::size_t>(r.rows()));
    for (int i = 0; i < r.rows(); ++i) {
      out.push_back(StoreEvent{r.integer(i, 0), r.text(i, 1), r.text(i, 2), r.integer(i, 3)});
    }
    return out;
  }

  std::int64_t max_sequence() const {
    return db_.run("SELECT value FROM event_counter", Args(), "reading the last event")
        .integer(0, 0);
  }

  // Guards both connections and the subscriptions: a store may be called from several
  // threads.
  mutable std::mutex mutex_;
  mutable Connection db_;
  Connection listen_;
  std::string url_, schema_, channel_;
  std::string where_ = "postgres:(not configured)";
  int connect_timeout_s_ = 5;
  std::size_t max_document_bytes_ = std::size_t{4} << 20;
  bool validate_ = true;
  std::chrono::milliseconds catchup_interval_{1000};
  Clock::time_point last_catchup_{};
  std::map<int, Subscription> subscriptions_;
  int next_subscription_ = 1;
  bool wrote_ = false;
};

}  // namespace

}  // namespace rhr::plugins::postgres_store

RHR_REGISTER_COMPONENT(rhr::plugins::postgres_store::PostgresStore, postgres, RHR_PLUGIN_VERSION)
