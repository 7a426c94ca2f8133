#include "rhr/sdk/store_support.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <set>
#include <tuple>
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

namespace {

// The offset of the first byte of `s` that is not part of well-formed UTF-8 (no overlong
// forms, no surrogates, nothing above U+10FFFF), or npos.
std::size_t utf8_error_at(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n = 0;
    unsigned lo = 0x80, hi = 0xbf;  // the range of the second byte
    if (c < 0x80) {
      ++i;
      continue;
    } else if (c >= 0xc2 && c <= 0xdf) {
      n = 2;
    } else if (c >= 0xe0 && c <= 0xef) {
      n = 3;
      if (c == 0xe0) lo = 0xa0;
      if (c == 0xed) hi = 0x9f;
    } else if (c >= 0xf0 && c <= 0xf4) {
      n = 4;
      if (c == 0xf0) lo = 0x90;
      if (c == 0xf4) hi = 0x8f;
    } else {
      return i;
    }
    if (i + n > s.size()) return i;
    for (std::size_t k = 1; k < n; ++k) {
      const auto b = static_cast<unsigned char>(s[i + k]);
      if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xbf)) return i;
    }
    i += n;
  }
  return std::string::npos;
}

}  // namespace

std::string quoted(const std::string& text) {
  static const char* const hex = "0123456789abcdef";
  constexpr std::size_t kShown = 80;
  // Text that is not UTF-8 shows its high bytes as escapes too.
  const bool utf8 = utf8_error_at(text) == std::string::npos;
  std::size_t shown = std::min(text.size(), kShown);
  while (utf8 && shown < text.size() && shown > 0 &&
         (static_cast<unsigned char>(text[shown]) & 0xc0) == 0x80) {
    --shown;  // not inside a character
  }
  std::string out = "'";
  for (std::size_t i = 0; i < shown; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == 0) {
      out += "\\0";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\\' || c == '\'') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f || (c >= 0x80 && !utf8)) {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  if (shown < text.size()) out += "...";
  return out + "'";
}

namespace {

// Each reason_* returns why a record is refused, naming it, or "" when it is accepted.

std::string text_reason(const std::string& what, const std::string& text, std::size_t max_bytes) {
  if (text.find('\0') != std::string::npos) {
    return what + " " + quoted(text) + " holds a NUL byte (at byte " +
           std::to_string(text.find('\0')) + "), which a store cannot keep in a name";
  }
  const std::size_t bad = utf8_error_at(text);
  if (bad != std::string::npos) {
    return what + " " + quoted(text) + " is not UTF-8 text (at byte " + std::to_string(bad) + ")";
  }
  if (text.size() > max_bytes) {
    return what + " " + quoted(text) + " is " + std::to_string(text.size()) + " bytes, above the " +
           std::to_string(max_bytes) + " a store keeps";
  }
  return "";
}

std::string finite_reason(const std::string& what, double v) {
  return std::isfinite(v) ? "" : what + " is " + std::to_string(v) + ", not a finite number";
}

// The first non-empty reason of `reasons`.
std::string first_of(std::initializer_list<std::string> reasons) {
  for (const auto& r : reasons) {
    if (!r.empty()) return r;
  }
  return "";
}

std::string map_reason(const std::string& owner, const char* what,
                       const std::map<std::string, std::string>& values,
                       std::size_t max_value_bytes) {
  for (const auto& [key, value] : values) {
    auto r =
        first_of({text_reason(owner + ": " + what + " key", key, kMaxStoreNameBytes),
                  text_reason(owner + ": " + what + " " + quoted(key), value, max_value_bytes)});
    if (!r.empty()) return r;
  }
  return "";
}

std::string object_reason(const ObjectRecord& object) {
  if (object.id.empty()) return "an object needs an id";
  const std::string self = "object " + quoted(object.id);
  return first_of({text_reason("object id", object.id, kMaxStoreNameBytes),
                   text_reason(self + ": name", object.name, kMaxStoreTextBytes),
                   map_reason(self, "attribute", object.attributes, kMaxStoreAttributeBytes)});
}

std::string behaviour_reason(const Behaviour& behaviour) {
  if (behaviour.name.empty()) return "a behaviour needs a name";
  const std::string self = "behaviour " + quoted(behaviour.name);
  std::string r = first_of({text_reason("behaviour name", behaviour.name, kMaxStoreNameBytes),
                            text_reason(self + ": goal", behaviour.goal, kMaxStoreTextBytes)});
  for (std::size_t i = 0; r.empty() && i < behaviour.steps.size(); ++i) {
    const std::string step = self + ": step " + std::to_string(i + 1) + ":";
    r = first_of({text_reason(step + " object", behaviour.steps[i].object_id, kMaxStoreNameBytes),
                  text_reason(step + " task", behaviour.steps[i].task, kMaxStoreNameBytes)});
  }
  return r;
}

std::string skill_name(const std::string& object_id, const std::string& task) {
  return quoted(object_id) + "/" + quoted(task);
}

// `source` names the document in the reasons of from_document().
std::string skill_reason(const DocumentPolicy& policy, const std::string& object_id,
                         const std::string& task, const std::string& document,
                         const std::string& source) {
  if (object_id.empty() || task.empty()) {
    return "a skill needs an object id and a task (got " + skill_name(object_id, task) + ")";
  }
  auto r = first_of({text_reason("skill object id", object_id, kMaxStoreNameBytes),
                     text_reason("skill task", task, kMaxStoreNameBytes)});
  if (!r.empty()) return r;
  if (document.size() > policy.max_bytes) {
    return "skill document for " + source + " is " + std::to_string(document.size()) +
           " bytes, above max_document_bytes (" + std::to_string(policy.max_bytes) + ")";
  }
  if (!policy.validate) return "";
  try {
    (void)from_document(document, source);
  } catch (const SkillDocumentError& e) {
    return std::string("refused a malformed skill document: ") + e.what();
  }
  return "";
}

std::string provenance_reason(const std::string& skill, const Provenance& p) {
  return first_of({text_reason(skill + ": taught_by", p.taught_by, kMaxStoreTextBytes),
                   text_reason(skill + ": robot", p.robot, kMaxStoreNameBytes),
                   map_reason(skill, "figure", p.figures, kMaxStoreTextBytes)});
}

std::string version_name(const SkillRecord& r) {
  return skill_name(r.object_id, r.task) + " version " + std::to_string(r.version);
}

std::string restore_reason(const DocumentPolicy& policy, const SkillRecord& r) {
  auto reason = skill_reason(policy, r.object_id, r.task, r.document,
                             r.object_id + "/" + r.task + " version " + std::to_string(r.version));
  if (!reason.empty()) return reason;
  if (r.version < 1) return "cannot restore " + version_name(r) + ": versions start at 1";
  return first_of({provenance_reason(version_name(r), r.provenance),
                   finite_reason(version_name(r) + ": created_s", r.created_s)});
}

std::string acknowledgement_reason(const Acknowledgement& a) {
  const std::string self = "acknowledgement of " + skill_name(a.object_id, a.task) + " version " +
                           std::to_string(a.version) + " by " + quoted(a.robot);
  if (a.robot.empty() || a.object_id.empty() || a.task.empty()) {
    return self + ": needs a robot, an object id and a task";
  }
  return first_of({text_reason(self + ": robot", a.robot, kMaxStoreNameBytes),
                   text_reason(self + ": object id", a.object_id, kMaxStoreNameBytes),
                   text_reason(self + ": task", a.task, kMaxStoreNameBytes),
                   finite_reason(self + ": time_s", a.time_s)});
}

std::string request_reason(const SkillRequest& r) {
  const std::string self =
      "request for " + skill_name(r.object_id, r.task) + " by " + quoted(r.robot);
  if (r.robot.empty() || r.object_id.empty() || r.task.empty()) {
    return self + ": needs a robot, an object id and a task";
  }
  if (r.rejected_version < 0) {
    return self + ": rejected_version " + std::to_string(r.rejected_version) + " is negative";
  }
  return first_of({text_reason(self + ": robot", r.robot, kMaxStoreNameBytes),
                   text_reason(self + ": object id", r.object_id, kMaxStoreNameBytes),
                   text_reason(self + ": task", r.task, kMaxStoreNameBytes),
                   text_reason(self + ": reason", r.reason, kMaxStoreTextBytes)});
}

void refuse(const std::string& where, const std::string& reason) {
  if (!reason.empty()) throw StoreError(where + ": " + reason);
}

}  // namespace

void check_object(const std::string& where, const ObjectRecord& object) {
  refuse(where, object_reason(object));
}

void check_behaviour(const std::string& where, const Behaviour& behaviour) {
  refuse(where, behaviour_reason(behaviour));
}

void check_skill(const std::string& where, const DocumentPolicy& policy,
                 const std::string& object_id, const std::string& task,
                 const std::string& document) {
  refuse(where, skill_reason(policy, object_id, task, document, object_id + "/" + task));
}

void check_provenance(const std::string& where, const std::string& object_id,
                      const std::string& task, const Provenance& provenance) {
  refuse(where, provenance_reason(skill_name(object_id, task), provenance));
}

void check_restore(const std::string& where, const DocumentPolicy& policy,
                   const SkillRecord& record) {
  refuse(where, restore_reason(policy, record));
}

void check_acknowledgement(const std::string& where, const Acknowledgement& ack) {
  refuse(where, acknowledgement_reason(ack));
}

void check_request(const std::string& where, const SkillRequest& request) {
  refuse(where, request_reason(request));
}

StoreError unknown_object_error(const std::string& where, const SkillRequest& request) {
  return StoreError(where + ": cannot file a request for " + quoted(request.task) +
                    " of unknown object " + quoted(request.object_id) + " (put_object it first)");
}

StoreError closed_request_error(const std::string& where, std::int64_t request_id, bool known) {
  return StoreError(where + ": cannot serve request " + std::to_string(request_id) + ": " +
                    (known ? "it is closed (served already)" : "no such request"));
}

void check_restore_above(const std::string& where, const SkillRecord& record, std::int64_t latest) {
  if (record.version <= latest) {
    throw StoreError(where + ": cannot restore " + version_name(record) +
                     ": the store is already at version " + std::to_string(latest) +
                     " (versions are never given twice, even after the object was removed)");
  }
}

StoreError unknown_object_error(const std::string& where, const std::string& object_id,
                                const std::string& task) {
  return StoreError(where + ": cannot store skill " + quoted(task) + " for unknown object " +
                    quoted(object_id) + " (put_object it first)");
}

StoreError unknown_version_error(const std::string& where, const Acknowledgement& ack) {
  return StoreError(where + ": cannot acknowledge " + skill_name(ack.object_id, ack.task) +
                    " version " + std::to_string(ack.version) + ": no such version");
}

std::string to_string(const ContentsItem& item) {
  static const char* const names[] = {"objects", "versions", "acknowledgements", "behaviours"};
  return std::string(names[static_cast<int>(item.part)]) + "[" + std::to_string(item.index) + "]";
}

ContentsError::ContentsError(const std::string& where, ContentsItem item, const std::string& reason,
                             std::optional<ContentsItem> first)
    : StoreError(where + ": " + to_string(item) + ": " + reason +
                 (first ? " (first " + to_string(*first) + ")" : std::string())),
      item_(item),
      first_(first),
      reason_(reason) {}

void check_contents(const std::string& where, const DocumentPolicy& policy,
                    const StoreContents& contents) {
  using Part = ContentsItem::Part;
  const auto fail = [&](Part part, std::size_t i, const std::string& reason,
                        std::optional<std::size_t> first = std::nullopt) {
    if (reason.empty()) return;
    std::optional<ContentsItem> earlier;
    if (first) earlier = ContentsItem{part, *first};
    throw ContentsError(where, ContentsItem{part, i}, reason, earlier);
  };

  std::map<std::string, std::size_t> objects;
  for (std::size_t i = 0; i < contents.objects.size(); ++i) {
    const ObjectRecord& o = contents.objects[i];
    fail(Part::Object, i, object_reason(o));
    const auto [at, fresh] = objects.emplace(o.id, i);
    if (!fresh) fail(Part::Object, i, "object " + quoted(o.id) + " is given twice", at->second);
  }

  using Skill = std::pair<std::string, std::string>;
  std::map<Skill, std::pair<std::int64_t, std::size_t>> latest;  // version, index
  for (std::size_t i = 0; i < contents.versions.size(); ++i) {
    const SkillRecord& v = contents.versions[i];
    fail(Part::Version, i, restore_reason(policy, v));
    const auto [at, fresh] =
        latest.emplace(Skill{v.object_id, v.task}, std::make_pair(v.version, i));
    if (!fresh) {
      if (v.version == at->second.first) {
        fail(Part::Version, i, version_name(v) + " is given twice", at->second.second);
      }
      if (v.version < at->second.first) {
        fail(Part::Version, i,
             version_name(v) + " comes after version " + std::to_string(at->second.first) +
                 ": a skill's versions must ascend",
             at->second.second);
      }
      at->second = {v.version, i};
    }
  }

  std::map<std::tuple<std::string, std::string, std::int64_t, std::string>, std::size_t> acks;
  for (std::size_t i = 0; i < contents.acknowledgements.size(); ++i) {
    const Acknowledgement& a = contents.acknowledgements[i];
    fail(Part::Acknowledgement, i, acknowledgement_reason(a));
    const auto [at, fresh] =
        acks.emplace(std::make_tuple(a.object_id, a.task, a.version, a.robot), i);
    if (!fresh) {
      fail(Part::Acknowledgement, i,
           "robot " + quoted(a.robot) + " acknowledges " + skill_name(a.object_id, a.task) +
               " version " + std::to_string(a.version) + " twice",
           at->second);
    }
  }

  std::map<std::string, std::size_t> behaviours;
  for (std::size_t i = 0; i < contents.behaviours.size(); ++i) {
    const Behaviour& b = contents.behaviours[i];
    fail(Part::Behaviour, i, behaviour_reason(b));
    const auto [at, fresh] = behaviours.emplace(b.name, i);
    if (!fresh) {
      fail(Part::Behaviour, i, "behaviour " + quoted(b.name) + " is given twice", at->second);
    }
  }
}

void Store::import_contents(const StoreContents& contents) {
  const std::string where = "store " + quoted(context().name.empty() ? "store" : context().name);
  // The default does not know the store's document rule, so it takes the strict one: every
  // document must be a skill document, refused before anything is written (a store that
  // keeps any document overrides this).
  check_contents(where, DocumentPolicy{kMaxSkillDocumentBytes, true}, contents);
  std::set<std::string> objects;
  for (const auto& o : contents.objects) objects.insert(o.id);
  std::map<std::pair<std::string, std::string>, const SkillRecord*> first;
  std::set<std::tuple<std::string, std::string, std::int64_t>> given;
  for (const auto& v : contents.versions) {
    if (objects.count(v.object_id) == 0 && !get_object(v.object_id)) {
      throw unknown_object_error(where, v.object_id, v.task);
    }
    first.emplace(std::make_pair(v.object_id, v.task), &v);
    given.emplace(v.object_id, v.task, v.version);
  }
  for (const auto& [skill, record] : first) {
    const auto have = skill_versions(skill.first, skill.second);
    if (!have.empty()) check_restore_above(where, *record, have.back());
  }
  for (const auto& a : contents.acknowledgements) {
    if (given.count({a.object_id, a.task, a.version}) == 0 &&
        !download_skill(a.object_id, a.task, a.version)) {
      throw unknown_version_error(where, a);
    }
  }
  for (const auto& o : contents.objects) put_object(o);
  for (const auto& v : contents.versions) restore_skill(v);
  for (const auto& a : contents.acknowledgements) acknowledge(a);
  for (const auto& b : contents.behaviours) put_behaviour(b);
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
