// The postgres store's records: objects with their attributes, skill versions with their
// provenance and figures, behaviours with their steps, and acknowledgements. A record and
// its parts are read in one statement, so in one snapshot.

#include <algorithm>
#include <utility>

#include "postgres_store.hpp"

namespace rhr::plugins::postgres_store {

using sdk::Acknowledgement;
using sdk::Behaviour;
using sdk::ObjectRecord;
using sdk::Provenance;
using sdk::SkillRecord;

namespace {

// The rows of `s` (skills) followed by their figures, in one statement and one snapshot.
constexpr const char* kSkillsUnion =
    "SELECT 0 AS part, object_id, task, version, document, taught_by, robot, demonstrations, "
    "created_s, NULL::text AS key, NULL::text AS value FROM s UNION ALL SELECT 1, f.object_id, "
    "f.task, f.version, NULL, NULL, NULL, NULL, NULL, f.key, f.value FROM skill_figures f "
    "JOIN s USING (object_id, task, version) ORDER BY part, task, version";
constexpr const char* kSelectBehaviours =
    "SELECT b.name, b.goal, s.object_id, s.task FROM behaviours b LEFT JOIN behaviour_steps s "
    "ON s.behaviour = b.name";
constexpr const char* kSelectObjects =
    "SELECT o.id, o.name, a.key, a.value FROM objects o LEFT JOIN object_attributes a ON "
    "a.object_id = o.id";

std::string skills_query(const std::string& where) {
  return "WITH s AS MATERIALIZED (SELECT object_id, task, version, document, taught_by, robot, "
         "demonstrations, created_s FROM skills " +
         where + ") " + kSkillsUnion;
}

std::vector<ObjectRecord> objects_from(const Result& r) {
  std::vector<ObjectRecord> out;
  for (int i = 0; i < r.rows(); ++i) {
    const std::string id = r.text(i, 0);
    if (out.empty() || out.back().id != id) out.push_back(ObjectRecord{id, r.text(i, 1), {}});
    if (!r.null(i, 2)) out.back().attributes[r.text(i, 2)] = r.text(i, 3);
  }
  return out;
}

std::vector<SkillRecord> skills_from(const Result& r) {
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

std::vector<Behaviour> behaviours_from(const Result& r) {
  std::vector<Behaviour> out;
  for (int i = 0; i < r.rows(); ++i) {
    const std::string name = r.text(i, 0);
    if (out.empty() || out.back().name != name) out.push_back(Behaviour{name, r.text(i, 1), {}});
    if (!r.null(i, 2)) out.back().steps.push_back({r.text(i, 2), r.text(i, 3)});
  }
  return out;
}

}  // namespace

void PostgresStore::put_object(const ObjectRecord& object) {
  sdk::check_object(where_, object);
  std::lock_guard<std::mutex> lock(mutex_);
  write([&] {
    write_object(object);
    return 0;
  });
}

void PostgresStore::write_object(const ObjectRecord& object) {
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
}

std::optional<ObjectRecord> PostgresStore::get_object(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  auto objects = objects_from(db_.run(std::string(kSelectObjects) + " WHERE o.id = $1",
                                      Args().text(id), "reading an object"));
  if (objects.empty()) return std::nullopt;
  return objects.front();
}

std::vector<ObjectRecord> PostgresStore::find_objects(
    const std::map<std::string, std::string>& attributes) const {
  // One EXISTS per attribute; the SQL text holds only parameter markers, values are bound.
  std::string sql = std::string(kSelectObjects) + " WHERE TRUE";
  Args args;
  int n = 1;
  for (const auto& [key, value] : attributes) {
    sql += " AND EXISTS (SELECT 1 FROM object_attributes m WHERE m.object_id = o.id AND m.key = $" +
           std::to_string(n) + " AND m.value = $" + std::to_string(n + 1) + ")";
    n += 2;
    args.text(key).text(value);
  }
  sql += " ORDER BY o.id COLLATE \"C\"";  // byte order, as store.hpp says
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  return objects_from(db_.run(sql, args, "finding objects"));
}

bool PostgresStore::remove_object(const std::string& id) {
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

std::int64_t PostgresStore::upload_skill(const std::string& object_id, const std::string& task,
                                         const std::string& document,
                                         const Provenance& provenance) {
  sdk::check_skill(where_, documents_, object_id, task, document);
  sdk::check_provenance(where_, object_id, task, provenance);
  // The version and the time are assigned in the transaction.
  SkillRecord record{object_id, task, 0, document, provenance, 0};
  std::lock_guard<std::mutex> lock(mutex_);
  const std::int64_t version = write([&] {
    write_upload(record);
    log_event(record);
    return record.version;
  });
  wrote_ = true;
  log().debug("{}: stored {}/{} version {}", where_, object_id, task, version);
  return version;
}

void PostgresStore::write_upload(SkillRecord& record) {
  require_object(record.object_id, record.task);
  // The upsert locks the head row until commit: concurrent uploads of this skill wait
  // here and each gets the next number.
  record.version =
      db_.run(
             "INSERT INTO skill_heads (object_id, task, latest) VALUES ($1, $2, 1) "
             "ON CONFLICT (object_id, task) DO UPDATE SET latest = skill_heads.latest + 1 "
             "RETURNING latest",
             Args().text(record.object_id).text(record.task), "assigning a version")
          .integer(0, 0);
  record.created_s = sdk::store_time_s();
  insert_version(record);
}

std::int64_t PostgresStore::request_skill(const sdk::SkillRequest& request) {
  sdk::check_request(where_, request);
  std::lock_guard<std::mutex> lock(mutex_);
  const std::int64_t id = write([&]() -> std::int64_t {
    // The object's row lock orders two robots filing the same request at once.
    const Result object = db_.run("SELECT 1 FROM objects WHERE id = $1 FOR UPDATE",
                                  Args().text(request.object_id), "checking the object");
    if (object.rows() == 0) throw sdk::unknown_object_error(where_, request);
    const Result open = db_.run(
        "SELECT id FROM skill_requests WHERE object_id = $1 AND task = $2 AND served_version = 0 "
        "AND rejected_version = $3 ORDER BY id LIMIT 1",
        Args().text(request.object_id).text(request.task).text(request.rejected_version),
        "looking for an open request");
    if (open.rows() > 0) return open.integer(0, 0);
    return db_
        .run(
            "INSERT INTO skill_requests (object_id, task, robot, reason, rejected_version, "
            "created_s) VALUES ($1, $2, $3, $4, $5, $6) RETURNING id",
            Args()
                .text(request.object_id)
                .text(request.task)
                .text(request.robot)
                .text(request.reason)
                .text(request.rejected_version)
                .text(sdk::store_time_s()),
            "filing a request")
        .integer(0, 0);
  });
  log().debug("{}: request {} for {}/{} by {}", where_, id, request.object_id, request.task,
              request.robot);
  return id;
}

std::vector<sdk::SkillRequest> PostgresStore::skill_requests(bool open_only) const {
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  const Result r = db_.run(std::string("SELECT id, object_id, task, robot, reason, "
                                       "rejected_version, created_s, served_version, served_by "
                                       "FROM skill_requests") +
                               (open_only ? " WHERE served_version = 0" : "") + " ORDER BY id",
                           Args(), "listing requests");
  std::vector<sdk::SkillRequest> out;
  for (int i = 0; i < r.rows(); ++i) {
    sdk::SkillRequest q;
    q.id = r.integer(i, 0);
    q.object_id = r.text(i, 1);
    q.task = r.text(i, 2);
    q.robot = r.text(i, 3);
    q.reason = r.text(i, 4);
    q.rejected_version = r.integer(i, 5);
    q.created_s = r.real(i, 6);
    q.served_version = r.integer(i, 7);
    q.served_by = r.text(i, 8);
    q.open = q.served_version == 0;
    out.push_back(std::move(q));
  }
  return out;
}

std::int64_t PostgresStore::serve_request(std::int64_t request_id, const std::string& document,
                                          const Provenance& provenance) {
  std::lock_guard<std::mutex> lock(mutex_);
  // One transaction: a refused upload leaves the request open and no version used up.
  const std::int64_t version = write([&] {
    const Result q = db_.run(
        "SELECT object_id, task, served_version FROM skill_requests WHERE id = $1 "
        "FOR UPDATE",
        Args().text(request_id), "reading a request");
    if (q.rows() == 0) throw sdk::closed_request_error(where_, request_id, false);
    if (q.integer(0, 2) != 0) throw sdk::closed_request_error(where_, request_id, true);
    SkillRecord record{q.text(0, 0), q.text(0, 1), 0, document, provenance, 0};
    sdk::check_skill(where_, documents_, record.object_id, record.task, document);
    sdk::check_provenance(where_, record.object_id, record.task, provenance);
    write_upload(record);
    db_.run("UPDATE skill_requests SET served_version = $1, served_by = $2 WHERE id = $3",
            Args().text(record.version).text(provenance.taught_by).text(request_id),
            "closing a request");
    log_event(record);
    return record.version;
  });
  wrote_ = true;
  log().debug("{}: request {} served with version {}", where_, request_id, version);
  return version;
}

void PostgresStore::restore_skill(const SkillRecord& record) {
  sdk::check_restore(where_, documents_, record);
  std::lock_guard<std::mutex> lock(mutex_);
  write([&] {
    write_restored(record);
    log_event(record);
    return 0;
  });
  wrote_ = true;
}

void PostgresStore::write_restored(const SkillRecord& record) {
  require_object(record.object_id, record.task);
  const Result head =
      db_.run("SELECT latest FROM skill_heads WHERE object_id = $1 AND task = $2 FOR UPDATE",
              Args().text(record.object_id).text(record.task), "reading a version");
  sdk::check_restore_above(where_, record, head.rows() ? head.integer(0, 0) : 0);
  db_.run(
      "INSERT INTO skill_heads (object_id, task, latest) VALUES ($1, $2, $3) "
      "ON CONFLICT (object_id, task) DO UPDATE SET latest = excluded.latest",
      Args().text(record.object_id).text(record.task).text(record.version), "restoring a version");
  insert_version(record);
}

void PostgresStore::import_contents(const sdk::StoreContents& contents) {
  sdk::check_contents(where_, documents_, contents);
  std::lock_guard<std::mutex> lock(mutex_);
  // One transaction: any refusal or failure below rolls back everything before it.
  write([&] {
    for (const auto& object : contents.objects) write_object(object);
    for (const auto& record : contents.versions) write_restored(record);
    for (const auto& ack : contents.acknowledgements) write_acknowledgement(ack);
    for (const auto& behaviour : contents.behaviours) write_behaviour(behaviour);
    // Last, so the event counter is locked only until the commit.
    for (const auto& record : contents.versions) log_event(record);
    return 0;
  });
  wrote_ = true;
  log().debug("{}: imported {} objects, {} versions, {} acknowledgements, {} behaviours", where_,
              contents.objects.size(), contents.versions.size(), contents.acknowledgements.size(),
              contents.behaviours.size());
}

sdk::StoreDamage PostgresStore::find_damage() const {
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  sdk::StoreDamage damage;
  const Result skills = db_.run(
      "SELECT object_id, task, version, taught_by, robot, demonstrations, created_s FROM skills s "
      "WHERE NOT EXISTS (SELECT 1 FROM objects o WHERE o.id = s.object_id) "
      "ORDER BY object_id, task, version",
      Args(), "looking for orphaned skills");
  for (int i = 0; i < skills.rows(); ++i) {
    SkillRecord r;
    r.object_id = skills.text(i, 0);
    r.task = skills.text(i, 1);
    r.version = skills.integer(i, 2);
    r.provenance.taught_by = skills.text(i, 3);
    r.provenance.robot = skills.text(i, 4);
    r.provenance.demonstrations = static_cast<int>(skills.integer(i, 5));
    r.created_s = skills.real(i, 6);
    damage.orphaned_skills.push_back(std::move(r));
  }
  const Result acks = db_.run(
      "SELECT robot, object_id, task, version, time_s FROM acknowledgements a WHERE NOT EXISTS "
      "(SELECT 1 FROM skills s WHERE s.object_id = a.object_id AND s.task = a.task AND "
      "s.version = a.version) ORDER BY object_id, task, version, robot",
      Args(), "looking for orphaned acknowledgements");
  for (int i = 0; i < acks.rows(); ++i) {
    damage.orphaned_acknowledgements.push_back(Acknowledgement{
        acks.text(i, 0), acks.text(i, 1), acks.text(i, 2), acks.integer(i, 3), acks.real(i, 4)});
  }
  return damage;
}

std::optional<SkillRecord> PostgresStore::download_skill(
    const std::string& object_id, const std::string& task,
    std::optional<std::int64_t> version) const {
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

std::vector<std::int64_t> PostgresStore::skill_versions(const std::string& object_id,
                                                        const std::string& task) const {
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  const Result r =
      db_.run("SELECT version FROM skills WHERE object_id = $1 AND task = $2 ORDER BY version",
              Args().text(object_id).text(task), "listing versions");
  std::vector<std::int64_t> out;
  for (int i = 0; i < r.rows(); ++i) out.push_back(r.integer(i, 0));
  return out;
}

std::vector<SkillRecord> PostgresStore::list_skills(const std::string& object_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  auto out = skills_from(db_.run(
      "WITH s AS MATERIALIZED (SELECT DISTINCT ON (task) object_id, task, version, document, "
      "taught_by, robot, demonstrations, created_s FROM skills WHERE object_id = $1 "
      "ORDER BY task, version DESC) " +
          std::string(kSkillsUnion),
      Args().text(object_id), "listing skills"));
  // By task in byte order (store.hpp), whatever the database's collation.
  std::sort(out.begin(), out.end(),
            [](const SkillRecord& a, const SkillRecord& b) { return a.task < b.task; });
  return out;
}

void PostgresStore::require_object(const std::string& object_id, const std::string& task) {
  // KEY SHARE: the object cannot be removed until this transaction ends.
  if (db_.run("SELECT 1 FROM objects WHERE id = $1 FOR KEY SHARE", Args().text(object_id),
              "checking the object")
          .rows() == 0) {
    throw sdk::unknown_object_error(where_, object_id, task);
  }
}

void PostgresStore::insert_version(const SkillRecord& r) {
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
}

void PostgresStore::log_event(const SkillRecord& r) {
  db_.run(
      "WITH c AS (UPDATE event_counter SET value = value + 1 RETURNING value), "
      "e AS (INSERT INTO events (sequence, object_id, task, version) "
      "SELECT value, $1, $2, $3 FROM c RETURNING sequence) "
      "SELECT pg_notify($4, sequence::text) FROM e",
      Args().text(r.object_id).text(r.task).text(r.version).text(channel_), "logging the event");
}

void PostgresStore::put_behaviour(const Behaviour& behaviour) {
  sdk::check_behaviour(where_, behaviour);
  std::lock_guard<std::mutex> lock(mutex_);
  write([&] {
    write_behaviour(behaviour);
    return 0;
  });
}

void PostgresStore::write_behaviour(const Behaviour& behaviour) {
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
}

std::optional<Behaviour> PostgresStore::get_behaviour(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  auto found = behaviours_from(
      db_.run(std::string(kSelectBehaviours) + " WHERE b.name = $1 ORDER BY b.name, s.position",
              Args().text(name), "reading a behaviour"));
  if (found.empty()) return std::nullopt;
  return found.front();
}

bool PostgresStore::remove_behaviour(const std::string& name) {
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  // One statement: the steps go by cascade in the same implicit transaction.
  return db_.run("DELETE FROM behaviours WHERE name = $1", Args().text(name),
                 "removing a behaviour")
             .affected() > 0;
}

std::vector<Behaviour> PostgresStore::list_behaviours() const {
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  return behaviours_from(
      db_.run(std::string(kSelectBehaviours) + " ORDER BY b.name COLLATE \"C\", s.position", Args(),
              "listing behaviours"));
}

void PostgresStore::acknowledge(const Acknowledgement& ack) {
  sdk::check_acknowledgement(where_, ack);
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  write_acknowledgement(ack);
}

void PostgresStore::write_acknowledgement(const Acknowledgement& ack) {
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
  if (stored == 0) throw sdk::unknown_version_error(where_, ack);
}

std::vector<Acknowledgement> PostgresStore::acknowledgements(const std::string& object_id,
                                                             const std::string& task) const {
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  const Result r = db_.run(
      "SELECT robot, version, time_s FROM acknowledgements WHERE object_id = $1 AND task = $2 "
      "ORDER BY version, robot COLLATE \"C\"",
      Args().text(object_id).text(task), "reading acknowledgements");
  std::vector<Acknowledgement> out;
  for (int i = 0; i < r.rows(); ++i) {
    out.push_back(Acknowledgement{r.text(i, 0), object_id, task, r.integer(i, 1), r.real(i, 2)});
  }
  return out;
}

}  // namespace rhr::plugins::postgres_store
