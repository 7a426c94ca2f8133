#include "rhr/sdk/store_support.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <utility>

#include "rhr/sdk/skill_io.hpp"

namespace rhr::sdk {

double store_time_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::vector<ParamSpec> DocumentPolicy::parameters() {
  return {
      ParamSpec::integer("max_document_bytes", std::int64_t{4} << 20)
          .range(1, static_cast<double>(kMaxSkillDocumentBytes))
          .in("B")
          .describe("largest skill document accepted; larger uploads are refused"),
      ParamSpec::boolean("validate_documents", true)
          .describe("refuse uploads that are not valid skill documents (skill_io.hpp)"),
  };
}

DocumentPolicy DocumentPolicy::from(const Params& params) {
  DocumentPolicy policy;
  policy.max_bytes = static_cast<std::size_t>(params.get_int("max_document_bytes"));
  policy.validate = params.get_bool("validate_documents");
  return policy;
}

void check_object(const std::string& where, const ObjectRecord& object) {
  if (object.id.empty()) throw StoreError(where + ": an object needs an id");
}

void check_behaviour(const std::string& where, const Behaviour& behaviour) {
  if (behaviour.name.empty()) throw StoreError(where + ": a behaviour needs a name");
}

void check_skill(const std::string& where, const DocumentPolicy& policy,
                 const std::string& object_id, const std::string& task,
                 const std::string& document) {
  const std::string skill = "'" + object_id + "'/'" + task + "'";
  if (object_id.empty() || task.empty()) {
    throw StoreError(where + ": a skill needs an object id and a task (got " + skill + ")");
  }
  if (document.size() > policy.max_bytes) {
    throw StoreError(where + ": skill document for " + skill + " is " +
                     std::to_string(document.size()) + " bytes, above max_document_bytes (" +
                     std::to_string(policy.max_bytes) + ")");
  }
  if (!policy.validate) return;
  try {
    (void)from_document(document, object_id + "/" + task);
  } catch (const SkillDocumentError& e) {
    throw StoreError(where + ": refused a malformed skill document: " + e.what());
  }
}

void check_restore(const std::string& where, const DocumentPolicy& policy,
                   const SkillRecord& record) {
  check_skill(where, policy, record.object_id, record.task, record.document);
  if (record.version < 1) {
    throw StoreError(where + ": cannot restore " + record.object_id + "/" + record.task +
                     " version " + std::to_string(record.version) + ": versions start at 1");
  }
}

void check_restore_above(const std::string& where, const SkillRecord& record, std::int64_t latest) {
  if (record.version <= latest) {
    throw StoreError(where + ": cannot restore " + record.object_id + "/" + record.task +
                     " version " + std::to_string(record.version) +
                     ": the store is already at version " + std::to_string(latest));
  }
}

StoreError unknown_object_error(const std::string& where, const std::string& object_id,
                                const std::string& task) {
  return StoreError(where + ": cannot store skill '" + task + "' for unknown object '" + object_id +
                    "' (put_object it first)");
}

StoreError unknown_version_error(const std::string& where, const Acknowledgement& ack) {
  return StoreError(where + ": cannot acknowledge " + ack.object_id + "/" + ack.task + " version " +
                    std::to_string(ack.version) + ": no such version");
}

int StoreSubscribers::add(Callback callback, std::int64_t seen) {
  std::lock_guard<std::mutex> lock(mutex_);
  const int id = next_id_++;
  subscriptions_[id] = Subscription{std::move(callback), seen};
  return id;
}

void StoreSubscribers::remove(int subscription) {
  std::lock_guard<std::mutex> lock(mutex_);
  subscriptions_.erase(subscription);
}

bool StoreSubscribers::empty() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return subscriptions_.empty();
}

std::int64_t StoreSubscribers::oldest_seen() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::int64_t oldest = std::numeric_limits<std::int64_t>::max();
  for (const auto& entry : subscriptions_) oldest = std::min(oldest, entry.second.seen);
  return oldest;
}

std::vector<StoreSubscribers::Batch> StoreSubscribers::take(const std::vector<StoreEvent>& events) {
  std::vector<Batch> due;
  if (events.empty()) return due;
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& [id, subscription] : subscriptions_) {
    Batch batch{id, {}};
    for (const auto& e : events) {
      if (e.sequence > subscription.seen) batch.events.push_back(e);
    }
    if (batch.events.empty()) continue;
    subscription.seen = batch.events.back().sequence;
    due.push_back(std::move(batch));
  }
  return due;
}

std::size_t StoreSubscribers::deliver(const std::vector<Batch>& batches) const {
  std::size_t delivered = 0;
  for (const auto& batch : batches) {
    Callback callback;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = subscriptions_.find(batch.subscription);
      if (it == subscriptions_.end()) continue;
      callback = it->second.callback;
    }
    for (const auto& e : batch.events) {
      callback(e);
      ++delivered;
    }
  }
  return delivered;
}

}  // namespace rhr::sdk
