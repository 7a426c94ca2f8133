#pragma once
/// @file
/// Building blocks for a Store backend (store.hpp): the checks a store makes before it
/// writes, so that every backend refuses the same requests with the same messages, and
/// the bookkeeping of subscriptions behind subscribe(), unsubscribe() and
/// poll_notifications(). The sqlite and postgres stores are built on them.
///
/// Every check throws StoreError, before anything is written, with a message that begins
/// with `where`: the store as its users know it, e.g. "sqlite:/var/rhr/store.sqlite".

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "rhr/sdk/parameter.hpp"
#include "rhr/sdk/store.hpp"

namespace rhr::sdk {

/// Seconds since the Unix epoch, now: the clock of SkillRecord::created_s.
double store_time_s();

/// What a store accepts as a skill document.
struct DocumentPolicy {
  std::size_t max_bytes = std::size_t{4} << 20;  ///< larger documents are refused
  bool validate = true;  ///< refuse documents that from_document() (skill_io.hpp) rejects

  /// The parameters `max_document_bytes` (default 4 MiB, at most kMaxSkillDocumentBytes)
  /// and `validate_documents` (default true), for a store's parameters().
  static std::vector<ParamSpec> parameters();
  /// The policy from the values of the parameters() in `params`.
  static DocumentPolicy from(const Params& params);
};

/// Refuses an object without an id.
void check_object(const std::string& where, const ObjectRecord& object);

/// Refuses a behaviour without a name.
void check_behaviour(const std::string& where, const Behaviour& behaviour);

/// Refuses a skill upload without an object id or a task, or whose document `policy`
/// does not accept.
void check_skill(const std::string& where, const DocumentPolicy& policy,
                 const std::string& object_id, const std::string& task,
                 const std::string& document);

/// check_skill() for a version to restore (Store::restore_skill), and refuses a version
/// below 1.
void check_restore(const std::string& where, const DocumentPolicy& policy,
                   const SkillRecord& record);

/// Refuses to restore `record` when the skill already has version `latest` (0: none) and
/// record.version is not above it. Call it in the transaction that writes the version.
void check_restore_above(const std::string& where, const SkillRecord& record, std::int64_t latest);

/// The error for a skill of `task` uploaded for an object the store does not have.
StoreError unknown_object_error(const std::string& where, const std::string& object_id,
                                const std::string& task);

/// The error for an acknowledgement of a version the store does not have.
StoreError unknown_version_error(const std::string& where, const Acknowledgement& ack);

/// The subscriptions of one store, each with the last event sequence it was given.
/// Thread-safe. A store's poll_notifications() holds its own lock while it reads the
/// events after oldest_seen() and hands them to take(), then releases it and calls
/// deliver(), so that callbacks may call the store:
///
/// ```cpp
/// std::vector<StoreSubscribers::Batch> due;
/// {
///   std::lock_guard<std::mutex> lock(mutex_);
///   if (subscribers_.empty()) return 0;
///   due = subscribers_.take(read_events(subscribers_.oldest_seen()));
/// }
/// return subscribers_.deliver(due);
/// ```
class StoreSubscribers {
 public:
  /// What Store::subscribe() is given.
  using Callback = std::function<void(const StoreEvent&)>;

  /// The events one poll owes one subscription, oldest first.
  struct Batch {
    int subscription = 0;
    std::vector<StoreEvent> events;
  };

  /// Adds a subscription that has seen every event up to sequence `seen` (the store's
  /// latest, for Store::subscribe()). Returns its id: 1, 2, ... in the order added.
  int add(Callback callback, std::int64_t seen);

  /// Removes a subscription; an unknown id is ignored. Its callback hears nothing more,
  /// except the rest of a batch that deliver() has begun to call.
  void remove(int subscription);

  /// True when there is no subscription.
  bool empty() const;

  /// The smallest sequence any subscription has seen: take() needs every event after it.
  /// The largest std::int64_t when there is no subscription.
  std::int64_t oldest_seen() const;

  /// Gives each subscription the events of `events` (ascending sequence) after the last
  /// one it has seen, and counts them as seen. Subscriptions owed nothing get no batch.
  std::vector<Batch> take(const std::vector<StoreEvent>& events);

  /// Calls each batch's callback for its events, in order, holding no lock; skips the
  /// batches of subscriptions removed since take(). Returns how many calls it made.
  std::size_t deliver(const std::vector<Batch>& batches) const;

 private:
  struct Subscription {
    Callback callback;
    std::int64_t seen = 0;
  };

  mutable std::mutex mutex_;
  std::map<int, Subscription> subscriptions_;
  int next_id_ = 1;
};

}  // namespace rhr::sdk
