// The postgres store's events and notifications: the event log, subscriptions, and the
// listening connection whose NOTIFYs tell poll_notifications() when to read the log.

#include <utility>

#include "postgres_store.hpp"

namespace rhr::plugins::postgres_store {

using sdk::StoreError;
using sdk::StoreEvent;

std::vector<StoreEvent> PostgresStore::events_since(std::int64_t after) const {
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  return read_events(after);
}

int PostgresStore::subscribe(std::function<void(const StoreEvent&)> callback) {
  std::lock_guard<std::mutex> lock(mutex_);
  db_.ensure();
  // LISTEN before reading the last sequence: anything committed after that read is
  // announced to a connection that already listens.
  if (!listen_.is_open()) start_listening();
  return subscribers_.add(std::move(callback), max_sequence());
}

void PostgresStore::unsubscribe(int subscription) { subscribers_.remove(subscription); }

std::size_t PostgresStore::poll_notifications() {
  std::vector<sdk::StoreSubscribers::Batch> due;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (subscribers_.empty() || !db_.is_open()) return 0;
    bool look = wrote_ || drain_notifications();
    const auto now = Clock::now();
    if (!look && now - last_catchup_ < catchup_interval_) return 0;
    last_catchup_ = now;
    wrote_ = false;
    db_.ensure();
    due = subscribers_.take(read_events(subscribers_.oldest_seen()));
  }
  // Callbacks run unlocked, so they may call the store.
  return subscribers_.deliver(due);
}

void PostgresStore::start_listening() {
  listen_.open(url_, connect_timeout_s_, schema_, where_ + " (listening)");
  char* quoted = PQescapeIdentifier(listen_.handle(), channel_.c_str(), channel_.size());
  if (!quoted) throw StoreError(where_ + ": cannot quote the channel name");
  const std::string sql = std::string("LISTEN ") + quoted;
  PQfreemem(quoted);
  listen_.simple(sql, "listening for notifications");
  last_catchup_ = Clock::now();
}

bool PostgresStore::drain_notifications() {
  if (!listen_.is_open()) return false;
  PGconn* c = listen_.handle();
  if (PQstatus(c) != CONNECTION_OK || PQconsumeInput(c) == 0) {
    log().warn("{}: the listening connection broke ({}); reconnecting", where_, PQerrorMessage(c));
    try {
      listen_.close();
      start_listening();
    } catch (const StoreError& e) {
      log().warn("{}", e.what());  // the periodic catch-up keeps subscribers served
    }
    return true;
  }
  bool any = false;
  while (PGnotify* n = PQnotifies(c)) {
    any = true;
    PQfreemem(n);
  }
  return any;
}

std::vector<StoreEvent> PostgresStore::read_events(std::int64_t after) const {
  const Result r = db_.run(
      "SELECT sequence, object_id, task, version FROM events WHERE sequence > $1 "
      "ORDER BY sequence",
      Args().text(after), "reading events");
  std::vector<StoreEvent> out;
  out.reserve(static_cast<std::size_t>(r.rows()));
  for (int i = 0; i < r.rows(); ++i) {
    out.push_back(StoreEvent{r.integer(i, 0), r.text(i, 1), r.text(i, 2), r.integer(i, 3)});
  }
  return out;
}

std::int64_t PostgresStore::max_sequence() const {
  return db_.run("SELECT value FROM event_counter", Args(), "reading the last event").integer(0, 0);
}

}  // namespace rhr::plugins::postgres_store
