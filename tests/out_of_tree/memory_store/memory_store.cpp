// A knowledge store held in memory, behind one mutex: every call of rhr.store 1.3. The
// checks every store makes before it writes, and the bookkeeping of subscriptions, come
// from rhr/sdk/store_support.hpp, so this store refuses what the others refuse, with the
// same messages.
#include <algorithm>
#include <map>
#include <mutex>
#include <set>
#include <tuple>

#include "rhr/sdk/plugin.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr/sdk/store_support.hpp"

namespace sdk = rhr::sdk;

class MemoryStore : public sdk::Store {
 public:
  // max_document_bytes and validate_documents: a store that declares them validates.
  static std::vector<sdk::ParamSpec> parameters() { return sdk::DocumentPolicy::parameters(); }

  void configure(const sdk::ComponentContext& ctx, const sdk::Params& p) override {
    Store::configure(ctx, p);
    documents_ = sdk::DocumentPolicy::from(p);
  }

  void put_object(const sdk::ObjectRecord& object) override {
    sdk::check_object(kWhere, object);
    std::lock_guard<std::mutex> lock(mutex_);
    objects_[object.id] = object;
  }

  std::optional<sdk::ObjectRecord> get_object(const std::string& id) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = objects_.find(id);
    if (it == objects_.end()) return std::nullopt;
    return it->second;
  }

  std::vector<sdk::ObjectRecord> find_objects(
      const std::map<std::string, std::string>& attributes) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<sdk::ObjectRecord> out;  // by id: the map's order
    for (const auto& [id, o] : objects_) {
      if (std::all_of(attributes.begin(), attributes.end(), [&](const auto& kv) {
            auto a = o.attributes.find(kv.first);
            return a != o.attributes.end() && a->second == kv.second;
          })) {
        out.push_back(o);
      }
    }
    return out;
  }

  bool remove_object(const std::string& id) override {
    std::lock_guard<std::mutex> lock(mutex_);
    // Skills and receipts go; heads_ stay, so the versions are never given again.
    for (auto it = skills_.lower_bound({id, ""}); it != skills_.end() && it->first.first == id;) {
      acks_.erase(it->first);
      it = skills_.erase(it);
    }
    requests_.erase(std::remove_if(requests_.begin(), requests_.end(),
                                   [&](const sdk::SkillRequest& r) { return r.object_id == id; }),
                    requests_.end());
    return objects_.erase(id) != 0;
  }

  std::int64_t request_skill(const sdk::SkillRequest& request) override {
    sdk::check_request(kWhere, request);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!objects_.count(request.object_id)) throw sdk::unknown_object_error(kWhere, request);
    for (const auto& r : requests_) {  // the same skill asked again: the same request
      if (r.open && r.object_id == request.object_id && r.task == request.task &&
          r.rejected_version == request.rejected_version) {
        return r.id;
      }
    }
    sdk::SkillRequest kept = request;
    kept.id = ++last_request_;  // ids from 1, never reused
    kept.created_s = sdk::store_time_s();
    kept.open = true;
    kept.served_version = 0;
    kept.served_by.clear();
    requests_.push_back(kept);
    return kept.id;
  }

  std::vector<sdk::SkillRequest> skill_requests(bool open_only) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<sdk::SkillRequest> out;
    for (const auto& r : requests_) {
      if (r.open || !open_only) out.push_back(r);
    }
    return out;
  }

  std::int64_t serve_request(std::int64_t request_id, const std::string& document,
                             const sdk::Provenance& p) override {
    std::lock_guard<std::mutex> lock(mutex_);
    auto r = std::find_if(requests_.begin(), requests_.end(),
                          [&](const sdk::SkillRequest& q) { return q.id == request_id; });
    if (r == requests_.end() || !r->open) {
      throw sdk::closed_request_error(kWhere, request_id, r != requests_.end());
    }
    sdk::check_skill(kWhere, documents_, r->object_id, r->task, document);
    sdk::check_provenance(kWhere, r->object_id, r->task, p);
    const std::int64_t version = ++heads_[{r->object_id, r->task}];
    keep({r->object_id, r->task, version, document, p, sdk::store_time_s()});
    r->open = false;
    r->served_version = version;
    r->served_by = p.taught_by;
    return version;
  }

  std::int64_t upload_skill(const std::string& object_id, const std::string& task,
                            const std::string& document, const sdk::Provenance& p) override {
    sdk::check_skill(kWhere, documents_, object_id, task, document);
    sdk::check_provenance(kWhere, object_id, task, p);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!objects_.count(object_id)) throw sdk::unknown_object_error(kWhere, object_id, task);
    const std::int64_t version = ++heads_[{object_id, task}];
    keep({object_id, task, version, document, p, sdk::store_time_s()});
    return version;
  }

  void restore_skill(const sdk::SkillRecord& record) override {
    sdk::check_restore(kWhere, documents_, record);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!objects_.count(record.object_id)) {
      throw sdk::unknown_object_error(kWhere, record.object_id, record.task);
    }
    sdk::check_restore_above(kWhere, record, heads_[{record.object_id, record.task}]);
    heads_[{record.object_id, record.task}] = record.version;
    keep(record);
  }

  void import_contents(const sdk::StoreContents& c) override {
    sdk::check_contents(kWhere, documents_, c);
    std::lock_guard<std::mutex> lock(mutex_);
    // Everything is checked before anything is written: all or nothing.
    std::set<std::string> objects;
    for (const auto& o : c.objects) objects.insert(o.id);
    std::set<std::tuple<std::string, std::string, std::int64_t>> given;
    std::set<Key> seen;
    for (const auto& v : c.versions) {
      if (!objects.count(v.object_id) && !objects_.count(v.object_id)) {
        throw sdk::unknown_object_error(kWhere, v.object_id, v.task);
      }
      // Versions ascend within the contents (check_contents): the first must pass the head.
      if (seen.insert({v.object_id, v.task}).second) {
        auto head = heads_.find({v.object_id, v.task});
        sdk::check_restore_above(kWhere, v, head == heads_.end() ? 0 : head->second);
      }
      given.emplace(v.object_id, v.task, v.version);
    }
    for (const auto& a : c.acknowledgements) {
      if (!given.count({a.object_id, a.task, a.version}) && !stored(a)) {
        throw sdk::unknown_version_error(kWhere, a);
      }
    }
    for (const auto& o : c.objects) objects_[o.id] = o;
    for (const auto& v : c.versions) {
      heads_[{v.object_id, v.task}] = v.version;
      keep(v);
    }
    for (const auto& a : c.acknowledgements) acks_[{a.object_id, a.task}][{a.version, a.robot}] = a;
    for (const auto& b : c.behaviours) behaviours_[b.name] = b;
  }

  std::optional<sdk::SkillRecord> download_skill(
      const std::string& object_id, const std::string& task,
      std::optional<std::int64_t> version) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = skills_.find({object_id, task});
    if (it == skills_.end()) return std::nullopt;
    if (!version) return it->second.rbegin()->second;
    auto v = it->second.find(*version);
    if (v == it->second.end()) return std::nullopt;
    return v->second;
  }

  std::vector<std::int64_t> skill_versions(const std::string& object_id,
                                           const std::string& task) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::int64_t> out;
    auto it = skills_.find({object_id, task});
    if (it != skills_.end()) {
      for (const auto& entry : it->second) out.push_back(entry.first);
    }
    return out;
  }

  std::vector<sdk::SkillRecord> list_skills(const std::string& object_id) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<sdk::SkillRecord> out;  // by task: the map's order
    for (auto it = skills_.lower_bound({object_id, ""});
         it != skills_.end() && it->first.first == object_id; ++it) {
      out.push_back(it->second.rbegin()->second);
    }
    return out;
  }

  void put_behaviour(const sdk::Behaviour& behaviour) override {
    sdk::check_behaviour(kWhere, behaviour);
    std::lock_guard<std::mutex> lock(mutex_);
    behaviours_[behaviour.name] = behaviour;
  }

  std::optional<sdk::Behaviour> get_behaviour(const std::string& name) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = behaviours_.find(name);
    if (it == behaviours_.end()) return std::nullopt;
    return it->second;
  }

  bool remove_behaviour(const std::string& name) override {
    std::lock_guard<std::mutex> lock(mutex_);
    return behaviours_.erase(name) != 0;
  }

  std::vector<sdk::Behaviour> list_behaviours() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<sdk::Behaviour> out;
    for (const auto& entry : behaviours_) out.push_back(entry.second);
    return out;
  }

  std::vector<sdk::StoreEvent> events_since(std::int64_t after) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return later_than(after);
  }

  int subscribe(std::function<void(const sdk::StoreEvent&)> callback) override {
    std::lock_guard<std::mutex> lock(mutex_);
    return subscribers_.add(std::move(callback), static_cast<std::int64_t>(events_.size()));
  }

  void unsubscribe(int subscription) override { subscribers_.remove(subscription); }

  std::size_t poll_notifications() override {
    std::vector<sdk::StoreSubscribers::Batch> due;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (subscribers_.empty()) return 0;
      due = subscribers_.take(later_than(subscribers_.oldest_seen()));
    }
    return subscribers_.deliver(due);  // without the lock: callbacks may call the store
  }

  void acknowledge(const sdk::Acknowledgement& ack) override {
    sdk::check_acknowledgement(kWhere, ack);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!stored(ack)) throw sdk::unknown_version_error(kWhere, ack);
    acks_[{ack.object_id, ack.task}][{ack.version, ack.robot}] = ack;  // a repeat replaces
  }

  std::vector<sdk::Acknowledgement> acknowledgements(const std::string& object_id,
                                                     const std::string& task) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<sdk::Acknowledgement> out;  // by version, then robot: the map's order
    auto it = acks_.find({object_id, task});
    if (it != acks_.end()) {
      for (const auto& entry : it->second) out.push_back(entry.second);
    }
    return out;
  }

 private:
  using Key = std::pair<std::string, std::string>;  // object id, task
  static constexpr const char* kWhere = "memory_store";

  // The helpers below run with the lock held.
  void keep(const sdk::SkillRecord& r) {
    skills_[{r.object_id, r.task}][r.version] = r;
    const auto sequence = static_cast<std::int64_t>(events_.size()) + 1;  // from 1
    events_.push_back({sequence, r.object_id, r.task, r.version});
  }
  bool stored(const sdk::Acknowledgement& a) const {
    auto it = skills_.find({a.object_id, a.task});
    return it != skills_.end() && it->second.count(a.version) != 0;
  }
  std::vector<sdk::StoreEvent> later_than(std::int64_t after) const {
    // Sequence n is events_[n - 1].
    const auto first = static_cast<std::size_t>(
        std::clamp<std::int64_t>(after, 0, static_cast<std::int64_t>(events_.size())));
    return {events_.begin() + static_cast<std::ptrdiff_t>(first), events_.end()};
  }

  mutable std::mutex mutex_;
  sdk::DocumentPolicy documents_;
  std::map<std::string, sdk::ObjectRecord> objects_;
  std::map<Key, std::map<std::int64_t, sdk::SkillRecord>> skills_;
  std::map<Key, std::int64_t> heads_;  // the last version each skill was given
  std::map<std::string, sdk::Behaviour> behaviours_;
  std::map<Key, std::map<std::pair<std::int64_t, std::string>, sdk::Acknowledgement>> acks_;
  std::vector<sdk::StoreEvent> events_;
  std::vector<sdk::SkillRequest> requests_;  // by id; removed with their object
  std::int64_t last_request_ = 0;
  sdk::StoreSubscribers subscribers_;
};

RHR_REGISTER_COMPONENT(MemoryStore, memory_store, RHR_PLUGIN_VERSION)
