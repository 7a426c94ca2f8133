// sqlite: the shared knowledge store in one SQLite file, in WAL mode so that readers never
// wait for the writer and several processes of one host can share it. Every write is one
// BEGIN IMMEDIATE transaction, so versions and event sequences are assigned in commit
// order; every value goes through a bound parameter of a prepared statement.
//
// SQLite cannot notify another process, so poll_notifications() asks the file whether
// anything was committed since it last looked (PRAGMA data_version, read from the shared
// WAL index without touching the tables) and only then reads the new events. See
// README.md.

#include <spdlog/spdlog.h>
#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "rhr/sdk/plugin.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/store.hpp"
#include "sqlite_schema.hpp"

namespace rhr::plugins::sqlite_store {

namespace {

using sdk::Acknowledgement;
using sdk::Behaviour;
using sdk::ObjectRecord;
using sdk::ParamSpec;
using sdk::Provenance;
using sdk::SkillRecord;
using sdk::StoreError;
using sdk::StoreEvent;

double now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// The connection and its prepared statements. Not thread-safe: the store locks around it.
class Database {
 public:
  Database() = default;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  ~Database() { close(); }

  void open(const std::filesystem::path& path, bool create, int busy_timeout_ms,
            std::string where) {
    where_ = std::move(where);
    busy_timeout_ms_ = busy_timeout_ms;
    int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX;
    if (create) flags |= SQLITE_OPEN_CREATE;
    if (!create && !std::filesystem::exists(path)) {
      throw StoreError(where_ + ": no such store file (create is false)");
    }
    const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
    if (rc != SQLITE_OK) {
      const std::string why = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
      close();
      throw StoreError(where_ + ": cannot open: " + why);
    }
    sqlite3_extended_result_codes(db_, 1);
    sqlite3_busy_timeout(db_, busy_timeout_ms);
  }

  void close() noexcept {
    for (auto& entry : statements_) sqlite3_finalize(entry.second);
    statements_.clear();
    if (db_) sqlite3_close_v2(db_);
    db_ = nullptr;
  }

  bool is_open() const { return db_ != nullptr; }
  const std::string& where() const { return where_; }

  // Runs fixed SQL text (pragmas, DDL, transaction control); never user data.
  void exec(const char* sql, const char* what) {
    char* message = nullptr;
    const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &message);
    if (rc != SQLITE_OK) {
      const std::string why = message ? message : sqlite3_errstr(rc);
      sqlite3_free(message);
      fail(what, rc, why);
    }
  }

  [[noreturn]] void fail(const std::string& what, int rc, const std::string& why) const {
    const int primary = rc & 0xff;
    if (primary == SQLITE_NOTADB) {
      throw StoreError(where_ + ": not an SQLite database (" + why + ")");
    }
    if (primary == SQLITE_BUSY || primary == SQLITE_LOCKED) {
      throw StoreError(where_ + ": " + what + ": the store stayed locked by another writer for " +
                       std::to_string(busy_timeout_ms_) + " ms (busy_timeout_ms): " + why);
    }
    throw StoreError(where_ + ": " + what + ": " + why);
  }
  [[noreturn]] void fail(const std::string& what, int rc) const {
    fail(what, rc, sqlite3_errmsg(db_));
  }

  // The prepared statement for `sql`, prepared once per connection.
  sqlite3_stmt* statement(const std::string& sql) {
    auto it = statements_.find(sql);
    if (it != statements_.end()) return it->second;
    sqlite3_stmt* s = nullptr;
    const int rc = sqlite3_prepare_v3(db_, sql.c_str(), static_cast<int>(sql.size()),
                                      SQLITE_PREPARE_PERSISTENT, &s, nullptr);
    if (rc != SQLITE_OK) fail("preparing a statement", rc);
    statements_.emplace(sql, s);
    return s;
  }

  sqlite3* handle() const { return db_; }

 private:
  sqlite3* db_ = nullptr;
  std::string where_;
  int busy_timeout_ms_ = 0;
  std::unordered_map<std::string, sqlite3_stmt*> statements_;
};

// One use of a prepared statement: bind, step, read; reset (and unbound) when it ends.
class Query {
 public:
  Query(Database& db, const std::string& sql, const char* what)
      : db_(db), s_(db.statement(sql)), what_(what) {}
  ~Query() {
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
  }
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;

  // Texts and blobs are bound without copying: they outlive the query.
  Query& bind(int i, const std::string& text) {
    check(sqlite3_bind_text(s_, i, text.data(), static_cast<int>(text.size()), SQLITE_STATIC));
    return *this;
  }
  Query& bind_blob(int i, const std::string& bytes) {
    // A non-null pointer even for zero bytes: a null one would bind NULL.
    static const char empty = 0;
    const char* data = bytes.empty() ? &empty : bytes.data();
    check(sqlite3_bind_blob64(s_, i, data, bytes.size(), SQLITE_STATIC));
    return *this;
  }
  Query& bind(int i, std::int64_t v) {
    check(sqlite3_bind_int64(s_, i, v));
    return *this;
  }
  Query& bind(int i, double v) {
    check(sqlite3_bind_double(s_, i, v));
    return *this;
  }

  // True while there is a row to read.
  bool step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    db_.fail(what_, rc);
  }
  void run() {
    while (step()) {
    }
  }

  std::int64_t integer(int col) const { return sqlite3_column_int64(s_, col); }
  double real(int col) const { return sqlite3_column_double(s_, col); }
  std::string text(int col) const {
    const auto* p = sqlite3_column_blob(s_, col);  // no conversion: the bytes as stored
    const int n = sqlite3_column_bytes(s_, col);
    return p ? std::string(static_cast<const char*>(p), static_cast<std::size_t>(n))
             : std::string();
  }

 private:
  void check(int rc) {
    if (rc != SQLITE_OK) db_.fail(what_, rc);
  }
  Database& db_;
  sqlite3_stmt* s_;
  const char* what_;
};

// A transaction that rolls back unless committed. Writers take the write lock at BEGIN
// (IMMEDIATE), so a transaction never fails half-way for want of it.
class Transaction {
 public:
  Transaction(Database& db, bool write) : db_(db) {
    db_.exec(write ? "BEGIN IMMEDIATE" : "BEGIN", write ? "starting a write" : "starting a read");
  }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit() {
    db_.exec("COMMIT", "committing");
    done_ = true;
  }

 private:
  Database& db_;
  bool done_ = false;
};

class SqliteStore : public sdk::Store {
 public:
  static std::vector<ParamSpec> parameters() {
    return {
        ParamSpec::text("path", "store.sqlite")
            .describe("the store file, relative to the graph's directory"),
        ParamSpec::boolean("create", true)
            .describe("create the file (and the schema) when it does not exist"),
        ParamSpec::integer("busy_timeout_ms", 5000)
            .range(0, 600000)
            .in("ms")
            .describe("how long a write waits for another process's write to finish"),
        ParamSpec::integer("max_document_bytes", std::int64_t{4} << 20)
            .range(1, static_cast<double>(sdk::kMaxSkillDocumentBytes))
            .in("B")
            .describe("largest skill document accepted; larger uploads are refused"),
        ParamSpec::boolean("validate_documents", true)
            .describe("refuse uploads that are not valid skill documents (skill_io.hpp)"),
        ParamSpec::choice("synchronous", {"full", "normal"}, "full")
            .describe("full: a commit survives power loss; normal: it survives a crash of "
                      "the process only, and commits are faster"),
    };
  }

  ~SqliteStore() override = default;

  void configure(const sdk::ComponentContext& context, const sdk::Params& params) override {
    Store::configure(context, params);
    path_ = context.resolve(params.get_string("path"));
    where_ = "sqlite:" + path_.string();
    max_document_bytes_ = static_cast<std::size_t>(params.get_int("max_document_bytes"));
    validate_ = params.get_bool("validate_documents");
    std::lock_guard<std::mutex> lock(mutex_);
    db_.close();
    db_.open(path_, params.get_bool("create"), static_cast<int>(params.get_int("busy_timeout_ms")),
             where_);
    try {
      // journal_mode is the first statement that reads the file: a file that is not a
      // database fails here.
      Query wal(db_, "PRAGMA journal_mode=WAL", "switching to WAL");
      if (!wal.step() || wal.text(0) != "wal") {
        throw StoreError(where_ + ": cannot use WAL (journal mode stays '" + wal.text(0) + "')");
      }
    } catch (...) {
      db_.close();
      throw;
    }
    db_.exec(params.get_string("synchronous") == "full" ? "PRAGMA synchronous=FULL"
                                                        : "PRAGMA synchronous=NORMAL",
             "setting synchronous");
    db_.exec("PRAGMA foreign_keys=ON", "enabling foreign keys");
    try {
      migrate();
    } catch (...) {
      db_.close();
      throw;
    }
    data_version_ = data_version();
    log().info("{}: schema {}, WAL, busy timeout {} ms", where_, kSchemaVersion,
               params.get_int("busy_timeout_ms"));
  }

  void stop() noexcept override {
    std::lock_guard<std::mutex> lock(mutex_);
    db_.close();
  }

  void put_object(const ObjectRecord& object) override {
    if (object.id.empty()) throw StoreError(where_ + ": an object needs an id");
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, true);
    Query(db_,
          "INSERT INTO objects (id, name) VALUES (?1, ?2) "
          "ON CONFLICT (id) DO UPDATE SET name = excluded.name",
          "storing an object")
        .bind(1, object.id)
        .bind(2, object.name)
        .run();
    Query(db_, "DELETE FROM object_attributes WHERE object_id = ?1", "replacing attributes")
        .bind(1, object.id)
        .run();
    for (const auto& [key, value] : object.attributes) {
      Query(db_, "INSERT INTO object_attributes (object_id, key, value) VALUES (?1, ?2, ?3)",
            "storing an attribute")
          .bind(1, object.id)
          .bind(2, key)
          .bind(3, value)
          .run();
    }
    txn.commit();
  }

  std::optional<ObjectRecord> get_object(const std::string& id) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, false);
    return read_object(id);
  }

  std::vector<ObjectRecord> find_objects(
      const std::map<std::string, std::string>& attributes) const override {
    // One EXISTS per attribute; the text holds placeholders only, values are bound.
    std::string sql = "SELECT id FROM objects o WHERE 1";
    for (std::size_t i = 0; i < attributes.size(); ++i) {
      const std::string k = std::to_string(2 * i + 1), v = std::to_string(2 * i + 2);
      sql +=
          " AND EXISTS (SELECT 1 FROM object_attributes a WHERE a.object_id = o.id AND a.key = ?" +
          k + " AND a.value = ?" + v + ")";
    }
    sql += " ORDER BY id";
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, false);
    std::vector<std::string> ids;
    {
      Query q(db_, sql, "finding objects");
      int i = 1;
      for (const auto& [key, value] : attributes) {
        q.bind(i++, key);
        q.bind(i++, value);
      }
      while (q.step()) ids.push_back(q.text(0));
    }
    std::vector<ObjectRecord> out;
    for (const auto& id : ids) {
      if (auto o = read_object(id)) out.push_back(std::move(*o));
    }
    return out;
  }

  bool remove_object(const std::string& id) override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, true);
    Query(db_, "DELETE FROM acknowledgements WHERE object_id = ?1", "removing acknowledgements")
        .bind(1, id)
        .run();
    // Skills, their figures and the attributes go by cascade; skill_heads stay.
    Query(db_, "DELETE FROM skills WHERE object_id = ?1", "removing skills").bind(1, id).run();
    Query(db_, "DELETE FROM objects WHERE id = ?1", "removing an object").bind(1, id).run();
    const bool removed = sqlite3_changes(db_.handle()) > 0;
    txn.commit();
    return removed;
  }

  std::int64_t upload_skill(const std::string& object_id, const std::string& task,
                            const std::string& document, const Provenance& provenance) override {
    check_document(object_id, task, document);
    SkillRecord record;
    record.object_id = object_id;
    record.task = task;
    record.document = document;
    record.provenance = provenance;
    record.created_s = now_s();
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, true);
    require_object(object_id, task);
    {
      Query head(db_,
                 "INSERT INTO skill_heads (object_id, task, latest) VALUES (?1, ?2, 1) "
                 "ON CONFLICT (object_id, task) DO UPDATE SET latest = latest + 1 "
                 "RETURNING latest",
                 "assigning a version");
      head.bind(1, object_id).bind(2, task);
      if (!head.step()) throw StoreError(where_ + ": no version assigned");
      record.version = head.integer(0);
      head.run();
    }
    insert_version(record);
    txn.commit();
    wrote_ = true;
    log().debug("{}: stored {}/{} version {}", where_, object_id, task, record.version);
    return record.version;
  }

  void restore_skill(const SkillRecord& record) override {
    check_document(record.object_id, record.task, record.document);
    if (record.version < 1) {
      throw StoreError(where_ + ": cannot restore " + record.object_id + "/" + record.task +
                       " version " + std::to_string(record.version) + ": versions start at 1");
    }
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, true);
    require_object(record.object_id, record.task);
    std::int64_t latest = 0;
    {
      Query q(db_, "SELECT latest FROM skill_heads WHERE object_id = ?1 AND task = ?2",
              "reading a version");
      q.bind(1, record.object_id).bind(2, record.task);
      if (q.step()) latest = q.integer(0);
    }
    if (record.version <= latest) {
      throw StoreError(where_ + ": cannot restore " + record.object_id + "/" + record.task +
                       " version " + std::to_string(record.version) +
                       ": the store is already at version " + std::to_string(latest));
    }
    Query(db_,
          "INSERT INTO skill_heads (object_id, task, latest) VALUES (?1, ?2, ?3) "
          "ON CONFLICT (object_id, task) DO UPDATE SET latest = excluded.latest",
          "restoring a version")
        .bind(1, record.object_id)
        .bind(2, record.task)
        .bind(3, record.version)
        .run();
    insert_version(record);
    txn.commit();
    wrote_ = true;
  }

  std::optional<SkillRecord> download_skill(const std::string& object_id, const std::string& task,
                                            std::optional<std::int64_t> version) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, false);
    std::optional<SkillRecord> out;
    {
      Query q(db_,
              version ? std::string(kSelectSkill) +
                            " WHERE object_id = ?1 AND task = ?2 AND version = ?3"
                      : std::string(kSelectSkill) +
                            " WHERE object_id = ?1 AND task = ?2 ORDER BY version DESC LIMIT 1",
              "reading a skill");
      q.bind(1, object_id).bind(2, task);
      if (version) q.bind(3, *version);
      if (q.step()) out = skill_from(q);
    }
    if (out) read_figures(*out);
    return out;
  }

  std::vector<std::int64_t> skill_versions(const std::string& object_id,
                                           const std::string& task) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    std::vector<std::int64_t> out;
    Query q(db_, "SELECT version FROM skills WHERE object_id = ?1 AND task = ?2 ORDER BY version",
            "listing versions");
    q.bind(1, object_id).bind(2, task);
    while (q.step()) out.push_back(q.integer(0));
    return out;
  }

  std::vector<SkillRecord> list_skills(const std::string& object_id) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, false);
    std::vector<SkillRecord> out;
    {
      Query q(db_,
              std::string(kSelectSkill) +
                  " s WHERE object_id = ?1 AND version = (SELECT max(version) FROM skills t "
                  "WHERE t.object_id = s.object_id AND t.task = s.task) ORDER BY task",
              "listing skills");
      q.bind(1, object_id);
      while (q.step()) out.push_back(skill_from(q));
    }
    for (auto& s : out) read_figures(s);
    return out;
  }

  void put_behaviour(const Behaviour& behaviour) override {
    if (behaviour.name.empty()) throw StoreError(where_ + ": a behaviour needs a name");
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, true);
    Query(db_,
          "INSERT INTO behaviours (name, goal) VALUES (?1, ?2) "
          "ON CONFLICT (name) DO UPDATE SET goal = excluded.goal",
          "storing a behaviour")
        .bind(1, behaviour.name)
        .bind(2, behaviour.goal)
        .run();
    Query(db_, "DELETE FROM behaviour_steps WHERE behaviour = ?1", "replacing steps")
        .bind(1, behaviour.name)
        .run();
    std::int64_t position = 0;
    for (const auto& step : behaviour.steps) {
      Query(db_,
            "INSERT INTO behaviour_steps (behaviour, position, object_id, task) "
            "VALUES (?1, ?2, ?3, ?4)",
            "storing a step")
          .bind(1, behaviour.name)
          .bind(2, position++)
          .bind(3, step.object_id)
          .bind(4, step.task)
          .run();
    }
    txn.commit();
  }

  std::optional<Behaviour> get_behaviour(const std::string& name) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, false);
    return read_behaviour(name);
  }

  bool remove_behaviour(const std::string& name) override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, true);
    Query(db_, "DELETE FROM behaviours WHERE name = ?1", "removing a behaviour")
        .bind(1, name)
        .run();
    const bool removed = sqlite3_changes(db_.handle()) > 0;
    txn.commit();
    return removed;
  }

  std::vector<Behaviour> list_behaviours() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, false);
    std::vector<std::string> names;
    {
      Query q(db_, "SELECT name FROM behaviours ORDER BY name", "listing behaviours");
      while (q.step()) names.push_back(q.text(0));
    }
    std::vector<Behaviour> out;
    for (const auto& n : names) {
      if (auto b = read_behaviour(n)) out.push_back(std::move(*b));
    }
    return out;
  }

  std::vector<StoreEvent> events_since(std::int64_t after) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    return read_events(after);
  }

  int subscribe(std::function<void(const StoreEvent&)> callback) override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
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
      // data_version changes when another connection commits; our own commits set wrote_.
      // Nothing changed: no table is read.
      const std::int64_t dv = data_version();
      if (dv == data_version_ && !wrote_) return 0;
      data_version_ = dv;
      wrote_ = false;
      std::int64_t oldest = std::numeric_limits<std::int64_t>::max();
      for (const auto& entry : subscriptions_) oldest = std::min(oldest, entry.second.seen);
      const std::vector<StoreEvent> events = read_events(oldest);
      if (events.empty()) return 0;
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
    ready();
    Transaction txn(db_, true);
    {
      Query q(db_, "SELECT 1 FROM skills WHERE object_id = ?1 AND task = ?2 AND version = ?3",
              "checking an acknowledgement");
      q.bind(1, ack.object_id).bind(2, ack.task).bind(3, ack.version);
      if (!q.step()) {
        throw StoreError(where_ + ": cannot acknowledge " + ack.object_id + "/" + ack.task +
                         " version " + std::to_string(ack.version) + ": no such version");
      }
    }
    Query(db_,
          "INSERT INTO acknowledgements (robot, object_id, task, version, time_s) "
          "VALUES (?1, ?2, ?3, ?4, ?5) ON CONFLICT (object_id, task, version, robot) "
          "DO UPDATE SET time_s = excluded.time_s",
          "storing an acknowledgement")
        .bind(1, ack.robot)
        .bind(2, ack.object_id)
        .bind(3, ack.task)
        .bind(4, ack.version)
        .bind(5, ack.time_s)
        .run();
    txn.commit();
  }

  std::vector<Acknowledgement> acknowledgements(const std::string& object_id,
                                                const std::string& task) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    std::vector<Acknowledgement> out;
    Query q(db_,
            "SELECT robot, version, time_s FROM acknowledgements "
            "WHERE object_id = ?1 AND task = ?2 ORDER BY version, robot",
            "reading acknowledgements");
    q.bind(1, object_id).bind(2, task);
    while (q.step()) {
      out.push_back(Acknowledgement{q.text(0), object_id, task, q.integer(1), q.real(2)});
    }
    return out;
  }

 private:
  static constexpr const char* kSelectSkill =
      "SELECT object_id, task, version, document, taught_by, robot, demonstrations, created_s "
      "FROM skills";

  struct Subscription {
    std::function<void(const StoreEvent&)> callback;
    std::int64_t seen = 0;
  };

  void ready() const {
    if (!db_.is_open()) throw StoreError(where_ + ": the store is not open (stopped?)");
  }

  // Brings the schema to kSchemaVersion, or refuses a file that is not an rhr store or is
  // newer than this build. One transaction: a failed migration leaves the old schema.
  void migrate() {
    Transaction txn(db_, true);
    int tables = 0;
    bool has_meta = false;
    {
      Query q(db_, "SELECT name FROM sqlite_master WHERE type = 'table'", "reading the schema");
      while (q.step()) {
        ++tables;
        if (q.text(0) == "rhr_meta") has_meta = true;
      }
    }
    int version = 0;
    if (has_meta) {
      std::string format;
      Query q(db_, "SELECT key, value FROM rhr_meta WHERE key IN ('format', 'schema_version')",
              "reading the schema version");
      while (q.step()) {
        if (q.text(0) == "format") format = q.text(1);
        if (q.text(0) == "schema_version") version = std::atoi(q.text(1).c_str());
      }
      if (format != kStoreFormat || version < 1) {
        throw StoreError(where_ +
                         ": an SQLite database but not an rhr store (rhr_meta says format '" +
                         format + "', schema version " + std::to_string(version) + ")");
      }
    } else if (tables > 0) {
      throw StoreError(where_ + ": an SQLite database but not an rhr store (it has " +
                       std::to_string(tables) + " tables of its own and no rhr_meta)");
    }
    if (version > kSchemaVersion) {
      throw StoreError(where_ + ": schema version " + std::to_string(version) +
                       " is newer than this plugin's " + std::to_string(kSchemaVersion) +
                       "; open it with a newer rhr");
    }
    for (int v = version; v < kSchemaVersion; ++v) {
      db_.exec(kMigrations[v], "migrating the schema");
      const std::string to = std::to_string(v + 1);
      Query(db_,
            "INSERT INTO rhr_meta (key, value) VALUES ('schema_version', ?1) "
            "ON CONFLICT (key) DO UPDATE SET value = excluded.value",
            "recording the schema version")
          .bind(1, to)
          .run();
    }
    txn.commit();
    if (version != kSchemaVersion) {
      log().info("{}: schema {} -> {}", where_, version, kSchemaVersion);
    }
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
    Query q(db_, "SELECT 1 FROM objects WHERE id = ?1", "checking the object");
    q.bind(1, object_id);
    if (!q.step()) {
      throw StoreError(where_ + ": cannot store skill '" + task + "' for unknown object '" +
                       object_id + "' (put_object it first)");
    }
  }

  void insert_version(const SkillRecord& r) {
    Query(db_,
          "INSERT INTO skills (object_id, task, version, document, taught_by, robot, "
          "demonstrations, created_s) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
          "storing a skill version")
        .bind(1, r.object_id)
        .bind(2, r.task)
        .bind(3, r.version)
        .bind_blob(4, r.document)
        .bind(5, r.provenance.taught_by)
        .bind(6, r.provenance.robot)
        .bind(7, static_cast<std::int64_t>(r.provenance.demonstrations))
        .bind(8, r.created_s)
        .run();
    for (const auto& [key, value] : r.provenance.figures) {
      Query(db_,
            "INSERT INTO skill_figures (object_id, task, version, key, value) "
            "VALUES (?1, ?2, ?3, ?4, ?5)",
            "storing a training figure")
          .bind(1, r.object_id)
          .bind(2, r.task)
          .bind(3, r.version)
          .bind(4, key)
          .bind(5, value)
          .run();
    }
    Query(db_, "INSERT INTO events (object_id, task, version) VALUES (?1, ?2, ?3)",
          "logging the event")
        .bind(1, r.object_id)
        .bind(2, r.task)
        .bind(3, r.version)
        .run();
  }

  std::optional<ObjectRecord> read_object(const std::string& id) const {
    ObjectRecord o;
    {
      Query q(db_, "SELECT id, name FROM objects WHERE id = ?1", "reading an object");
      q.bind(1, id);
      if (!q.step()) return std::nullopt;
      o.id = q.text(0);
      o.name = q.text(1);
    }
    Query q(db_, "SELECT key, value FROM object_attributes WHERE object_id = ?1",
            "reading attributes");
    q.bind(1, id);
    while (q.step()) o.attributes[q.text(0)] = q.text(1);
    return o;
  }

  static SkillRecord skill_from(const Query& q) {
    SkillRecord s;
    s.object_id = q.text(0);
    s.task = q.text(1);
    s.version = q.integer(2);
    s.document = q.text(3);
    s.provenance.taught_by = q.text(4);
    s.provenance.robot = q.text(5);
    s.provenance.demonstrations = static_cast<int>(q.integer(6));
    s.created_s = q.real(7);
    return s;
  }

  void read_figures(SkillRecord& s) const {
    Query q(db_,
            "SELECT key, value FROM skill_figures WHERE object_id = ?1 AND task = ?2 AND "
            "version = ?3",
            "reading training figures");
    q.bind(1, s.object_id).bind(2, s.task).bind(3, s.version);
    while (q.step()) s.provenance.figures[q.text(0)] = q.text(1);
  }

  std::optional<Behaviour> read_behaviour(const std::string& name) const {
    Behaviour b;
    {
      Query q(db_, "SELECT name, goal FROM behaviours WHERE name = ?1", "reading a behaviour");
      q.bind(1, name);
      if (!q.step()) return std::nullopt;
      b.name = q.text(0);
      b.goal = q.text(1);
    }
    Query q(db_,
            "SELECT object_id, task FROM behaviour_steps WHERE behaviour = ?1 ORDER BY position",
            "reading steps");
    q.bind(1, name);
    while (q.step()) b.steps.push_back({q.text(0), q.text(1)});
    return b;
  }

  std::vector<StoreEvent> read_events(std::int64_t after) const {
    std::vector<StoreEvent> out;
    Query q(db_,
            "SELECT sequence, object_id, task, version FROM events WHERE sequence > ?1 "
            "ORDER BY sequence",
            "reading events");
    q.bind(1, after);
    while (q.step()) out.push_back(StoreEvent{q.integer(0), q.text(1), q.text(2), q.integer(3)});
    return out;
  }

  std::int64_t max_sequence() const {
    Query q(db_, "SELECT coalesce(max(sequence), 0) FROM events", "reading the last event");
    return q.step() ? q.integer(0) : 0;
  }

  std::int64_t data_version() const {
    Query q(db_, "PRAGMA data_version", "checking for changes");
    return q.step() ? q.integer(0) : 0;
  }

  // Guards the connection, its statements and the subscriptions: a store may be called
  // from several threads.
  mutable std::mutex mutex_;
  mutable Database db_;
  std::filesystem::path path_;
  std::string where_ = "sqlite:(not configured)";
  std::size_t max_document_bytes_ = std::size_t{4} << 20;
  bool validate_ = true;
  std::map<int, Subscription> subscriptions_;
  int next_subscription_ = 1;
  std::int64_t data_version_ = 0;
  bool wrote_ = false;
};

}  // namespace

}  // namespace rhr::plugins::sqlite_store

RHR_REGISTER_COMPONENT(rhr::plugins::sqlite_store::SqliteStore, sqlite, RHR_PLUGIN_VERSION)
