// The store contract (store.hpp): objects, versioned skills, behaviours, the event log,
// notifications and acknowledgements. A store may be persistent and shared, so every
// test works on ids of its own and measures the event log from where it found it.

#include <algorithm>
#include <chrono>
#include <ctime>
#include <functional>
#include <limits>
#include <memory>
#include <set>
#include <thread>

#include "rhr/sdk/store.hpp"
#include "rhr/sdk/store_support.hpp"
#include "suite_support.hpp"

namespace rhr::testing {
namespace {

using namespace std::chrono_literals;
using sdk::Acknowledgement;
using sdk::Behaviour;
using sdk::ObjectRecord;
using sdk::Provenance;
using sdk::SkillRecord;
using sdk::Store;
using sdk::StoreError;
using sdk::StoreEvent;

// Text that breaks naive quoting in SQL, YAML, CSV or key=value encodings.
const std::string kHostile = "'; DROP TABLE x; --\" \\ \n,;=:{}[]#&*!|>%@`";

class StoreContract : public detail::ContractTest<Store> {
 protected:
  void SetUp() override {
    ContractTest::SetUp();
    prefix_ = detail::unique_token("contract");
  }
  std::string id(const std::string& what) const { return prefix_ + "_" + what; }

  ObjectRecord object(const std::string& what) const {
    ObjectRecord o;
    o.id = id(what);
    o.name = "contract " + what;
    o.attributes = {{"tag", "17"}, {"colour", "red"}, {"contract_run", prefix_}};
    return o;
  }

  std::string prefix_;
};

Provenance provenance(const std::string& by) {
  Provenance p;
  p.taught_by = by;
  p.robot = "contract_robot";
  p.demonstrations = 4;
  p.figures = {{"rmse", "0.0125"}, {"note", kHostile}};
  return p;
}

// The highest sequence in the log so far, from which a test measures its own events.
std::int64_t last_sequence(const Store& store) {
  const auto events = store.events_since(std::numeric_limits<std::int64_t>::min());
  std::int64_t last = 0;
  for (const auto& e : events) last = std::max(last, e.sequence);
  return last;
}

void expect_same_object(const ObjectRecord& got, const ObjectRecord& want) {
  EXPECT_EQ(got.id, want.id);
  EXPECT_EQ(got.name, want.name);
  EXPECT_EQ(got.attributes, want.attributes);
}

void expect_same_provenance(const Provenance& got, const Provenance& want) {
  EXPECT_EQ(got.taught_by, want.taught_by);
  EXPECT_EQ(got.robot, want.robot);
  EXPECT_EQ(got.demonstrations, want.demonstrations);
  EXPECT_EQ(got.figures, want.figures);
}

std::set<std::string> ids_of(const std::vector<ObjectRecord>& objects) {
  std::set<std::string> out;
  for (const auto& o : objects) out.insert(o.id);
  return out;
}

// Polls until `done` holds or `timeout` passes (notifications may cross processes).
template <class Pred>
std::size_t poll_until(Store& store, Pred done, std::chrono::milliseconds timeout) {
  std::size_t delivered = 0;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    delivered += store.poll_notifications();
    if (done() || std::chrono::steady_clock::now() > deadline) return delivered;
    std::this_thread::sleep_for(10ms);
  }
}

TEST_P(StoreContract, ObjectsRoundTripWithTheirAttributes) {
  Store& store = *subject_;
  ObjectRecord spoon = object("spoon");
  spoon.attributes["shape"] = "long, thin; concave";
  spoon.attributes["hostile"] = kHostile;
  spoon.attributes["quoted \"key\""] = "it's";
  spoon.attributes["empty"] = "";
  spoon.attributes["unicode"] = "caf\xc3\xa9 \xe2\x82\xac";
  store.put_object(spoon);
  const auto got = store.get_object(spoon.id);
  ASSERT_TRUE(got.has_value());
  expect_same_object(*got, spoon);
  EXPECT_FALSE(store.get_object(id("never_put")).has_value());
}

TEST_P(StoreContract, PuttingAnObjectAgainReplacesIt) {
  Store& store = *subject_;
  ObjectRecord cup = object("cup");
  store.put_object(cup);
  cup.name = "renamed cup";
  cup.attributes.erase("tag");
  cup.attributes["colour"] = "blue";
  store.put_object(cup);
  const auto got = store.get_object(cup.id);
  ASSERT_TRUE(got.has_value());
  expect_same_object(*got, cup);
}

TEST_P(StoreContract, FindObjectsMatchesEveryGivenAttribute) {
  Store& store = *subject_;
  ObjectRecord a = object("a"), b = object("b"), c = object("c");
  b.attributes["colour"] = "blue";
  c.attributes["shape"] = "round";
  c.attributes["hostile"] = kHostile;
  for (const auto& o : {a, b, c}) store.put_object(o);

  EXPECT_EQ(ids_of(store.find_objects({{"contract_run", prefix_}})),
            (std::set<std::string>{a.id, b.id, c.id}));
  EXPECT_EQ(ids_of(store.find_objects({{"contract_run", prefix_}, {"colour", "red"}})),
            (std::set<std::string>{a.id, c.id}));
  EXPECT_EQ(ids_of(store.find_objects(
                {{"contract_run", prefix_}, {"colour", "red"}, {"shape", "round"}})),
            (std::set<std::string>{c.id}));
  EXPECT_EQ(ids_of(store.find_objects({{"contract_run", prefix_}, {"hostile", kHostile}})),
            (std::set<std::string>{c.id}));
  EXPECT_TRUE(store.find_objects({{"contract_run", prefix_}, {"colour", "green"}}).empty());
  EXPECT_TRUE(store.find_objects({{"contract_run", prefix_ + "'"}}).empty())
      << "attribute values match exactly, not by pattern";
  const auto all = ids_of(store.find_objects({}));
  for (const auto& o : {a, b, c}) {
    EXPECT_EQ(all.count(o.id), 1u) << "no attributes given: every object matches";
  }
}

TEST_P(StoreContract, UploadForAnUnknownObjectIsRefusedAndWritesNothing) {
  Store& store = *subject_;
  const std::int64_t base = last_sequence(store);
  const std::string ghost = id("ghost");
  EXPECT_THROW(store.upload_skill(ghost, "feed", "document", provenance("t")), StoreError);
  EXPECT_FALSE(store.download_skill(ghost, "feed").has_value());
  EXPECT_TRUE(store.list_skills(ghost).empty());
  for (const auto& e : store.events_since(base)) {
    EXPECT_NE(e.object_id, ghost) << "a refused upload left an event";
  }
}

TEST_P(StoreContract, VersionsCountUpPerObjectAndTask) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon"), bowl = object("bowl");
  store.put_object(spoon);
  store.put_object(bowl);
  for (std::int64_t v = 1; v <= 3; ++v) {
    EXPECT_EQ(
        store.upload_skill(spoon.id, "feed", "feed v" + std::to_string(v), provenance("alice")), v);
  }
  EXPECT_EQ(store.upload_skill(spoon.id, "stir", "stir v1", provenance("bob")), 1)
      << "versions are independent per task";
  EXPECT_EQ(store.upload_skill(bowl.id, "feed", "bowl feed v1", provenance("bob")), 1)
      << "versions are independent per object";
  EXPECT_EQ(store.upload_skill(spoon.id, "feed", "feed v4", provenance("alice")), 4);
}

TEST_P(StoreContract, DownloadGivesTheLatestOrTheAskedVersion) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  const double before = static_cast<double>(std::time(nullptr));
  for (int v = 1; v <= 3; ++v) {
    store.upload_skill(spoon.id, "feed", "feed v" + std::to_string(v),
                       provenance("teacher " + std::to_string(v)));
  }
  const auto latest = store.download_skill(spoon.id, "feed");
  ASSERT_TRUE(latest.has_value());
  EXPECT_EQ(latest->object_id, spoon.id);
  EXPECT_EQ(latest->task, "feed");
  EXPECT_EQ(latest->version, 3);
  EXPECT_EQ(latest->document, "feed v3");
  expect_same_provenance(latest->provenance, provenance("teacher 3"));
  EXPECT_GE(latest->created_s, before - 5) << "created_s is seconds since the Unix epoch";
  EXPECT_LE(latest->created_s, static_cast<double>(std::time(nullptr)) + 5);

  const auto second = store.download_skill(spoon.id, "feed", 2);
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->version, 2);
  EXPECT_EQ(second->document, "feed v2");
  expect_same_provenance(second->provenance, provenance("teacher 2"));

  EXPECT_FALSE(store.download_skill(spoon.id, "feed", 4).has_value());
  EXPECT_FALSE(store.download_skill(spoon.id, "feed", 0).has_value());
  EXPECT_FALSE(store.download_skill(spoon.id, "stir").has_value());
  EXPECT_FALSE(store.download_skill(id("ghost"), "feed").has_value());
}

TEST_P(StoreContract, DocumentsRoundTripUnchanged) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  std::string large;
  while (large.size() < 200 * 1024) large += "means: [0.125, -3.5e-7, 42]\n";
  const std::vector<std::string> documents = {
      "method: seds\nstate_names: [x, y, z]\ntarget: [0, 0, 0.1]\n",
      kHostile,
      "",
      "  indented\n\ttabbed\r\nwindows line\n",
      large,
  };
  for (std::size_t i = 0; i < documents.size(); ++i) {
    const std::int64_t v = store.upload_skill(spoon.id, "feed", documents[i], provenance("t"));
    const auto got = store.download_skill(spoon.id, "feed", v);
    ASSERT_TRUE(got.has_value()) << "document " << i;
    EXPECT_TRUE(got->document == documents[i])
        << "document " << i << " (" << documents[i].size() << " bytes) came back as "
        << got->document.size() << " bytes";
  }
}

TEST_P(StoreContract, ListSkillsGivesTheLatestOfEachTask) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon"), bare = object("bare");
  store.put_object(spoon);
  store.put_object(bare);
  store.upload_skill(spoon.id, "feed", "feed v1", provenance("t"));
  store.upload_skill(spoon.id, "stir", "stir v1", provenance("t"));
  store.upload_skill(spoon.id, "feed", "feed v2", provenance("t"));
  auto skills = store.list_skills(spoon.id);
  ASSERT_EQ(skills.size(), 2u);
  std::sort(skills.begin(), skills.end(),
            [](const SkillRecord& a, const SkillRecord& b) { return a.task < b.task; });
  EXPECT_EQ(skills[0].task, "feed");
  EXPECT_EQ(skills[0].version, 2);
  EXPECT_EQ(skills[0].document, "feed v2");
  EXPECT_EQ(skills[1].task, "stir");
  EXPECT_EQ(skills[1].version, 1);
  for (const auto& s : skills) EXPECT_EQ(s.object_id, spoon.id);
  EXPECT_TRUE(store.list_skills(bare.id).empty());
  EXPECT_TRUE(store.list_skills(id("ghost")).empty());
}

TEST_P(StoreContract, BehavioursCanBeStoredListedReplacedAndRemoved) {
  Store& store = *subject_;
  Behaviour table;
  table.name = id("set_the_table");
  table.goal = "the table is set; " + kHostile;
  table.steps = {{id("plate"), "place"}, {id("spoon"), "place"}, {id("cup"), "fill"}};
  store.put_behaviour(table);

  auto got = store.get_behaviour(table.name);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->name, table.name);
  EXPECT_EQ(got->goal, table.goal);
  ASSERT_EQ(got->steps.size(), table.steps.size());
  for (std::size_t i = 0; i < table.steps.size(); ++i) {
    EXPECT_EQ(got->steps[i].object_id, table.steps[i].object_id) << "step " << i;
    EXPECT_EQ(got->steps[i].task, table.steps[i].task) << "step " << i;
  }
  auto listed = store.list_behaviours();
  EXPECT_EQ(std::count_if(listed.begin(), listed.end(),
                          [&](const Behaviour& b) { return b.name == table.name; }),
            1);

  table.steps.pop_back();
  table.goal = "half set";
  store.put_behaviour(table);
  got = store.get_behaviour(table.name);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->goal, "half set");
  EXPECT_EQ(got->steps.size(), 2u) << "putting a behaviour again replaces it";

  EXPECT_TRUE(store.remove_behaviour(table.name));
  EXPECT_FALSE(store.get_behaviour(table.name).has_value());
  EXPECT_FALSE(store.remove_behaviour(table.name)) << "nothing left to remove";
  listed = store.list_behaviours();
  EXPECT_EQ(std::count_if(listed.begin(), listed.end(),
                          [&](const Behaviour& b) { return b.name == table.name; }),
            0);
  EXPECT_FALSE(store.get_behaviour(id("never_put")).has_value());
}

TEST_P(StoreContract, EventsSinceListsEveryUploadInOrder) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  const std::int64_t base = last_sequence(store);
  store.upload_skill(spoon.id, "feed", "1", provenance("t"));
  store.upload_skill(spoon.id, "stir", "1", provenance("t"));
  store.upload_skill(spoon.id, "feed", "2", provenance("t"));

  std::vector<StoreEvent> ours;
  std::int64_t previous = base;
  for (const auto& e : store.events_since(base)) {
    EXPECT_GT(e.sequence, previous) << "events are oldest first, sequences increasing";
    previous = e.sequence;
    if (e.object_id == spoon.id) ours.push_back(e);
  }
  ASSERT_EQ(ours.size(), 3u);
  EXPECT_EQ(ours[0].task, "feed");
  EXPECT_EQ(ours[0].version, 1);
  EXPECT_EQ(ours[1].task, "stir");
  EXPECT_EQ(ours[1].version, 1);
  EXPECT_EQ(ours[2].task, "feed");
  EXPECT_EQ(ours[2].version, 2);

  const auto tail = store.events_since(ours[1].sequence);
  ASSERT_FALSE(tail.empty());
  EXPECT_EQ(tail.front().sequence, ours[2].sequence) << "only events after the given one";
  for (const auto& e : tail) EXPECT_GT(e.sequence, ours[1].sequence);
  EXPECT_TRUE(store.events_since(last_sequence(store)).empty());
  if (base == 0) {
    // A store this test found empty lists every upload from the beginning.
    EXPECT_EQ(store.events_since(0).size(), 3u);
  }
}

TEST_P(StoreContract, SubscribersSeeEachNewVersionOnce) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  store.upload_skill(spoon.id, "feed", "before subscribing", provenance("t"));

  auto first = std::make_shared<std::vector<StoreEvent>>();
  auto second = std::make_shared<std::vector<StoreEvent>>();
  const std::string watched = spoon.id;
  const int a = store.subscribe([first, watched](const StoreEvent& e) {
    if (e.object_id == watched) first->push_back(e);
  });
  const int b = store.subscribe([second, watched](const StoreEvent& e) {
    if (e.object_id == watched) second->push_back(e);
  });
  EXPECT_NE(a, b) << "subscription ids are distinct";

  store.upload_skill(spoon.id, "feed", "v2", provenance("t"));
  store.upload_skill(spoon.id, "stir", "v1", provenance("t"));
  const std::size_t delivered = poll_until(
      store, [&] { return first->size() >= 2 && second->size() >= 2; }, 5000ms);
  EXPECT_GE(delivered, 2u) << "poll_notifications counts what it delivered";
  // Late duplicates would show up in further polls.
  for (int i = 0; i < 5; ++i) {
    store.poll_notifications();
    std::this_thread::sleep_for(10ms);
  }
  for (const auto* seen : {first.get(), second.get()}) {
    ASSERT_EQ(seen->size(), 2u) << "each new version exactly once, nothing from before";
    EXPECT_EQ((*seen)[0].task, "feed");
    EXPECT_EQ((*seen)[0].version, 2);
    EXPECT_EQ((*seen)[1].task, "stir");
    EXPECT_EQ((*seen)[1].version, 1);
    EXPECT_LT((*seen)[0].sequence, (*seen)[1].sequence);
  }
  store.unsubscribe(a);
  store.unsubscribe(b);
}

TEST_P(StoreContract, UnsubscribedCallbacksHearNothing) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  auto kept = std::make_shared<std::vector<StoreEvent>>();
  auto dropped = std::make_shared<std::vector<StoreEvent>>();
  const std::string watched = spoon.id;
  const int k = store.subscribe([kept, watched](const StoreEvent& e) {
    if (e.object_id == watched) kept->push_back(e);
  });
  const int d = store.subscribe([dropped, watched](const StoreEvent& e) {
    if (e.object_id == watched) dropped->push_back(e);
  });
  store.upload_skill(spoon.id, "feed", "v1", provenance("t"));
  poll_until(
      store, [&] { return kept->size() >= 1 && dropped->size() >= 1; }, 5000ms);
  ASSERT_EQ(dropped->size(), 1u);

  store.unsubscribe(d);
  store.upload_skill(spoon.id, "feed", "v2", provenance("t"));
  poll_until(
      store, [&] { return kept->size() >= 2; }, 5000ms);
  for (int i = 0; i < 5; ++i) {
    store.poll_notifications();
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(kept->size(), 2u);
  EXPECT_EQ(dropped->size(), 1u) << "an unsubscribed callback was called";
  store.unsubscribe(k);
}

TEST_P(StoreContract, AcknowledgementsRoundTrip) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  store.upload_skill(spoon.id, "feed", "v1", provenance("t"));
  store.upload_skill(spoon.id, "feed", "v2", provenance("t"));
  store.upload_skill(spoon.id, "stir", "v1", provenance("t"));
  const std::vector<Acknowledgement> feed = {
      {"robot_a", spoon.id, "feed", 1, 1700000000.25},
      {"robot_b; " + kHostile, spoon.id, "feed", 2, 1700000100.5},
  };
  const Acknowledgement stir{"robot_a", spoon.id, "stir", 1, 1700000200.0};
  for (const auto& ack : feed) store.acknowledge(ack);
  store.acknowledge(stir);

  auto got = store.acknowledgements(spoon.id, "feed");
  ASSERT_EQ(got.size(), feed.size());
  std::sort(got.begin(), got.end(), [](const Acknowledgement& x, const Acknowledgement& y) {
    return x.version < y.version;
  });
  for (std::size_t i = 0; i < feed.size(); ++i) {
    EXPECT_EQ(got[i].robot, feed[i].robot);
    EXPECT_EQ(got[i].object_id, feed[i].object_id);
    EXPECT_EQ(got[i].task, feed[i].task);
    EXPECT_EQ(got[i].version, feed[i].version);
    EXPECT_NEAR(got[i].time_s, feed[i].time_s, 1e-3);
  }
  const auto stirs = store.acknowledgements(spoon.id, "stir");
  ASSERT_EQ(stirs.size(), 1u);
  EXPECT_EQ(stirs[0].robot, "robot_a");
  EXPECT_TRUE(store.acknowledgements(spoon.id, "pour").empty());
}

TEST_P(StoreContract, InjectionLookingIdsAndTasksAreKeptVerbatim) {
  Store& store = *subject_;
  ObjectRecord o = object("x'); DROP TABLE objects; --");
  o.name = kHostile;
  store.put_object(o);
  const std::string task = "feed\"; DELETE FROM skills; --";
  EXPECT_EQ(store.upload_skill(o.id, task, "v1", provenance("t")), 1);
  const auto got = store.download_skill(o.id, task);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->object_id, o.id);
  EXPECT_EQ(got->task, task);
  expect_same_object(*store.get_object(o.id), o);
  const auto skills = store.list_skills(o.id);
  ASSERT_EQ(skills.size(), 1u);
  EXPECT_EQ(skills[0].task, task);
  EXPECT_TRUE(store.list_skills(id("x")).empty()) << "ids match exactly, not by pattern";
}

TEST_P(StoreContract, AnOfflineSubscriberCatchesUpBySequence) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  store.upload_skill(spoon.id, "feed", "v1", provenance("t"));
  // The subscriber saw everything up to here, then went offline.
  const std::int64_t seen = last_sequence(store);
  for (int v = 2; v <= 4; ++v) store.upload_skill(spoon.id, "feed", "v", provenance("t"));
  std::vector<std::int64_t> missed;
  for (const auto& e : store.events_since(seen)) {
    if (e.object_id == spoon.id) missed.push_back(e.version);
  }
  EXPECT_EQ(missed, (std::vector<std::int64_t>{2, 3, 4}));
  // Subscribing again delivers only what comes after, so catch-up plus subscription
  // gives each version once.
  auto heard = std::make_shared<std::vector<std::int64_t>>();
  const std::string watched = spoon.id;
  const int sub = store.subscribe([heard, watched](const StoreEvent& e) {
    if (e.object_id == watched) heard->push_back(e.version);
  });
  store.upload_skill(spoon.id, "feed", "v5", provenance("t"));
  poll_until(
      store, [&] { return !heard->empty(); }, 5000ms);
  EXPECT_EQ(*heard, (std::vector<std::int64_t>{5}));
  store.unsubscribe(sub);
}

// Stores whose instances share their data (a file, a server) must notify across them;
// instances that do not share (memory) are skipped.
TEST_P(StoreContract, InstancesOnOneStoreHearEachOther) {
  Store& writer = *subject_;
  std::shared_ptr<Store> reader = fresh();
  ASSERT_NE(reader, nullptr);
  const ObjectRecord spoon = object("spoon");
  writer.put_object(spoon);
  if (!reader->get_object(spoon.id)) GTEST_SKIP() << "instances of this store do not share data";
  auto heard = std::make_shared<std::vector<StoreEvent>>();
  const std::string watched = spoon.id;
  const int sub = reader->subscribe([heard, watched](const StoreEvent& e) {
    if (e.object_id == watched) heard->push_back(e);
  });
  writer.upload_skill(spoon.id, "feed", "v1", provenance("t"));
  writer.upload_skill(spoon.id, "feed", "v2", provenance("t"));
  poll_until(
      *reader, [&] { return heard->size() >= 2; }, 5000ms);
  ASSERT_EQ(heard->size(), 2u);
  EXPECT_EQ((*heard)[0].version, 1);
  EXPECT_EQ((*heard)[1].version, 2);
  EXPECT_EQ(reader->download_skill(spoon.id, "feed")->document, "v2");
  reader->unsubscribe(sub);
}

TEST_P(StoreContract, ConcurrentUploadsThroughTwoInstancesGetDistinctVersions) {
  std::shared_ptr<Store> other = fresh();
  ASSERT_NE(other, nullptr);
  const ObjectRecord spoon = object("spoon");
  subject_->put_object(spoon);
  if (!other->get_object(spoon.id)) GTEST_SKIP() << "instances of this store do not share data";
  std::vector<std::int64_t> a, b;
  std::thread t([&] {
    for (int i = 0; i < 20; ++i)
      a.push_back(other->upload_skill(spoon.id, "feed", "a", provenance("a")));
  });
  for (int i = 0; i < 20; ++i)
    b.push_back(subject_->upload_skill(spoon.id, "feed", "b", provenance("b")));
  t.join();
  std::set<std::int64_t> all(a.begin(), a.end());
  all.insert(b.begin(), b.end());
  EXPECT_EQ(all.size(), 40u) << "no version given twice";
  EXPECT_EQ(*all.begin(), 1);
  EXPECT_EQ(*all.rbegin(), 40);
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  EXPECT_TRUE(std::is_sorted(b.begin(), b.end())) << "versions are monotonic for each writer";
}

// --- 1.2: import_contents() and find_damage() -------------------------------------------

// Whether the subject was built against rhr.store 1.2 or later (0.0: this SDK's).
bool has_import(const Subject& subject) {
  const sdk::Version v = subject.interface_version;
  return !(v.major == 1 && v.minor < 2) || (v.major == 0 && v.minor == 0);
}

#define RHR_REQUIRE_STORE_1_2()                                                      \
  if (!has_import(GetParam())) {                                                     \
    GTEST_SKIP() << "built against rhr.store " << GetParam().interface_version.str() \
                 << ": no import_contents or find_damage";                           \
  }

// The message of the StoreError `f` throws, or a failure.
std::string refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const StoreError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no StoreError";
  return "";
}

bool has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

SkillRecord version_of(const std::string& object_id, const std::string& task, std::int64_t v,
                       double created_s) {
  return SkillRecord{object_id, task, v, task + " v" + std::to_string(v), provenance("importer"),
                     created_s};
}

// Two objects, three versions (with a gap), a receipt and a behaviour.
sdk::StoreContents sample(const std::string& spoon, const std::string& cup,
                          const std::string& behaviour) {
  sdk::StoreContents c;
  c.objects = {{spoon, "spoon", {{"colour", "silver"}, {"hostile", kHostile}}}, {cup, "cup", {}}};
  c.versions = {version_of(spoon, "feed", 2, 1600000000.5),
                version_of(spoon, "feed", 5, 1600000100.25),
                version_of(cup, "stir", 1, 1600000200.0)};
  c.acknowledgements = {{"robot_a", spoon, "feed", 5, 1600000300.75}};
  c.behaviours = {{behaviour, "lunch", {{cup, "stir"}, {spoon, "feed"}}}};
  return c;
}

// Nothing of `c` is in the store.
void expect_none_of(const Store& store, const sdk::StoreContents& c, const std::string& when) {
  for (const auto& o : c.objects) {
    EXPECT_FALSE(store.get_object(o.id).has_value()) << when << ": object " << o.id;
  }
  for (const auto& v : c.versions) {
    EXPECT_FALSE(store.download_skill(v.object_id, v.task, v.version).has_value())
        << when << ": " << v.object_id << "/" << v.task << " version " << v.version;
  }
  for (const auto& b : c.behaviours) {
    EXPECT_FALSE(store.get_behaviour(b.name).has_value()) << when << ": behaviour " << b.name;
  }
}

TEST_P(StoreContract, ImportKeepsEveryRecordAsGiven) {
  RHR_REQUIRE_STORE_1_2();
  Store& store = *subject_;
  const std::int64_t base = last_sequence(store);
  const auto c = sample(id("spoon"), id("cup"), id("lunch"));
  store.import_contents(c);
  expect_same_object(*store.get_object(id("spoon")), c.objects[0]);
  expect_same_object(*store.get_object(id("cup")), c.objects[1]);
  EXPECT_EQ(store.skill_versions(id("spoon"), "feed"), (std::vector<std::int64_t>{2, 5}));
  for (const auto& v : c.versions) {
    const auto got = store.download_skill(v.object_id, v.task, v.version);
    ASSERT_TRUE(got.has_value()) << v.object_id << "/" << v.task << " version " << v.version;
    EXPECT_EQ(got->document, v.document);
    EXPECT_EQ(got->created_s, v.created_s);
    expect_same_provenance(got->provenance, v.provenance);
  }
  const auto acks = store.acknowledgements(id("spoon"), "feed");
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].robot, "robot_a");
  EXPECT_EQ(acks[0].version, 5);
  EXPECT_EQ(acks[0].time_s, 1600000300.75);
  const auto lunch = store.get_behaviour(id("lunch"));
  ASSERT_TRUE(lunch.has_value());
  ASSERT_EQ(lunch->steps.size(), 2u);
  EXPECT_EQ(lunch->steps[1].object_id, id("spoon"));
  std::size_t ours = 0;
  for (const auto& e : store.events_since(base)) {
    if (e.object_id == id("spoon") || e.object_id == id("cup")) ++ours;
  }
  EXPECT_EQ(ours, 3u) << "each imported version is an event";
  EXPECT_EQ(store.upload_skill(id("spoon"), "feed", "feed v6", provenance("t")), 6)
      << "uploads continue after the imported versions";
}

TEST_P(StoreContract, ARefusedImportWritesNothingAndTheFixedOneThenGoesIn) {
  RHR_REQUIRE_STORE_1_2();
  Store& store = *subject_;
  const ObjectRecord kept = object("kept");
  store.put_object(kept);
  for (int i = 0; i < 3; ++i) store.upload_skill(kept.id, "feed", "kept", provenance("t"));
  const std::int64_t base = last_sequence(store);

  // The last version would take a stored skill back: refused after everything before it.
  const auto fresh = sample(id("spoon"), id("cup"), id("lunch"));
  auto c = fresh;
  c.versions.push_back(version_of(kept.id, "feed", 2, 1600000400.0));
  std::string m = refusal([&] { store.import_contents(c); });
  EXPECT_TRUE(has(m, kept.id)) << m;
  expect_none_of(store, fresh, "a version not above the store's");
  EXPECT_EQ(store.skill_versions(kept.id, "feed"), (std::vector<std::int64_t>{1, 2, 3}));

  // A receipt of a version neither given nor stored.
  c = fresh;
  c.acknowledgements.push_back({"robot_b", id("cup"), "stir", 7, 1.0});
  m = refusal([&] { store.import_contents(c); });
  EXPECT_TRUE(has(m, "version 7")) << m;
  expect_none_of(store, fresh, "an acknowledgement of no version");

  // A version of an object neither given nor stored.
  c = fresh;
  c.versions.push_back(version_of(id("ghost"), "feed", 1, 1.0));
  m = refusal([&] { store.import_contents(c); });
  EXPECT_TRUE(has(m, id("ghost"))) << m;
  expect_none_of(store, fresh, "a version of no object");
  for (const auto& e : store.events_since(base)) {
    EXPECT_NE(e.object_id, id("spoon")) << "a refused import left an event";
  }

  store.import_contents(fresh);
  EXPECT_TRUE(store.get_object(id("spoon")).has_value());
  EXPECT_EQ(store.skill_versions(id("spoon"), "feed"), (std::vector<std::int64_t>{2, 5}));
  EXPECT_TRUE(store.get_behaviour(id("lunch")).has_value());
}

TEST_P(StoreContract, AnImportThatRepeatsARecordOrHasANulByteIsRefusedNamingIt) {
  RHR_REQUIRE_STORE_1_2();
  Store& store = *subject_;
  const auto good = sample(id("spoon"), id("cup"), id("lunch"));
  struct Case {
    const char* what;
    std::function<void(sdk::StoreContents&)> spoil;
    std::vector<std::string> said;  // in the message
  };
  const std::string nul_id = id("sp") + std::string(1, '\0') + "oon";
  const std::vector<Case> cases = {
      {"an object twice",
       [&](sdk::StoreContents& c) { c.objects.push_back(c.objects[0]); },
       {"objects[2]", id("spoon"), "twice", "first objects[0]"}},
      {"a behaviour twice",
       [&](sdk::StoreContents& c) { c.behaviours.push_back(c.behaviours[0]); },
       {"behaviours[1]", id("lunch"), "twice"}},
      {"a version twice",
       [&](sdk::StoreContents& c) { c.versions.push_back(c.versions[1]); },
       {"versions[3]", "version 5", "twice"}},
      {"versions going down",
       [&](sdk::StoreContents& c) { std::swap(c.versions[0], c.versions[1]); },
       {"versions[1]", "version 2", "ascend"}},
      {"a receipt twice",
       [&](sdk::StoreContents& c) { c.acknowledgements.push_back(c.acknowledgements[0]); },
       {"acknowledgements[1]", "robot_a", "twice"}},
      {"a NUL in an object id",
       [&](sdk::StoreContents& c) { c.objects[1].id = nul_id; },
       {"objects[1]", "NUL", "\\0oon"}},
      {"a NUL in a task",
       [&](sdk::StoreContents& c) { c.versions[2].task = std::string("st\0ir", 5); },
       {"versions[2]", "NUL", "st\\0ir"}},
      {"a NUL in a behaviour name",
       [&](sdk::StoreContents& c) { c.behaviours[0].name += std::string(1, '\0'); },
       {"behaviours[0]", "NUL"}},
      {"a NUL in a robot",
       [&](sdk::StoreContents& c) { c.acknowledgements[0].robot = std::string("rob\0ot", 6); },
       {"acknowledgements[0]", "NUL", "rob\\0ot"}},
      {"a name above the limit",
       [&](sdk::StoreContents& c) { c.objects[1].attributes[std::string(300, 'k')] = "v"; },
       {"objects[1]", "300 bytes", "256"}},
  };
  for (const auto& k : cases) {
    auto c = good;
    k.spoil(c);
    const std::string m = refusal([&] { store.import_contents(c); });
    for (const auto& part : k.said) EXPECT_TRUE(has(m, part)) << k.what << ": " << m;
    EXPECT_FALSE(has(m, std::string(1, '\0'))) << k.what << ": the message shows the NUL as \\0";
    expect_none_of(store, good, k.what);
  }
}

TEST_P(StoreContract, EveryCallRefusesANameWithANulByte) {
  RHR_REQUIRE_STORE_1_2();
  Store& store = *subject_;
  const std::string nul = std::string("a\0b", 3);
  ObjectRecord o = object("nul");
  o.id += nul;
  EXPECT_TRUE(has(refusal([&] { store.put_object(o); }), "NUL"));
  EXPECT_FALSE(store.get_object(o.id).has_value());
  EXPECT_FALSE(store.get_object(object("nul").id + "a").has_value()) << "not cut at the NUL";
  o = object("nul");
  o.attributes["key" + nul] = "v";
  EXPECT_TRUE(has(refusal([&] { store.put_object(o); }), "NUL"));
  EXPECT_FALSE(store.get_object(o.id).has_value());
  o = object("ok");
  store.put_object(o);
  EXPECT_TRUE(
      has(refusal([&] { store.upload_skill(o.id, "feed" + nul, "doc", provenance("t")); }), "NUL"));
  EXPECT_TRUE(store.list_skills(o.id).empty());
  Behaviour b{id("behaviour") + nul, "goal", {}};
  EXPECT_TRUE(has(refusal([&] { store.put_behaviour(b); }), "NUL"));
  EXPECT_FALSE(store.get_behaviour(b.name).has_value());
  EXPECT_FALSE(store.get_behaviour(id("behaviour") + "a").has_value());
}

TEST_P(StoreContract, AHealthyStoreShowsNoDamage) {
  RHR_REQUIRE_STORE_1_2();
  Store& store = *subject_;
  store.import_contents(sample(id("spoon"), id("cup"), id("lunch")));
  store.acknowledge({"robot_b", id("cup"), "stir", 1, 2.0});
  const sdk::StoreDamage damage = store.find_damage();
  // A shared store may hold others' damage; none of it is this test's.
  for (const auto& s : damage.orphaned_skills) EXPECT_NE(s.object_id.rfind(prefix_, 0), 0u);
  for (const auto& a : damage.orphaned_acknowledgements) {
    EXPECT_NE(a.object_id.rfind(prefix_, 0), 0u);
  }
  EXPECT_TRUE(damage.faults.empty()) << damage.faults.front();
}

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(StoreContract);
INSTANTIATE_TEST_SUITE_P(Contract, StoreContract, ::testing::ValuesIn(subjects(sdk::Kind::Store)),
                         detail::subject_test_name);

}  // namespace rhr::testing
