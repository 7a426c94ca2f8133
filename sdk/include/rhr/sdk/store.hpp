#pragma once
/// @file
/// The shared knowledge store (seed chapter 5): objects, the skills to operate on them,
/// behaviours, versions, notifications and acknowledgements.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"

namespace rhr::sdk {

/// A recognisable object of the world.
struct ObjectRecord {
  std::string id;    ///< unique, e.g. "spoon"
  std::string name;  ///< for people
  /// Characteristic attributes (tag, colour, size, shape, ...) used for recognition.
  std::map<std::string, std::string> attributes;
};

/// Who taught a skill, where, and how well it trained.
struct Provenance {
  std::string taught_by;
  std::string robot;
  int demonstrations = 0;
  std::map<std::string, std::string> figures;  ///< training figures, certificate
};

/// One version of one skill (a task operation on an object).
struct SkillRecord {
  std::string object_id;
  std::string task;          ///< e.g. "feed", "stir"
  std::int64_t version = 0;  ///< 1, 2, ... per (object, task), monotonic
  std::string document;      ///< the skill model document (skill_io.hpp)
  Provenance provenance;
  double created_s = 0;  ///< seconds since the Unix epoch
};

/// One step of a behaviour: apply a task to an object.
struct BehaviourStep {
  std::string object_id;
  std::string task;
};

/// An ordered list of steps that achieves a goal ("set the table").
struct Behaviour {
  std::string name;
  std::string goal;
  std::vector<BehaviourStep> steps;
};

/// A change to the store, in commit order. `sequence` increases by commit.
struct StoreEvent {
  std::int64_t sequence = 0;
  std::string object_id;
  std::string task;
  std::int64_t version = 0;
};

/// Receipt of a skill version by a robot.
struct Acknowledgement {
  std::string robot;
  std::string object_id;
  std::string task;
  std::int64_t version = 0;
  double time_s = 0;
};

/// (1.3) A robot's request for a skill it lacks (seed §5.2): filed when a USE OBJECT found
/// none, or when an operator rejected a reproduction (refinement, seed §5.3). A teacher in
/// any process sees it through Store::skill_requests() and serves it with
/// Store::serve_request(); it stays open until then.
struct SkillRequest {
  std::int64_t id = 0;  ///< assigned by request_skill(): 1, 2, ... in filing order
  std::string object_id;
  std::string task;   ///< the task the operator asks for, e.g. "reach-grasp-spoon"
  std::string robot;  ///< who asked
  /// Why: empty for a first request; an operator's reason for rejecting a reproduction.
  std::string reason;
  std::int64_t rejected_version = 0;  ///< the version the reason is about; 0: none
  double created_s = 0;               ///< store_time_s() when filed
  bool open = true;                   ///< until serve_request()
  std::int64_t served_version = 0;    ///< the version that served it; 0 while open
  std::string served_by;              ///< the provenance's taught_by of that version
};

/// Everything a store holds that an export carries, as Store::import_contents() takes it.
struct StoreContents {
  std::vector<ObjectRecord> objects;
  /// Skill versions to keep as given (as Store::restore_skill()); each skill's in
  /// ascending version.
  std::vector<SkillRecord> versions;
  std::vector<Acknowledgement> acknowledgements;
  std::vector<Behaviour> behaviours;
};

/// What a store holds that its objects no longer reach, so that a walk from the objects
/// (an export) would miss it; found by Store::find_damage(). A store only gets here
/// through damage: rows deleted by hand, a file written by another program.
struct StoreDamage {
  /// Skill versions whose object is gone (document left empty).
  std::vector<SkillRecord> orphaned_skills;
  /// Receipts of versions the store does not have.
  std::vector<Acknowledgement> orphaned_acknowledgements;
  /// Faults the storage itself reports (a page or an index that does not check out), one
  /// sentence each.
  std::vector<std::string> faults;

  bool empty() const {
    return orphaned_skills.empty() && orphaned_acknowledgements.empty() && faults.empty();
  }
};

/// Raised for a request the store refuses: unknown object, malformed document, storage
/// failure. Nothing of the request is written.
class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Contract (checked by the store contract suite, sdk/testing): objects round-trip; each
/// upload of a (object, task) returns the next version and download without a version
/// gives the latest; uploading for an unknown object throws StoreError; events_since(n)
/// returns every event after n in order; subscribers see every new version. A store
/// implements every call of the interface version it is built against: the defaults of
/// the 1.1 calls below keep a 1.0 source compiling, but a store whose remove_object() or
/// restore_skill() refuses fails the suite.
///
/// What every store does where a caller could otherwise only guess (each checked by the
/// suite):
/// - Order: find_objects() by id, list_skills() by task, list_behaviours() by name,
///   skill_versions() oldest first, acknowledgements() by version and then robot,
///   events_since() by sequence. Ids, tasks and names compare as bytes.
/// - find_objects({}) gives every object, with or without attributes.
/// - acknowledge() of a version the store does not have is refused with StoreError. One
///   robot's receipt of one version is kept once: acknowledging it again replaces its time.
/// - Event sequences start at 1 in an empty store, increase in commit order and are never
///   reused; they need not be consecutive. Putting objects or behaviours is no event.
/// - created_s is the wall clock when upload_skill() stored the version (store_time_s():
///   std::chrono::system_clock, seconds since the Unix epoch); restore_skill() and
///   import_contents() keep the one given.
/// - A store is thread-safe: one instance may be called from several threads at once.
///   Callbacks run on the thread that calls poll_notifications(), with no lock of the store
///   held, so they may call the store.
/// - Documents: a store that validates them declares the parameters of
///   DocumentPolicy::parameters() (store_support.hpp), and with validate_documents true
///   refuses, with StoreError and writing nothing (no version used up, no event), a
///   document that from_document() (skill_io.hpp) rejects. A store that does not validate
///   keeps any bytes, NUL bytes included, exactly as given.
///
/// Interface 1.1 added remove_object(), skill_versions() and restore_skill(), with
/// defaults that refuse or fall back on the 1.0 calls; 1.2 added import_contents() and
/// find_damage(); 1.3 added skill requests (request_skill(), skill_requests(),
/// serve_request()), whose defaults refuse or list none. A caller holding a component built against
/// an older minor version (ComponentInfo::interface_version) must not call what came later: its
/// vtable has no such entries.
class Store : public Component {
 public:
  static constexpr Kind kind = Kind::Store;
  static constexpr Version interface_version{1, 3};
  static constexpr const char* interface_name = "rhr.store";
  ~Store() override;

  /// Inserts or replaces the object with this id.
  virtual void put_object(const ObjectRecord& object) = 0;
  virtual std::optional<ObjectRecord> get_object(const std::string& id) const = 0;
  /// Objects whose attributes include every given key with the given value, by id; every
  /// object when `attributes` is empty.
  virtual std::vector<ObjectRecord> find_objects(
      const std::map<std::string, std::string>& attributes) const = 0;

  /// Stores a new version of a skill atomically and returns its version.
  virtual std::int64_t upload_skill(const std::string& object_id, const std::string& task,
                                    const std::string& document, const Provenance& provenance) = 0;
  /// The given version, or the latest when version is nullopt; nullopt when absent.
  /// (No default argument: a default on a virtual is not seen through a store's own class.)
  virtual std::optional<SkillRecord> download_skill(const std::string& object_id,
                                                    const std::string& task,
                                                    std::optional<std::int64_t> version) const = 0;
  /// Latest version of each task of an object, by task.
  virtual std::vector<SkillRecord> list_skills(const std::string& object_id) const = 0;

  /// Inserts or replaces the behaviour with this name.
  virtual void put_behaviour(const Behaviour& behaviour) = 0;
  virtual std::optional<Behaviour> get_behaviour(const std::string& name) const = 0;
  virtual bool remove_behaviour(const std::string& name) = 0;
  /// Every behaviour, by name.
  virtual std::vector<Behaviour> list_behaviours() const = 0;

  /// Every skill event with sequence > `after`, oldest first (catch-up after offline).
  virtual std::vector<StoreEvent> events_since(std::int64_t after) const = 0;
  /// Delivers events committed after this call, from any process using the same store, to
  /// `callback` during poll_notifications() (earlier ones: events_since()). Returns a
  /// subscription id.
  virtual int subscribe(std::function<void(const StoreEvent&)> callback) = 0;
  virtual void unsubscribe(int subscription) = 0;
  /// Delivers pending notifications to subscribers; returns how many callback calls it made.
  virtual std::size_t poll_notifications() = 0;

  /// Records a robot's receipt of a stored version, replacing that robot's earlier receipt
  /// of the same version; refused with StoreError when the version is not stored.
  virtual void acknowledge(const Acknowledgement& ack) = 0;
  /// The receipts of a skill's versions, by version and then robot.
  virtual std::vector<Acknowledgement> acknowledgements(const std::string& object_id,
                                                        const std::string& task) const = 0;

  /// (1.1) Removes the object with its attributes, every version of its skills and their
  /// acknowledgements. Version numbers are not reused: if the object comes back, its
  /// skills continue from the last version they had. False when there was no such
  /// object. The default refuses with StoreError; a store built against 1.1
  /// or later overrides it (the suite checks).
  virtual bool remove_object(const std::string& id) {
    throw StoreError("this store cannot remove objects ('" + id + "')");
  }
  /// (1.1) Every stored version of a skill, oldest first; empty when there is none. The
  /// default asks download_skill() for each version up to the latest.
  virtual std::vector<std::int64_t> skill_versions(const std::string& object_id,
                                                   const std::string& task) const {
    std::vector<std::int64_t> out;
    const auto latest = download_skill(object_id, task, std::nullopt);
    if (!latest) return out;
    for (std::int64_t v = 1; v < latest->version; ++v) {
      if (download_skill(object_id, task, v)) out.push_back(v);
    }
    out.push_back(latest->version);
    return out;
  }
  /// (1.1) Stores a version exactly as given (version, document, provenance, created_s),
  /// to move a store without loss; subscribers are notified as for an upload. Refused
  /// with StoreError, writing nothing, when the object is unknown or the version is not
  /// above the skill's latest. The default refuses; a store built against 1.1 or later
  /// overrides it (the suite checks).
  virtual void restore_skill(const SkillRecord& record) {
    throw StoreError("this store cannot restore skill versions ('" + record.object_id + "/" +
                     record.task + "')");
  }

  /// (1.2) Writes `contents` in one transaction, or nothing: puts every object (as
  /// put_object()), restores every version (as restore_skill()), records every
  /// acknowledgement (as acknowledge()), then puts every behaviour. Refused with
  /// StoreError, writing nothing, when check_contents() (store_support.hpp) refuses the
  /// contents under the store's document policy, when a version's object is neither in
  /// `contents` nor in the store, when a version is not above its skill's latest in the
  /// store (versions are never reused, even after remove_object()), or when an
  /// acknowledgement's version is neither in `contents` nor in the store. Subscribers hear
  /// of each version as of a restore.
  ///
  /// The default makes those checks through the calls above, with the strict document
  /// policy (every document a valid skill document, at most kMaxSkillDocumentBytes: a
  /// store that keeps documents it does not validate overrides it), then writes record by
  /// record: it is not atomic against a failure while writing (storage, a concurrent
  /// writer). Stores with transactions override it.
  virtual void import_contents(const StoreContents& contents);

  /// (1.2) What the store holds that its objects no longer reach (StoreDamage), for an
  /// export to report instead of silently leaving out. The default finds nothing.
  virtual StoreDamage find_damage() const { return {}; }

  /// (1.3) Files an open request for a skill and returns its id. When an open request of
  /// the same object, task and rejected_version is already there, returns that one's id
  /// and writes nothing (a robot that asks again waits for the same teaching). id,
  /// created_s, open and served_* of `request` are ignored. Refused with StoreError,
  /// writing nothing, when the object is unknown or a name or text is not one a store
  /// keeps (check_request(), store_support.hpp). Filing is no event. Removing the object
  /// removes its requests. The default refuses; a store built against 1.3 or later
  /// overrides it (the suite checks).
  virtual std::int64_t request_skill(const SkillRequest& request) {
    throw StoreError("this store keeps no skill requests ('" + request.object_id + "/" +
                     request.task + "')");
  }
  /// (1.3) The requests, by id: only the open ones when `open_only`. The default has none.
  virtual std::vector<SkillRequest> skill_requests(bool open_only) const {
    (void)open_only;
    return {};
  }
  /// (1.3) Serves an open request in one transaction: uploads `document` as the next
  /// version of the request's skill (as upload_skill(), with its event) and closes the
  /// request with that version and provenance.taught_by. Returns the version. Refused
  /// with StoreError, writing nothing (no version used up, the request left open), when
  /// the request is unknown or closed or the upload is refused. The default refuses.
  virtual std::int64_t serve_request(std::int64_t request_id, const std::string& document,
                                     const Provenance& provenance) {
    (void)document;
    (void)provenance;
    throw StoreError("this store keeps no skill requests (request " + std::to_string(request_id) +
                     ")");
  }
};

}  // namespace rhr::sdk
