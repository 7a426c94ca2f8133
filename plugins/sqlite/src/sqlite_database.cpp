#include "sqlite_database.hpp"

#include <cstdint>
#include <system_error>
#include <utility>

#include "rhr/sdk/paths.hpp"
#include "rhr/sdk/store.hpp"

namespace rhr::plugins::sqlite_store {

using sdk::StoreError;

void Database::open(const std::filesystem::path& path, bool create, int busy_timeout_ms,
                    std::string where) {
  where_ = std::move(where);
  busy_timeout_ms_ = busy_timeout_ms;
  int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX;
  if (create) flags |= SQLITE_OPEN_CREATE;
  if (!create && !std::filesystem::exists(path)) {
    throw StoreError(where_ + ": no such store file (create is false)");
  }
  // A FIFO or a device named as the store is refused, not opened (reading a FIFO waits).
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    const std::string why = sdk::data_file_problem(path, static_cast<std::uintmax_t>(-1));
    if (why.rfind("not a regular file", 0) == 0) throw StoreError(where_ + ": " + why);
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

void Database::close() noexcept {
  for (auto& entry : statements_) sqlite3_finalize(entry.second);
  statements_.clear();
  if (db_) sqlite3_close_v2(db_);
  db_ = nullptr;
}

void Database::exec(const char* sql, const char* what) {
  char* message = nullptr;
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &message);
  if (rc != SQLITE_OK) {
    const std::string why = message ? message : sqlite3_errstr(rc);
    sqlite3_free(message);
    fail(what, rc, why);
  }
}

void Database::fail(const std::string& what, int rc, const std::string& why) const {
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

void Database::fail(const std::string& what, int rc) const { fail(what, rc, sqlite3_errmsg(db_)); }

sqlite3_stmt* Database::statement(const std::string& sql) {
  auto it = statements_.find(sql);
  if (it != statements_.end()) return it->second;
  sqlite3_stmt* s = nullptr;
  const int rc = sqlite3_prepare_v3(db_, sql.c_str(), static_cast<int>(sql.size()),
                                    SQLITE_PREPARE_PERSISTENT, &s, nullptr);
  if (rc != SQLITE_OK) fail("preparing a statement", rc);
  statements_.emplace(sql, s);
  return s;
}

}  // namespace rhr::plugins::sqlite_store
