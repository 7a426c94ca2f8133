#pragma once
/// @file
/// Building blocks for a Store backend (store.hpp): the checks a store makes before it
/// writes, so that every backend refuses the same requests with the same messages, and
/// the bookkeeping of subscriptions behind subscribe(), unsubscribe() and
/// poll_notifications(). The sqlite and postgres stores are built on them.
///
/// Every check throws StoreError, before anything is written, with a message that begins
/// with `where`: the store as its users know it, e.g. "sqlite:/var/rhr/store.sqlite".
/// Names in messages are shown by quoted(), so a message never carries a NUL or a line
/// break of its own.
///
/// The limits below are the ones every backend applies, so that a caller that checks
/// first (`rhr store import`) refuses exactly what the store would: PostgreSQL keeps names
/// and attribute values in indexes, whose entries cannot exceed about 2.7 KB.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "rhr/sdk/parameter.hpp"
#include "rhr/sdk/store.hpp"

namespace rhr::sdk {

/// The longest name a store keeps, in bytes: object ids, tasks, robots, behaviour names,
/// attribute and figure keys, the objects and tasks of behaviour steps.
inline constexpr std::size_t kMaxStoreNameBytes = 256;
/// The longest attribute value, in bytes (attributes are indexed for find_objects).
inline constexpr std::size_t kMaxStoreAttributeBytes = 1024;
/// The longest other text, in bytes: an object's name, a behaviour's goal, who taught a
/// skill, a figure's value.
inline constexpr std::size_t kMaxStoreTextBytes = std::size_t{64} << 10;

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

/// `text` in single quotes, with control bytes written as escapes (`\0`, `\n`, `\x1f`)
/// and cut after 80 bytes (`...`): a name as a message shows it.
std::string quoted(const std::string& text);

/// Refuses an object without an id, or whose id, name or attributes are not text a store
/// can keep: a NUL byte (text ends there in SQLite's and PostgreSQL's C interfaces), bytes
/// that are not UTF-8 (PostgreSQL refuses them), or more bytes than their limit
/// (kMaxStoreNameBytes, kMaxStoreTextBytes, kMaxStoreAttributeBytes). The same holds for
/// every name and text the checks below look at.
void check_object(const std::string& where, const ObjectRecord& object);

/// Refuses a behaviour without a name, or whose name, goal or steps are not text a store
/// can keep (as for check_object()).
void check_behaviour(const std::string& where, const Behaviour& behaviour);

/// Refuses a skill upload without an object id or a task, with either not a name a store
/// can keep, or whose document `policy` does not accept. Documents are bytes: any byte
/// goes.
void check_skill(const std::string& where, const DocumentPolicy& policy,
                 const std::string& object_id, const std::string& task,
                 const std::string& document);

/// Refuses provenance whose texts (taught_by, robot, figures) a store cannot keep;
/// `object_id` and `task` name the skill in the message.
void check_provenance(const std::string& where, const std::string& object_id,
                      const std::string& task, const Provenance& provenance);

/// check_skill() and check_provenance() for a version to restore (Store::restore_skill),
/// and refuses a version below 1 or a created_s that is not a finite number.
void check_restore(const std::string& where, const DocumentPolicy& policy,
                   const SkillRecord& record);

/// Refuses an acknowledgement without a robot, an object id or a task, with one of them
/// not a name a store can keep, or whose time is not finite.
void check_acknowledgement(const std::string& where, const Acknowledgement& ack);

/// Refuses a skill request (Store::request_skill) without an object id, a task or a robot,
/// with one of them not a name a store can keep, or whose reason is not text a store can
/// keep, or whose rejected_version is negative.
void check_request(const std::string& where, const SkillRequest& request);

/// The error for a request filed for an object the store does not have.
StoreError unknown_object_error(const std::string& where, const SkillRequest& request);

/// The error for serving a request the store does not have open (`open` false: it is
/// there, closed).
StoreError closed_request_error(const std::string& where, std::int64_t request_id, bool known);

/// One record of a StoreContents: its part and its index there.
struct ContentsItem {
  enum class Part { Object, Version, Acknowledgement, Behaviour };
  Part part = Part::Object;
  std::size_t index = 0;
};

/// "objects[3]", "versions[0]", "acknowledgements[2]", "behaviours[1]".
std::string to_string(const ContentsItem& item);

/// A refusal of check_contents(), saying which record it is about and, for a record given
/// twice, where it came first. what() is "WHERE: ITEM: REASON (first FIRST)"; reason()
/// alone names the record by its ids, so that a caller that knows where each record came
/// from (a file's line and column) can say so instead.
class ContentsError : public StoreError {
 public:
  ContentsError(const std::string& where, ContentsItem item, const std::string& reason,
                std::optional<ContentsItem> first = std::nullopt);
  const ContentsItem& item() const { return item_; }
  const std::optional<ContentsItem>& first() const { return first_; }
  const std::string& reason() const { return reason_; }

 private:
  ContentsItem item_;
  std::optional<ContentsItem> first_;
  std::string reason_;
};

/// Refuses, before anything is written, contents that no store imports
/// (Store::import_contents): a record that check_object(), check_restore() under `policy`,
/// check_acknowledgement() or check_behaviour() refuses; an object id, a behaviour name, a
/// skill version or one robot's receipt of one version given twice; a skill's versions
/// out of ascending order. Throws ContentsError for the first refused record, in the
/// order objects, versions, acknowledgements, behaviours.
void check_contents(const std::string& where, const DocumentPolicy& policy,
                    const StoreContents& contents);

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
