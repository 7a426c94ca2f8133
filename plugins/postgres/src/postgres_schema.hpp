#pragma once
// The PostgreSQL store's schema as a list of migrations: migration i takes a schema from
// version i to i + 1. Every store lives in its own PostgreSQL schema (parameter
// `schema`), so several stores can share one database.

namespace rhr::plugins::postgres_store {

/// Written to rhr_meta.format, so an rhr store is told apart from other tables.
inline constexpr const char* kStoreFormat = "rhr-store";

inline constexpr const char* kMigrations[] = {
    // 0 -> 1: the tables.
    R"sql(
CREATE TABLE rhr_meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE objects (id TEXT PRIMARY KEY, name TEXT NOT NULL);
CREATE TABLE object_attributes (
  object_id TEXT NOT NULL REFERENCES objects(id) ON DELETE CASCADE,
  key TEXT NOT NULL,
  value TEXT NOT NULL,
  PRIMARY KEY (object_id, key));
CREATE INDEX object_attributes_by_value ON object_attributes (key, value);
-- The last version of each skill; its row lock orders concurrent uploads of one skill, and
-- it stays when the skill is removed, so versions never repeat.
CREATE TABLE skill_heads (
  object_id TEXT NOT NULL,
  task TEXT NOT NULL,
  latest BIGINT NOT NULL,
  PRIMARY KEY (object_id, task));
CREATE TABLE skills (
  object_id TEXT NOT NULL REFERENCES objects(id) ON DELETE CASCADE,
  task TEXT NOT NULL,
  version BIGINT NOT NULL,
  document BYTEA NOT NULL,
  taught_by TEXT NOT NULL,
  robot TEXT NOT NULL,
  demonstrations INTEGER NOT NULL,
  created_s DOUBLE PRECISION NOT NULL,
  PRIMARY KEY (object_id, task, version));
CREATE TABLE skill_figures (
  object_id TEXT NOT NULL,
  task TEXT NOT NULL,
  version BIGINT NOT NULL,
  key TEXT NOT NULL,
  value TEXT NOT NULL,
  PRIMARY KEY (object_id, task, version, key),
  FOREIGN KEY (object_id, task, version) REFERENCES skills(object_id, task, version)
    ON DELETE CASCADE);
-- One row. A writer takes the next sequence from it just before committing and holds its
-- lock until the commit, so sequences become visible in order: a reader that has seen
-- sequence n never sees a smaller one appear later (a SERIAL would not promise that).
CREATE TABLE event_counter (
  only_row BOOLEAN PRIMARY KEY DEFAULT TRUE CHECK (only_row),
  value BIGINT NOT NULL);
INSERT INTO event_counter (only_row, value) VALUES (TRUE, 0);
CREATE TABLE events (
  sequence BIGINT PRIMARY KEY,
  object_id TEXT NOT NULL,
  task TEXT NOT NULL,
  version BIGINT NOT NULL);
CREATE TABLE acknowledgements (
  robot TEXT NOT NULL,
  object_id TEXT NOT NULL,
  task TEXT NOT NULL,
  version BIGINT NOT NULL,
  time_s DOUBLE PRECISION NOT NULL,
  PRIMARY KEY (object_id, task, version, robot));
CREATE TABLE behaviours (name TEXT PRIMARY KEY, goal TEXT NOT NULL);
CREATE TABLE behaviour_steps (
  behaviour TEXT NOT NULL REFERENCES behaviours(name) ON DELETE CASCADE,
  position INTEGER NOT NULL,
  object_id TEXT NOT NULL,
  task TEXT NOT NULL,
  PRIMARY KEY (behaviour, position));
INSERT INTO rhr_meta (key, value) VALUES ('format', 'rhr-store');
)sql",
    // 1 -> 2: robots' requests for skills (rhr.store 1.3); open while served_version is 0.
    R"sql(
CREATE TABLE skill_requests (
  id BIGSERIAL PRIMARY KEY,
  object_id TEXT NOT NULL REFERENCES objects(id) ON DELETE CASCADE,
  task TEXT NOT NULL,
  robot TEXT NOT NULL,
  reason TEXT NOT NULL,
  rejected_version BIGINT NOT NULL,
  created_s DOUBLE PRECISION NOT NULL,
  served_version BIGINT NOT NULL DEFAULT 0,
  served_by TEXT NOT NULL DEFAULT '');
CREATE INDEX skill_requests_by_skill ON skill_requests (object_id, task, served_version);
)sql",
};

/// The schema version this build writes and the newest it opens.
inline constexpr int kSchemaVersion =
    static_cast<int>(sizeof(kMigrations) / sizeof(kMigrations[0]));

}  // namespace rhr::plugins::postgres_store
