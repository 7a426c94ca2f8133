#include "sqlite_database.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <system_error>
#include <utility>

#include "rhr/sdk/paths.hpp"
#include "rhr/sdk/store.hpp"

namespace rhr::plugins::sqlite_store {

using sdk::StoreError;

namespace {

// Every SQLite database file begins with these 16 bytes, in a 100-byte header.
constexpr char kSqliteMagic[] = "SQLite format 3";
constexpr std::size_t kSqliteHeaderBytes = 100;

// Why `path`, which exists, is not an SQLite database file; "" when it may be one. Reads
// at most the header, never changes the file.
std::string not_a_database(const std::filesystem::path& path) {
  // A FIFO or a device is refused without being opened (reading a FIFO waits).
  const std::string why = sdk::data_file_problem(path, static_cast<std::uintmax_t>(-1));
  if (!why.empty()) return why;
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return "cannot look at it: " + ec.message();
  char header[sizeof kSqliteMagic] = {};
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::string("cannot read it: ") + std::strerror(errno);
  in.read(header, sizeof header);
  if (size < kSqliteHeaderBytes || in.gcount() != static_cast<std::streamsize>(sizeof header) ||
      std::memcmp(header, kSqliteMagic, sizeof header) != 0) {
    return "not an SQLite database (" + std::to_string(size) + (size == 1 ? " byte" : " bytes") +
           ", without the 100-byte header that begins 'SQLite format 3'); left untouched";
  }
  return "";
}

}  // namespace

void Database::open(const std::filesystem::path& path, bool create, int busy_timeout_ms,
                    std::string where) {
  where_ = std::move(where);
  busy_timeout_ms_ = busy_timeout_ms;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    if (!create) throw StoreError(where_ + ": no such store file (create is false)");
    create_file(path);
  }
  // SQLite would take an empty or short file for an empty database and write to it: only
  // a path that did not exist is created, above.
  const std::string problem = not_a_database(path);
  if (!problem.empty()) throw StoreError(where_ + ": " + problem);
  const int rc =
      sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    close();
    throw StoreError(where_ + ": cannot open: " + why);
  }
  sqlite3_extended_result_codes(db_, 1);
  sqlite3_busy_timeout(db_, busy_timeout_ms);
}

void Database::create_file(const std::filesystem::path& path) {
  // Made whole under a name of its own, then linked into place, which fails if the path
  // exists: a process that looks at the path sees nothing or a database with its header,
  // never an empty file, and of two processes creating one store, one wins and the
  // other opens its file.
  // Unique among the processes and the open databases of this host.
  const std::filesystem::path fresh = path.string() + ".new-" + std::to_string(::getpid()) + "-" +
                                      std::to_string(reinterpret_cast<std::uintptr_t>(this));
  sqlite3* db = nullptr;
  int rc =
      sqlite3_open_v2(fresh.c_str(), &db,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc == SQLITE_OK) {
    // Switching to WAL writes the header page; closing checkpoints and removes the -wal.
    rc = sqlite3_exec(db, "PRAGMA journal_mode=WAL", nullptr, nullptr, nullptr);
  }
  const std::string why = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  if (db) sqlite3_close_v2(db);
  std::error_code ignored;
  if (rc != SQLITE_OK) {
    std::filesystem::remove(fresh, ignored);
    throw StoreError(where_ + ": cannot create the store file (as " + fresh.string() + "): " + why);
  }
  if (::link(fresh.c_str(), path.c_str()) != 0) {
    const int err = errno;
    if (err != EEXIST) {
      // A file system without hard links: renaming replaces, so look first.
      const bool linkless = err == EPERM || err == EOPNOTSUPP || err == ENOSYS;
      if (!linkless || std::filesystem::exists(path, ignored) ||
          ::rename(fresh.c_str(), path.c_str()) != 0) {
        std::filesystem::remove(fresh, ignored);
        throw StoreError(where_ + ": cannot create the store file: " + std::strerror(err));
      }
    }
  }
  std::filesystem::remove(fresh, ignored);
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
