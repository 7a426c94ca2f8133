#pragma once
// The SQLite connection of one store, the use of its prepared statements, and its
// transactions. Failures throw sdk::StoreError naming the store file and what was being
// done.

#include <sqlite3.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <unordered_map>

namespace rhr::plugins::sqlite_store {

// The connection and its prepared statements. Not thread-safe: the store locks around it.
class Database {
 public:
  Database() = default;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  ~Database() { close(); }

  // Opens `path`; `where` names the store in messages. A path that does not exist is
  // created when `create`; an existing file that is not an SQLite database (an empty or
  // a 1-byte file too) is refused and left untouched.
  void open(const std::filesystem::path& path, bool create, int busy_timeout_ms, std::string where);
  void close() noexcept;

  bool is_open() const { return db_ != nullptr; }
  const std::string& where() const { return where_; }

  // Runs fixed SQL text (pragmas, DDL, transaction control); never user data.
  void exec(const char* sql, const char* what);

  [[noreturn]] void fail(const std::string& what, int rc, const std::string& why) const;
  [[noreturn]] void fail(const std::string& what, int rc) const;

  // The prepared statement for `sql`, prepared once per connection.
  sqlite3_stmt* statement(const std::string& sql);

  sqlite3* handle() const { return db_; }

 private:
  // Creates an SQLite database file (WAL mode, no tables) at `path`, which did not exist.
  void create_file(const std::filesystem::path& path);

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

}  // namespace rhr::plugins::sqlite_store
