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
//
// This file: parameters, configuration, transactions and the schema.

#include "postgres_store.hpp"

#include <cstdlib>
#include <regex>

#include "postgres_schema.hpp"
#include "rhr/sdk/plugin.hpp"

namespace rhr::plugins::postgres_store {

using sdk::ParamSpec;
using sdk::StoreError;

std::vector<ParamSpec> PostgresStore::parameters() {
  std::vector<ParamSpec> specs = {
      ParamSpec::required("url", sdk::ParamType::String)
          .describe("libpq connection string or URL, e.g. postgresql://user@host:5432/db"),
      ParamSpec::text("schema", "rhr")
          .describe("PostgreSQL schema holding this store's tables ([a-z_][a-z0-9_]*, at "
                    "most 40 characters); several stores may share a database"),
      ParamSpec::integer("connect_timeout_s", 5)
          .range(1, 600)
          .in("s")
          .describe("how long connecting may take"),
  };
  const auto documents = sdk::DocumentPolicy::parameters();
  specs.insert(specs.end(), documents.begin(), documents.end());
  specs.push_back(ParamSpec::integer("catchup_interval_ms", 1000)
                      .range(10, 3600000)
                      .in("ms")
                      .describe("poll_notifications reads the event log at least this often "
                                "even without a NOTIFY, in case the listening connection was "
                                "lost"));
  return specs;
}

void PostgresStore::configure(const sdk::ComponentContext& context, const sdk::Params& params) {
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
  documents_ = sdk::DocumentPolicy::from(params);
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

void PostgresStore::stop() noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  listen_.close();
  db_.close();
}

void PostgresStore::rollback() noexcept {
  if (db_.handle() && PQstatus(db_.handle()) == CONNECTION_OK) {
    PQclear(PQexec(db_.handle(), "ROLLBACK"));
  }
}

void PostgresStore::migrate() {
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

}  // namespace rhr::plugins::postgres_store

RHR_REGISTER_COMPONENT(rhr::plugins::postgres_store::PostgresStore, postgres, RHR_PLUGIN_VERSION)
