#include "postgres_connection.hpp"

#include <cstdio>
#include <regex>

namespace rhr::plugins::postgres_store {

using sdk::StoreError;

namespace {

void trim_end(std::string& message) {
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) {
    message.pop_back();
  }
}

}  // namespace

std::string redact(const std::string& url) {
  static const std::regex uri_password(R"(^([a-z]+://[^:/@]*):[^@]*@)");
  static const std::regex kv_password(R"((password\s*=\s*)('[^']*'|\S+))");
  std::string out = std::regex_replace(url, uri_password, "$1:***@");
  return std::regex_replace(out, kv_password, "$1***");
}

std::string format_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string Result::bytes(int row, int col) const {
  std::size_t n = 0;
  unsigned char* p =
      PQunescapeBytea(reinterpret_cast<const unsigned char*>(PQgetvalue(r_, row, col)), &n);
  if (!p) throw StoreError("out of memory decoding a document");
  std::string out(reinterpret_cast<const char*>(p), n);
  PQfreemem(p);
  return out;
}

void Connection::open(const std::string& url, int connect_timeout_s, const std::string& schema,
                      const std::string& where) {
  close();
  where_ = where;
  const std::string timeout = std::to_string(connect_timeout_s);
  // Ours first: the URL's own settings, expanded from dbname, override them.
  const char* keys[] = {"connect_timeout", "application_name", "dbname", nullptr};
  const char* values[] = {timeout.c_str(), "rhr-store", url.c_str(), nullptr};
  conn_ = PQconnectdbParams(keys, values, 1);
  if (!conn_ || PQstatus(conn_) != CONNECTION_OK) {
    std::string why = conn_ ? PQerrorMessage(conn_) : "out of memory";
    trim_end(why);
    close();
    throw StoreError(where_ + ": cannot connect: " + why);
  }
  // The schema is an identifier, which cannot be a parameter: it is checked against
  // [a-z_][a-z0-9_]* at configure time and quoted here.
  char* quoted = PQescapeIdentifier(conn_, schema.c_str(), schema.size());
  if (!quoted) fail("quoting the schema name", nullptr);
  quoted_schema_ = quoted;
  PQfreemem(quoted);
  session();
}

void Connection::ensure() {
  if (!conn_) throw StoreError(where_ + ": the store is not open (stopped?)");
  if (PQstatus(conn_) == CONNECTION_OK) return;
  PQreset(conn_);
  prepared_.clear();
  if (PQstatus(conn_) != CONNECTION_OK) {
    std::string why = PQerrorMessage(conn_);
    trim_end(why);
    throw StoreError(where_ + ": lost the connection and cannot reconnect: " + why);
  }
  session();
}

void Connection::close() noexcept {
  if (conn_) PQfinish(conn_);
  conn_ = nullptr;
  prepared_.clear();
}

Result Connection::simple(const std::string& sql, const char* what) {
  Result r(PQexec(conn_, sql.c_str()));
  check(r, what);
  return r;
}

Result Connection::run(const std::string& sql, const Args& args, const char* what) {
  auto it = prepared_.find(sql);
  if (it == prepared_.end()) {
    const std::string name = "rhr_" + std::to_string(prepared_.size() + 1);
    Result p(PQprepare(conn_, name.c_str(), sql.c_str(), args.size(), nullptr));
    check(p, "preparing a statement");
    it = prepared_.emplace(sql, name).first;
  }
  const auto values = args.pointers();
  const auto lengths = args.lengths();
  Result r(PQexecPrepared(conn_, it->second.c_str(), args.size(), values.data(), lengths.data(),
                          args.formats().data(), 0));
  check(r, what);
  return r;
}

void Connection::fail(const char* what, const PGresult* r) const {
  std::string why = r ? PQresultErrorMessage(r) : "";
  if (why.empty() && conn_) why = PQerrorMessage(conn_);
  trim_end(why);
  const char* state = r ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
  throw PgError(where_ + ": " + what + ": " + why, state ? state : "");
}

void Connection::check(const Result& r, const char* what) const {
  const ExecStatusType status = r.get() ? PQresultStatus(r.get()) : PGRES_FATAL_ERROR;
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) fail(what, r.get());
}

void Connection::session() {
  // Notices (e.g. ROLLBACK outside a transaction) would go to stderr; keep errors only.
  simple("SET client_min_messages TO error", "configuring the session");
  simple("SET search_path TO " + quoted_schema_, "selecting the schema");
}

}  // namespace rhr::plugins::postgres_store
