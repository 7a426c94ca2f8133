#pragma once
// One libpq connection of the postgres store: statements prepared on first use with their
// parameters bound, their results, and the errors they raise (sdk::StoreError, with the
// SQLSTATE so that writers can retry deadlocks).

#include <libpq-fe.h>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "rhr/sdk/store.hpp"

namespace rhr::plugins::postgres_store {

// A failed statement, with its SQLSTATE so that writers can retry deadlocks.
class PgError : public sdk::StoreError {
 public:
  PgError(const std::string& message, std::string sqlstate)
      : StoreError(message), sqlstate_(std::move(sqlstate)) {}
  bool retryable() const { return sqlstate_ == "40001" || sqlstate_ == "40P01"; }

 private:
  std::string sqlstate_;
};

// The conninfo or URL without its password, for messages.
std::string redact(const std::string& url);

// `v` in text that reads back to the same double.
std::string format_double(double v);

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
  std::string bytes(int row, int col) const;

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

  // Connects and works in `schema` (checked by the caller); `where` names the store in
  // messages.
  void open(const std::string& url, int connect_timeout_s, const std::string& schema,
            const std::string& where);

  // A connection that broke (server restart, network) is reset once before the next
  // statement; its prepared statements went with it.
  void ensure();

  void close() noexcept;

  bool is_open() const { return conn_ != nullptr; }
  PGconn* handle() const { return conn_; }
  const std::string& quoted_schema() const { return quoted_schema_; }

  // Fixed SQL text: session settings, DDL, transaction control; never user data.
  Result simple(const std::string& sql, const char* what);

  // `sql`, prepared on first use, with `args` bound.
  Result run(const std::string& sql, const Args& args, const char* what);

  [[noreturn]] void fail(const char* what, const PGresult* r) const;

 private:
  void check(const Result& r, const char* what) const;
  void session();

  PGconn* conn_ = nullptr;
  std::string where_;
  std::string quoted_schema_;
  std::unordered_map<std::string, std::string> prepared_;  // SQL -> statement name
};

}  // namespace rhr::plugins::postgres_store
