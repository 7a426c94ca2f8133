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

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "rhr/sdk/plugin.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr/sdk/store_support.hpp"
#include "sqlite_database.hpp"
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

class SqliteStore : public sdk::Store {
 public:
  static std::vector<ParamSpec> parameters() {
    std::vector<ParamSpec> specs = {
        ParamSpec::text("path", "store.sqlite")
            .describe("the store file, relative to the graph's directory"),
        ParamSpec::boolean("create", true)
            .describe("create the file (and the schema) when it does not exist"),
        ParamSpec::integer("busy_timeout_ms", 5000)
            .range(0, 600000)
            .in("ms")
            .describe("how long a write waits for another process's write to finish"),
    };
    const auto documents = sdk::DocumentPolicy::parameters();
    specs.insert(specs.end(), documents.begin(), documents.end());
    specs.push_back(ParamSpec::choice("synchronous", {"full", "normal"}, "full")
                        .describe("full: a commit survives power loss; normal: it survives a "
                                  "crash of the process only, and commits are faster"));
    return specs;
  }

  ~SqliteStore() override = default;

  void configure(const sdk::ComponentContext& context, const sdk::Params& params) override {
    Store::configure(context, params);
    path_ = context.resolve(params.get_string("path"));
    where_ = "sqlite:" + path_.string();
    documents_ = sdk::DocumentPolicy::from(params);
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
    sdk::check_object(where_, object);
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, true);
    write_object(object);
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
    // One EXISTS per attribute; the SQL text holds only parameter markers, values are bound.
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
    sdk::check_skill(where_, documents_, object_id, task, document);
    sdk::check_provenance(where_, object_id, task, provenance);
    // The version is assigned in the transaction.
    SkillRecord record{object_id, task, 0, document, provenance, sdk::store_time_s()};
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, true);
    write_upload(record);
    txn.commit();
    wrote_ = true;
    log().debug("{}: stored {}/{} version {}", where_, object_id, task, record.version);
    return record.version;
  }

  std::int64_t request_skill(const sdk::SkillRequest& request) override {
    sdk::check_request(where_, request);
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, true);
    {
      Query q(db_,
              "SELECT id FROM skill_requests WHERE object_id = ?1 AND task = ?2 AND "
              "served_version = 0 AND rejected_version = ?3 ORDER BY id LIMIT 1",
              "looking for an open request");
      q.bind(1, request.object_id).bind(2, request.task).bind(3, request.rejected_version);
      if (q.step()) return q.integer(0);
    }
    {
      Query q(db_, "SELECT 1 FROM objects WHERE id = ?1", "checking the object");
      q.bind(1, request.object_id);
      if (!q.step()) throw sdk::unknown_object_error(where_, request);
    }
    std::int64_t id = 0;
    {
      Query q(db_,
              "INSERT INTO skill_requests (object_id, task, robot, reason, rejected_version, "
              "created_s) VALUES (?1, ?2, ?3, ?4, ?5, ?6) RETURNING id",
              "filing a request");
      q.bind(1, request.object_id)
          .bind(2, request.task)
          .bind(3, request.robot)
          .bind(4, request.reason)
          .bind(5, request.rejected_version)
          .bind(6, sdk::store_time_s());
      if (!q.step()) throw StoreError(where_ + ": no request id assigned");
      id = q.integer(0);
      q.run();
    }
    txn.commit();
    log().debug("{}: request {} for {}/{} by {}", where_, id, request.object_id, request.task,
                request.robot);
    return id;
  }

  std::vector<sdk::SkillRequest> skill_requests(bool open_only) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    std::vector<sdk::SkillRequest> out;
    Query q(db_,
            std::string("SELECT id, object_id, task, robot, reason, rejected_version, created_s, "
                        "served_version, served_by FROM skill_requests") +
                (open_only ? " WHERE served_version = 0" : "") + " ORDER BY id",
            "listing requests");
    while (q.step()) {
      sdk::SkillRequest r;
      r.id = q.integer(0);
      r.object_id = q.text(1);
      r.task = q.text(2);
      r.robot = q.text(3);
      r.reason = q.text(4);
      r.rejected_version = q.integer(5);
      r.created_s = q.real(6);
      r.served_version = q.integer(7);
      r.served_by = q.text(8);
      r.open = r.served_version == 0;
      out.push_back(std::move(r));
    }
    return out;
  }

  std::int64_t serve_request(std::int64_t request_id, const std::string& document,
                             const Provenance& provenance) override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    // One transaction: a refused upload leaves the request open and no version used up.
    Transaction txn(db_, true);
    SkillRecord record;
    {
      Query q(db_, "SELECT object_id, task, served_version FROM skill_requests WHERE id = ?1",
              "reading a request");
      q.bind(1, request_id);
      if (!q.step()) throw sdk::closed_request_error(where_, request_id, false);
      if (q.integer(2) != 0) throw sdk::closed_request_error(where_, request_id, true);
      record.object_id = q.text(0);
      record.task = q.text(1);
    }
    sdk::check_skill(where_, documents_, record.object_id, record.task, document);
    sdk::check_provenance(where_, record.object_id, record.task, provenance);
    record.document = document;
    record.provenance = provenance;
    record.created_s = sdk::store_time_s();
    write_upload(record);
    Query(db_, "UPDATE skill_requests SET served_version = ?1, served_by = ?2 WHERE id = ?3",
          "closing a request")
        .bind(1, record.version)
        .bind(2, provenance.taught_by)
        .bind(3, request_id)
        .run();
    txn.commit();
    wrote_ = true;
    log().debug("{}: request {} served by {}/{} version {}", where_, request_id, record.object_id,
                record.task, record.version);
    return record.version;
  }

  void restore_skill(const SkillRecord& record) override {
    sdk::check_restore(where_, documents_, record);
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, true);
    write_restored(record);
    txn.commit();
    wrote_ = true;
  }

  void import_contents(const sdk::StoreContents& contents) override {
    sdk::check_contents(where_, documents_, contents);
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    // One transaction: any refusal or failure below rolls back everything before it.
    Transaction txn(db_, true);
    for (const auto& object : contents.objects) write_object(object);
    for (const auto& record : contents.versions) write_restored(record);
    for (const auto& ack : contents.acknowledgements) write_acknowledgement(ack);
    for (const auto& behaviour : contents.behaviours) write_behaviour(behaviour);
    txn.commit();
    wrote_ = true;
    log().debug("{}: imported {} objects, {} versions, {} acknowledgements, {} behaviours", where_,
                contents.objects.size(), contents.versions.size(), contents.acknowledgements.size(),
                contents.behaviours.size());
  }

  sdk::StoreDamage find_damage() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, false);
    sdk::StoreDamage damage;
    {
      Query q(db_,
              "SELECT object_id, task, version, taught_by, robot, demonstrations, created_s "
              "FROM skills s WHERE NOT EXISTS (SELECT 1 FROM objects o WHERE o.id = s.object_id) "
              "ORDER BY object_id, task, version",
              "looking for orphaned skills");
      while (q.step()) {
        SkillRecord r;
        r.object_id = q.text(0);
        r.task = q.text(1);
        r.version = q.integer(2);
        r.provenance.taught_by = q.text(3);
        r.provenance.robot = q.text(4);
        r.provenance.demonstrations = static_cast<int>(q.integer(5));
        r.created_s = q.real(6);
        damage.orphaned_skills.push_back(std::move(r));
      }
    }
    {
      Query q(db_,
              "SELECT robot, object_id, task, version, time_s FROM acknowledgements a "
              "WHERE NOT EXISTS (SELECT 1 FROM skills s WHERE s.object_id = a.object_id AND "
              "s.task = a.task AND s.version = a.version) ORDER BY object_id, task, version, robot",
              "looking for orphaned acknowledgements");
      while (q.step()) {
        damage.orphaned_acknowledgements.push_back(
            Acknowledgement{q.text(0), q.text(1), q.text(2), q.integer(3), q.real(4)});
      }
    }
    {
      // Pages, b-trees and every index against its table; "ok" when sound.
      Query q(db_, "PRAGMA integrity_check", "checking the file's integrity");
      while (q.step()) {
        if (q.text(0) != "ok") damage.faults.push_back("integrity_check: " + q.text(0));
      }
    }
    return damage;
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
    sdk::check_behaviour(where_, behaviour);
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, true);
    write_behaviour(behaviour);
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
    return subscribers_.add(std::move(callback), max_sequence());
  }

  void unsubscribe(int subscription) override { subscribers_.remove(subscription); }

  std::size_t poll_notifications() override {
    std::vector<sdk::StoreSubscribers::Batch> due;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (subscribers_.empty() || !db_.is_open()) return 0;
      // data_version changes when another connection commits; our own commits set wrote_.
      // Nothing changed: no table is read.
      const std::int64_t dv = data_version();
      if (dv == data_version_ && !wrote_) return 0;
      data_version_ = dv;
      wrote_ = false;
      due = subscribers_.take(read_events(subscribers_.oldest_seen()));
    }
    // Callbacks run unlocked, so they may call the store.
    return subscribers_.deliver(due);
  }

  void acknowledge(const Acknowledgement& ack) override {
    sdk::check_acknowledgement(where_, ack);
    std::lock_guard<std::mutex> lock(mutex_);
    ready();
    Transaction txn(db_, true);
    write_acknowledgement(ack);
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

  // The writes of one call each, inside the caller's write transaction.

  void write_object(const ObjectRecord& object) {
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
  }

  // Assigns the next version of the record's skill and stores it.
  void write_upload(SkillRecord& record) {
    require_object(record.object_id, record.task);
    {
      Query head(db_,
                 "INSERT INTO skill_heads (object_id, task, latest) VALUES (?1, ?2, 1) "
                 "ON CONFLICT (object_id, task) DO UPDATE SET latest = latest + 1 "
                 "RETURNING latest",
                 "assigning a version");
      head.bind(1, record.object_id).bind(2, record.task);
      if (!head.step()) throw StoreError(where_ + ": no version assigned");
      record.version = head.integer(0);
      head.run();
    }
    insert_version(record);
  }

  void write_restored(const SkillRecord& record) {
    require_object(record.object_id, record.task);
    std::int64_t latest = 0;
    {
      Query q(db_, "SELECT latest FROM skill_heads WHERE object_id = ?1 AND task = ?2",
              "reading a version");
      q.bind(1, record.object_id).bind(2, record.task);
      if (q.step()) latest = q.integer(0);
    }
    sdk::check_restore_above(where_, record, latest);
    Query(db_,
          "INSERT INTO skill_heads (object_id, task, latest) VALUES (?1, ?2, ?3) "
          "ON CONFLICT (object_id, task) DO UPDATE SET latest = excluded.latest",
          "restoring a version")
        .bind(1, record.object_id)
        .bind(2, record.task)
        .bind(3, record.version)
        .run();
    insert_version(record);
  }

  void write_acknowledgement(const Acknowledgement& ack) {
    {
      Query q(db_, "SELECT 1 FROM skills WHERE object_id = ?1 AND task = ?2 AND version = ?3",
              "checking an acknowledgement");
      q.bind(1, ack.object_id).bind(2, ack.task).bind(3, ack.version);
      if (!q.step()) throw sdk::unknown_version_error(where_, ack);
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
  }

  void write_behaviour(const Behaviour& behaviour) {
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
  }

  void require_object(const std::string& object_id, const std::string& task) {
    Query q(db_, "SELECT 1 FROM objects WHERE id = ?1", "checking the object");
    q.bind(1, object_id);
    if (!q.step()) throw sdk::unknown_object_error(where_, object_id, task);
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

  // Guards the connection, its statements and what poll_notifications() last saw: a store
  // may be called from several threads (the subscribers guard themselves).
  mutable std::mutex mutex_;
  mutable Database db_;
  std::filesystem::path path_;
  std::string where_ = "sqlite:(not configured)";
  sdk::DocumentPolicy documents_;
  sdk::StoreSubscribers subscribers_;
  std::int64_t data_version_ = 0;
  bool wrote_ = false;
};

}  // namespace

}  // namespace rhr::plugins::sqlite_store

RHR_REGISTER_COMPONENT(rhr::plugins::sqlite_store::SqliteStore, sqlite, RHR_PLUGIN_VERSION)
