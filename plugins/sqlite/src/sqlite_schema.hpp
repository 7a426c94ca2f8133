#pragma once
// The SQLite store's schema as a list of migrations: migration i takes a database from
// schema version i to i + 1. A new store runs them all; an older one runs the rest, in one
// transaction. Shared with the tests, which build old databases from it.

#include <cstddef>

namespace rhr::plugins::sqlite_store {

/// Written to rhr_meta.format, so an rhr store is told apart from other SQLite files.
inline constexpr const char* kStoreFormat = "rhr-store";

inline constexpr const char* kMigrations[] = {
    // 0 -> 1: the tables.
    R"sql(
CREATE TABLE rhr_meta (key TEXT PRIMARY KEY, value TEXT NOT NULL) WITHOUT ROWID;
CREATE TABLE objects (id TEXT PRIMARY KEY, name TEXT NOT NULL) WITHOUT ROWID;
CREATE TABLE object_attributes (
  object_id TEXT NOT NULL REFERENCES objects(id) ON DELETE CASCADE,
  key TEXT NOT NULL,
  value TEXT NOT NULL,
  PRIMARY KEY (object_id, key)) WITHOUT ROWID;
-- The last version of each skill, kept when the skill is removed, so versions never repeat.
CREATE TABLE skill_heads (
  object_id TEXT NOT NULL,
  task TEXT NOT NULL,
  latest INTEGER NOT NULL,
  PRIMARY KEY (object_id, task)) WITHOUT ROWID;
CREATE TABLE skills (
  object_id TEXT NOT NULL REFERENCES objects(id) ON DELETE CASCADE,
  task TEXT NOT NULL,
  version INTEGER NOT NULL,
  document BLOB NOT NULL,
  taught_by TEXT NOT NULL,
  robot TEXT NOT NULL,
  demonstrations INTEGER NOT NULL,
  created_s REAL NOT NULL,
  PRIMARY KEY (object_id, task, version));
CREATE TABLE skill_figures (
  object_id TEXT NOT NULL,
  task TEXT NOT NULL,
  version INTEGER NOT NULL,
  key TEXT NOT NULL,
  value TEXT NOT NULL,
  PRIMARY KEY (object_id, task, version, key),
  FOREIGN KEY (object_id, task, version) REFERENCES skills(object_id, task, version)
    ON DELETE CASCADE) WITHOUT ROWID;
-- AUTOINCREMENT: sequences are never reused, even after the newest rows are deleted.
CREATE TABLE events (
  sequence INTEGER PRIMARY KEY AUTOINCREMENT,
  object_id TEXT NOT NULL,
  task TEXT NOT NULL,
  version INTEGER NOT NULL);
CREATE TABLE acknowledgements (
  robot TEXT NOT NULL,
  object_id TEXT NOT NULL,
  task TEXT NOT NULL,
  version INTEGER NOT NULL,
  time_s REAL NOT NULL);
CREATE TABLE behaviours (name TEXT PRIMARY KEY, goal TEXT NOT NULL) WITHOUT ROWID;
CREATE TABLE behaviour_steps (
  behaviour TEXT NOT NULL REFERENCES behaviours(name) ON DELETE CASCADE,
  position INTEGER NOT NULL,
  object_id TEXT NOT NULL,
  task TEXT NOT NULL,
  PRIMARY KEY (behaviour, position)) WITHOUT ROWID;
INSERT INTO rhr_meta (key, value) VALUES ('format', 'rhr-store');
)sql",
    // 1 -> 2: a robot acknowledges a version once (the latest time wins), and lookups of
    // objects by attribute use an index.
    R"sql(
DELETE FROM acknowledgements WHERE rowid NOT IN (
  SELECT max(rowid) FROM acknowledgements GROUP BY robot, object_id, task, version);
CREATE UNIQUE INDEX acknowledgements_once
  ON acknowledgements (object_id, task, version, robot);
CREATE INDEX object_attributes_by_value ON object_attributes (key, value);
)sql",
    // 2 -> 3: robots' requests for skills (rhr.store 1.3); open while served_version is 0.
    R"sql(
CREATE TABLE skill_requests (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  object_id TEXT NOT NULL REFERENCES objects(id) ON DELETE CASCADE,
  task TEXT NOT NULL,
  robot TEXT NOT NULL,
  reason TEXT NOT NULL,
  rejected_version INTEGER NOT NULL,
  created_s REAL NOT NULL,
  served_version INTEGER NOT NULL DEFAULT 0,
  served_by TEXT NOT NULL DEFAULT '');
CREATE INDEX skill_requests_by_skill ON skill_requests (object_id, task, served_version);
)sql",
};

/// The schema version this build writes and the newest it opens.
inline constexpr int kSchemaVersion =
    static_cast<int>(sizeof(kMigrations) / sizeof(kMigrations[0]));

}  // namespace rhr::plugins::sqlite_store
