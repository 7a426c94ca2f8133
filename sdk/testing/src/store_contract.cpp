// The store contract (store.hpp): objects, versioned skills, behaviours, the event log,
// notifications and acknowledgements. A store may be persistent and shared, so every
// test works on ids of its own and measures the event log from where it found it.

#include <algorithm>
#include <chrono>
#include <ctime>
#include <limits>
#include <memory>
#include <set>
#include <thread>

#include "rhr/sdk/store.hpp"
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

}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(StoreContract);
INSTANTIATE_TEST_SUITE_P(Contract, StoreContract, ::testing::ValuesIn(subjects(sdk::Kind::Store)),
                         detail::subject_test_name);

}  // namespace rhr::testing
