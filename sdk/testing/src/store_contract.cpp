// The store contract (store.hpp): objects, versioned skills, behaviours, the event log,
// notifications and acknowledgements (1.0); removal, version lists and restores (1.1);
// imports and damage (1.2); skill requests (1.3); and the behaviour store.hpp states for every
// store (list order, receipts, the first sequence, the clock of created_s, threads, documents). A
// store may be persistent and shared, so every test works on ids of its own and measures
// the event log from where it found it. Every document uploaded is a real skill document,
// so a store that validates them runs the whole suite.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <limits>
#include <memory>
#include <set>
#include <thread>

#include "rhr/sdk/skill.hpp"
#include "rhr/sdk/skill_io.hpp"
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

// A real skill document (skill_io.hpp), told apart from every other by `tag` in its
// metadata, that a store validating its documents accepts.
std::string skill_document(const std::string& tag, const std::string& note = "") {
  sdk::SkillModel m;
  m.method = "contract";
  m.state_names = {"x", "y"};
  m.frame = "target";
  m.target = Eigen::Vector2d(0.0, 0.125);
  m.priors = Eigen::VectorXd::Ones(1);
  m.means = {Eigen::Vector4d(0.1, -0.2, -0.3, 0.4)};
  m.covariances = {Eigen::MatrixXd::Identity(4, 4)};
  m.metadata = {{"tag", tag}};
  if (!note.empty()) m.metadata["note"] = note;
  return sdk::to_document(m);
}

// Seconds since the Unix epoch by the wall clock: store.hpp's clock of created_s.
double wall_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

bool declares(const Subject& subject, const std::string& parameter) {
  return std::any_of(subject.parameters.begin(), subject.parameters.end(),
                     [&](const sdk::ParamSpec& p) { return p.name == parameter; });
}

// Whether the subject was built against rhr.store major.minor or later (0.0: unknown,
// taken as this SDK's).
bool has_interface(const Subject& subject, std::uint32_t major, std::uint32_t minor) {
  const sdk::Version v = subject.interface_version;
  if (v.major == 0 && v.minor == 0) return true;
  return v.major > major || (v.major == major && v.minor >= minor);
}

// Skips a case of calls the subject's interface version does not have, saying so.
#define RHR_REQUIRE_STORE(major, minor, calls)                                                   \
  if (!has_interface(GetParam(), major##u, minor##u)) {                                          \
    RHR_NOT_RUN("'" << GetParam().name << "' is built against rhr.store "                        \
                    << GetParam().interface_version.str() << ", which has no " << calls          \
                    << "; rebuilt against an SDK with rhr.store " #major "." #minor " it runs"); \
  }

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

  // Another instance with validate_documents set as given, for a store that declares it
  // (sdk::DocumentPolicy::parameters()); null otherwise.
  std::shared_ptr<Store> with_validation(bool on) const {
    if (!declares(GetParam(), "validate_documents")) return nullptr;
    sdk::Params p;
    p.set("validate_documents", on);
    return fresh(p);
  }

  // The message of a shared-data skip: names what makes the case run.
  std::string unshared() const {
    return "instances of '" + GetParam().name +
           "' made with the same parameters do not share data; the case runs for a store "
           "whose instances share a file or a server (give them the same path or url "
           "parameter)";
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

// This test's events after `base`: those of objects whose id starts with `prefix`.
std::vector<StoreEvent> events_of(const Store& store, std::int64_t base,
                                  const std::string& prefix) {
  std::vector<StoreEvent> out;
  for (const auto& e : store.events_since(base)) {
    if (e.object_id.rfind(prefix, 0) == 0) out.push_back(e);
  }
  return out;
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

// The message of the StoreError `f` throws, or a failure.
std::string refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const StoreError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a StoreError: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no StoreError";
  return "";
}

bool has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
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

// Polls a few more times, so that late duplicates would show up.
void poll_a_little_longer(Store& store) {
  for (int i = 0; i < 5; ++i) {
    store.poll_notifications();
    std::this_thread::sleep_for(10ms);
  }
}

// First, while a store made for this run may still be empty.
TEST_P(StoreContract, TheFirstEventOfAnEmptyStoreHasSequenceOne) {
  Store& store = *subject_;
  const std::int64_t base = last_sequence(store);
  if (base != 0) {
    RHR_NOT_RUN("the store already holds events (up to sequence "
                << base
                << "); the case runs on an empty store (a new path, schema or database in "
                   "the parameters)");
  }
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  EXPECT_TRUE(store.events_since(0).empty()) << "putting an object is no event";
  store.upload_skill(spoon.id, "feed", skill_document("first"), provenance("t"));
  const auto events = store.events_since(0);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].sequence, 1) << "sequences start at 1";
  EXPECT_EQ(store.events_since(std::numeric_limits<std::int64_t>::min()).size(), 1u);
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
  EXPECT_TRUE(store.find_objects({{"contract_run", prefix_.substr(0, prefix_.size() - 1)}}).empty())
      << "attribute values match whole, not by prefix";
}

TEST_P(StoreContract, FindObjectsWithNoAttributesGivesEveryObject) {
  Store& store = *subject_;
  ObjectRecord bare = object("bare");
  bare.attributes.clear();
  const ObjectRecord full = object("full");
  store.put_object(bare);
  store.put_object(full);
  const auto all = store.find_objects({});
  const auto ids = ids_of(all);
  EXPECT_EQ(ids.count(bare.id), 1u) << "an object without attributes is among every object";
  EXPECT_EQ(ids.count(full.id), 1u);
  EXPECT_EQ(ids.size(), all.size()) << "each object once";
  for (const auto& o : all) {
    if (o.id == full.id) expect_same_object(o, full);
  }
}

// store.hpp: lists come in a stated order, whatever the order things were stored in.
TEST_P(StoreContract, ListsComeInTheirStatedOrder) {
  Store& store = *subject_;
  // Stored out of order; the names differ only in their last letter, so byte order is
  // every collation's order.
  for (const char* what : {"m", "c", "x", "a"}) store.put_object(object(what));
  std::vector<std::string> found;
  for (const auto& o : store.find_objects({{"contract_run", prefix_}})) found.push_back(o.id);
  EXPECT_EQ(found, (std::vector<std::string>{id("a"), id("c"), id("m"), id("x")}))
      << "find_objects: by id";
  found.clear();
  for (const auto& o : store.find_objects({})) {
    if (o.id.rfind(prefix_, 0) == 0) found.push_back(o.id);
  }
  EXPECT_EQ(found, (std::vector<std::string>{id("a"), id("c"), id("m"), id("x")}))
      << "find_objects({}): by id";

  const std::string spoon = id("a");
  for (const char* task : {"stir", "feed", "pour"}) {
    store.upload_skill(spoon, task, skill_document(task), provenance("t"));
  }
  std::vector<std::string> tasks;
  for (const auto& s : store.list_skills(spoon)) tasks.push_back(s.task);
  EXPECT_EQ(tasks, (std::vector<std::string>{"feed", "pour", "stir"})) << "list_skills: by task";

  for (const char* name : {"tidy", "lunch", "set"}) {
    store.put_behaviour({id(name), "goal", {{spoon, "feed"}}});
  }
  std::vector<std::string> names;
  for (const auto& b : store.list_behaviours()) {
    if (b.name.rfind(prefix_, 0) == 0) names.push_back(b.name);
  }
  EXPECT_EQ(names, (std::vector<std::string>{id("lunch"), id("set"), id("tidy")}))
      << "list_behaviours: by name";

  store.upload_skill(spoon, "feed", skill_document("feed 2"), provenance("t"));
  store.acknowledge({"robot_b", spoon, "feed", 2, 10.0});
  store.acknowledge({"robot_b", spoon, "feed", 1, 11.0});
  store.acknowledge({"robot_a", spoon, "feed", 2, 12.0});
  store.acknowledge({"robot_a", spoon, "feed", 1, 13.0});
  std::vector<std::pair<std::int64_t, std::string>> receipts;
  for (const auto& a : store.acknowledgements(spoon, "feed")) {
    receipts.emplace_back(a.version, a.robot);
  }
  EXPECT_EQ(receipts, (std::vector<std::pair<std::int64_t, std::string>>{
                          {1, "robot_a"}, {1, "robot_b"}, {2, "robot_a"}, {2, "robot_b"}}))
      << "acknowledgements: by version, then robot";
}

TEST_P(StoreContract, UploadForAnUnknownObjectIsRefusedAndWritesNothing) {
  Store& store = *subject_;
  const std::int64_t base = last_sequence(store);
  const std::string ghost = id("ghost");
  EXPECT_THROW(store.upload_skill(ghost, "feed", skill_document("ghost"), provenance("t")),
               StoreError);
  EXPECT_FALSE(store.download_skill(ghost, "feed", std::nullopt).has_value());
  EXPECT_TRUE(store.list_skills(ghost).empty());
  EXPECT_TRUE(events_of(store, base, ghost).empty()) << "a refused upload left an event";
}

TEST_P(StoreContract, VersionsCountUpPerObjectAndTask) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon"), bowl = object("bowl");
  store.put_object(spoon);
  store.put_object(bowl);
  for (std::int64_t v = 1; v <= 3; ++v) {
    EXPECT_EQ(store.upload_skill(spoon.id, "feed", skill_document("feed v" + std::to_string(v)),
                                 provenance("alice")),
              v);
  }
  EXPECT_EQ(store.upload_skill(spoon.id, "stir", skill_document("stir v1"), provenance("bob")), 1)
      << "versions are independent per task";
  EXPECT_EQ(store.upload_skill(bowl.id, "feed", skill_document("bowl feed v1"), provenance("bob")),
            1)
      << "versions are independent per object";
  EXPECT_EQ(store.upload_skill(spoon.id, "feed", skill_document("feed v4"), provenance("alice")),
            4);
}

TEST_P(StoreContract, DownloadGivesTheLatestOrTheAskedVersion) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  for (int v = 1; v <= 3; ++v) {
    store.upload_skill(spoon.id, "feed", skill_document("feed v" + std::to_string(v)),
                       provenance("teacher " + std::to_string(v)));
  }
  const auto latest = store.download_skill(spoon.id, "feed", std::nullopt);
  ASSERT_TRUE(latest.has_value());
  EXPECT_EQ(latest->object_id, spoon.id);
  EXPECT_EQ(latest->task, "feed");
  EXPECT_EQ(latest->version, 3);
  EXPECT_EQ(latest->document, skill_document("feed v3"));
  expect_same_provenance(latest->provenance, provenance("teacher 3"));

  const auto second = store.download_skill(spoon.id, "feed", 2);
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->version, 2);
  EXPECT_EQ(second->document, skill_document("feed v2"));
  expect_same_provenance(second->provenance, provenance("teacher 2"));

  EXPECT_FALSE(store.download_skill(spoon.id, "feed", 4).has_value());
  EXPECT_FALSE(store.download_skill(spoon.id, "feed", 0).has_value());
  EXPECT_FALSE(store.download_skill(spoon.id, "feed", -1).has_value());
  EXPECT_FALSE(store.download_skill(spoon.id, "stir", std::nullopt).has_value());
  EXPECT_FALSE(store.download_skill(id("ghost"), "feed", std::nullopt).has_value());
}

// store.hpp: created_s is the wall clock when upload_skill() stored the version.
TEST_P(StoreContract, CreatedTimeIsTheWallClockOfTheUpload) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  const double before = wall_s();
  store.upload_skill(spoon.id, "feed", skill_document("v1"), provenance("t"));
  std::this_thread::sleep_for(20ms);
  store.upload_skill(spoon.id, "feed", skill_document("v2"), provenance("t"));
  const double after = wall_s();
  const auto first = store.download_skill(spoon.id, "feed", 1);
  const auto second = store.download_skill(spoon.id, "feed", 2);
  ASSERT_TRUE(first && second);
  for (const auto* s : {&*first, &*second}) {
    EXPECT_GE(s->created_s, before - 1) << "version " << s->version
                                        << ": created_s is seconds since the Unix epoch by "
                                           "the wall clock (sdk::store_time_s)";
    EXPECT_LE(s->created_s, after + 1) << "version " << s->version;
  }
  EXPECT_LE(first->created_s, second->created_s) << "a later upload has a later time";
}

TEST_P(StoreContract, DocumentsRoundTripUnchanged) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  std::string large;
  while (large.size() < 200 * 1024) large += "means: [0.125, -3.5e-7, 42]; ";
  const std::vector<std::string> documents = {
      skill_document("plain"),
      skill_document("hostile", kHostile),
      skill_document("caf\xc3\xa9 \xe2\x82\xac", "  indented\n\ttabbed\r\nwindows line\n"),
      skill_document("large", large),
      // Written by hand, as a person would: comments, flow and block style.
      "# taught on the bench\nformat: rhr-skill\nformat_version: 1\nmethod: contract\n"
      "state: [x]   # one state\nframe: target\ntarget: [0.5]\ncomponents: 1\npriors: [1]\n"
      "means:\n  - [0.5, -1]\ncovariances:\n  - - [2, 0]\n    - [0, 2]\n",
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

// store.hpp: a store that does not validate documents keeps any bytes.
TEST_P(StoreContract, UnvalidatedDocumentsAreBytesKeptExactly) {
  std::shared_ptr<Store> unvalidated = with_validation(false);
  Store& store = unvalidated ? *unvalidated : *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  const std::vector<std::string> documents = {"feed v1", kHostile, "",
                                              "  indented\n\ttabbed\r\nwindows line\n",
                                              std::string("nul \0 and \xff\xfe bytes", 19)};
  for (std::size_t i = 0; i < documents.size(); ++i) {
    std::int64_t v = 0;
    ASSERT_NO_THROW(v = store.upload_skill(spoon.id, "feed", documents[i], provenance("t")))
        << "document " << i << ": a store that declares no validate_documents parameter, or "
        << "has it false, keeps documents as bytes";
    const auto got = store.download_skill(spoon.id, "feed", v);
    ASSERT_TRUE(got.has_value()) << "document " << i;
    EXPECT_TRUE(got->document == documents[i])
        << "document " << i << " (" << documents[i].size() << " bytes) came back as "
        << got->document.size() << " bytes";
  }
}

// store.hpp: a store that validates refuses a malformed document and writes nothing.
TEST_P(StoreContract, AMalformedDocumentIsRefusedWhereTheStoreValidates) {
  std::shared_ptr<Store> validating = with_validation(true);
  if (!validating) {
    RHR_NOT_RUN("'" << GetParam().name
                    << "' declares no validate_documents parameter "
                       "(sdk::DocumentPolicy::parameters()), so it keeps documents as bytes; a "
                       "store that declares it runs this case with validate_documents=true");
  }
  Store& store = *validating;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  const std::int64_t base = last_sequence(store);
  const std::vector<std::string> malformed = {
      "feed v1", "", "format: rhr-skill\nformat_version: 1\n",
      std::string(skill_document("x")).replace(0, 6, "formal")};
  for (std::size_t i = 0; i < malformed.size(); ++i) {
    const std::string m =
        refusal([&] { store.upload_skill(spoon.id, "feed", malformed[i], provenance("t")); });
    EXPECT_TRUE(has(m, spoon.id) || has(m, "feed")) << "document " << i << ": " << m;
  }
  EXPECT_TRUE(store.skill_versions(spoon.id, "feed").empty()) << "a refused upload kept a version";
  EXPECT_TRUE(events_of(store, base, prefix_).empty()) << "a refused upload left an event";
  EXPECT_EQ(store.upload_skill(spoon.id, "feed", skill_document("good"), provenance("t")), 1)
      << "a refused upload uses up no version";
  if (has_interface(GetParam(), 1, 1)) {
    SkillRecord r{spoon.id, "feed", 5, "feed v5", provenance("t"), 1600000000.0};
    refusal([&] { store.restore_skill(r); });
    EXPECT_FALSE(store.download_skill(spoon.id, "feed", 5).has_value());
  }
  if (has_interface(GetParam(), 1, 2)) {
    sdk::StoreContents c;
    c.objects = {{id("cup"), "cup", {}}};
    c.versions = {{id("cup"), "stir", 1, skill_document("cup"), provenance("t"), 1.0},
                  {id("cup"), "stir", 2, "not a skill", provenance("t"), 2.0}};
    refusal([&] { store.import_contents(c); });
    EXPECT_FALSE(store.get_object(id("cup")).has_value())
        << "an import with a malformed document wrote its objects";
    EXPECT_TRUE(store.skill_versions(id("cup"), "stir").empty());
  }
  EXPECT_EQ(events_of(store, base, prefix_).size(), 1u) << "only the good upload is an event";
}

TEST_P(StoreContract, ListSkillsGivesTheLatestOfEachTask) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon"), bare = object("bare");
  store.put_object(spoon);
  store.put_object(bare);
  store.upload_skill(spoon.id, "feed", skill_document("feed v1"), provenance("t"));
  store.upload_skill(spoon.id, "stir", skill_document("stir v1"), provenance("t"));
  store.upload_skill(spoon.id, "feed", skill_document("feed v2"), provenance("t"));
  const auto skills = store.list_skills(spoon.id);
  ASSERT_EQ(skills.size(), 2u);
  EXPECT_EQ(skills[0].task, "feed");
  EXPECT_EQ(skills[0].version, 2);
  EXPECT_EQ(skills[0].document, skill_document("feed v2"));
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
  store.upload_skill(spoon.id, "feed", skill_document("1"), provenance("t"));
  store.upload_skill(spoon.id, "stir", skill_document("1"), provenance("t"));
  store.upload_skill(spoon.id, "feed", skill_document("2"), provenance("t"));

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
  store.upload_skill(spoon.id, "feed", skill_document("before subscribing"), provenance("t"));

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

  store.upload_skill(spoon.id, "feed", skill_document("v2"), provenance("t"));
  store.upload_skill(spoon.id, "stir", skill_document("v1"), provenance("t"));
  const std::size_t delivered = poll_until(
      store, [&] { return first->size() >= 2 && second->size() >= 2; }, 5000ms);
  EXPECT_GE(delivered, 2u) << "poll_notifications counts what it delivered";
  poll_a_little_longer(store);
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
  store.upload_skill(spoon.id, "feed", skill_document("v1"), provenance("t"));
  poll_until(
      store, [&] { return kept->size() >= 1 && dropped->size() >= 1; }, 5000ms);
  ASSERT_EQ(dropped->size(), 1u);

  store.unsubscribe(d);
  store.upload_skill(spoon.id, "feed", skill_document("v2"), provenance("t"));
  poll_until(
      store, [&] { return kept->size() >= 2; }, 5000ms);
  poll_a_little_longer(store);
  EXPECT_EQ(kept->size(), 2u);
  EXPECT_EQ(dropped->size(), 1u) << "an unsubscribed callback was called";
  store.unsubscribe(k);
}

TEST_P(StoreContract, AcknowledgementsRoundTrip) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  store.upload_skill(spoon.id, "feed", skill_document("v1"), provenance("t"));
  store.upload_skill(spoon.id, "feed", skill_document("v2"), provenance("t"));
  store.upload_skill(spoon.id, "stir", skill_document("v1"), provenance("t"));
  const std::vector<Acknowledgement> feed = {
      {"robot_a", spoon.id, "feed", 1, 1700000000.25},
      {"robot_b; " + kHostile, spoon.id, "feed", 2, 1700000100.5},
  };
  const Acknowledgement stir{"robot_a", spoon.id, "stir", 1, 1700000200.0};
  for (const auto& ack : feed) store.acknowledge(ack);
  store.acknowledge(stir);

  const auto got = store.acknowledgements(spoon.id, "feed");
  ASSERT_EQ(got.size(), feed.size());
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

// store.hpp: one robot's receipt of one version is kept once, with the latest time.
TEST_P(StoreContract, AcknowledgingAgainKeepsOneReceiptWithTheLaterTime) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  store.upload_skill(spoon.id, "feed", skill_document("v1"), provenance("t"));
  store.acknowledge({"robot_a", spoon.id, "feed", 1, 1700000000.0});
  store.acknowledge({"robot_a", spoon.id, "feed", 1, 1700000050.5});
  store.acknowledge({"robot_b", spoon.id, "feed", 1, 1700000060.0});
  const auto got = store.acknowledgements(spoon.id, "feed");
  ASSERT_EQ(got.size(), 2u) << "a repeated receipt is kept once";
  EXPECT_EQ(got[0].robot, "robot_a");
  EXPECT_NEAR(got[0].time_s, 1700000050.5, 1e-3) << "the repeated receipt's time replaces it";
  EXPECT_EQ(got[1].robot, "robot_b");
}

// store.hpp: a receipt of a version the store does not have is refused.
TEST_P(StoreContract, AcknowledgingAVersionTheStoreDoesNotHaveIsRefused) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  store.upload_skill(spoon.id, "feed", skill_document("v1"), provenance("t"));
  const std::string m = refusal([&] { store.acknowledge({"robot_a", spoon.id, "feed", 2, 1.0}); });
  EXPECT_TRUE(has(m, "2")) << m;
  refusal([&] { store.acknowledge({"robot_a", spoon.id, "stir", 1, 1.0}); });
  refusal([&] { store.acknowledge({"robot_a", id("ghost"), "feed", 1, 1.0}); });
  EXPECT_TRUE(store.acknowledgements(spoon.id, "feed").empty());
  EXPECT_TRUE(store.acknowledgements(spoon.id, "stir").empty());
  EXPECT_TRUE(store.acknowledgements(id("ghost"), "feed").empty());
}

TEST_P(StoreContract, InjectionLookingIdsAndTasksAreKeptVerbatim) {
  Store& store = *subject_;
  ObjectRecord o = object("x'); DROP TABLE objects; --");
  o.name = kHostile;
  store.put_object(o);
  const std::string task = "feed\"; DELETE FROM skills; --";
  EXPECT_EQ(store.upload_skill(o.id, task, skill_document("v1"), provenance("t")), 1);
  const auto got = store.download_skill(o.id, task, std::nullopt);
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
  store.upload_skill(spoon.id, "feed", skill_document("v1"), provenance("t"));
  // The subscriber saw everything up to here, then went offline.
  const std::int64_t seen = last_sequence(store);
  for (int v = 2; v <= 4; ++v) {
    store.upload_skill(spoon.id, "feed", skill_document("v" + std::to_string(v)), provenance("t"));
  }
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
  store.upload_skill(spoon.id, "feed", skill_document("v5"), provenance("t"));
  poll_until(
      store, [&] { return !heard->empty(); }, 5000ms);
  EXPECT_EQ(*heard, (std::vector<std::int64_t>{5}));
  store.unsubscribe(sub);
}

// Stores whose instances share their data (a file, a server) must notify across them;
// instances that do not share (memory) skip, saying so.
TEST_P(StoreContract, InstancesOnOneStoreHearEachOther) {
  Store& writer = *subject_;
  std::shared_ptr<Store> reader = fresh();
  ASSERT_NE(reader, nullptr);
  const ObjectRecord spoon = object("spoon");
  writer.put_object(spoon);
  if (!reader->get_object(spoon.id)) RHR_NOT_RUN(unshared());
  auto heard = std::make_shared<std::vector<StoreEvent>>();
  const std::string watched = spoon.id;
  const int sub = reader->subscribe([heard, watched](const StoreEvent& e) {
    if (e.object_id == watched) heard->push_back(e);
  });
  writer.upload_skill(spoon.id, "feed", skill_document("v1"), provenance("t"));
  writer.upload_skill(spoon.id, "feed", skill_document("v2"), provenance("t"));
  poll_until(
      *reader, [&] { return heard->size() >= 2; }, 5000ms);
  ASSERT_EQ(heard->size(), 2u);
  EXPECT_EQ((*heard)[0].version, 1);
  EXPECT_EQ((*heard)[1].version, 2);
  EXPECT_EQ(reader->download_skill(spoon.id, "feed", std::nullopt)->document, skill_document("v2"));
  reader->unsubscribe(sub);
}

TEST_P(StoreContract, ConcurrentUploadsThroughTwoInstancesGetDistinctVersions) {
  std::shared_ptr<Store> other = fresh();
  ASSERT_NE(other, nullptr);
  const ObjectRecord spoon = object("spoon");
  subject_->put_object(spoon);
  if (!other->get_object(spoon.id)) RHR_NOT_RUN(unshared());
  const std::string doc_a = skill_document("a"), doc_b = skill_document("b");
  std::vector<std::int64_t> a, b;
  std::thread t([&] {
    for (int i = 0; i < 20; ++i)
      a.push_back(other->upload_skill(spoon.id, "feed", doc_a, provenance("a")));
  });
  for (int i = 0; i < 20; ++i) {
    b.push_back(subject_->upload_skill(spoon.id, "feed", doc_b, provenance("b")));
  }
  t.join();
  std::set<std::int64_t> all(a.begin(), a.end());
  all.insert(b.begin(), b.end());
  EXPECT_EQ(all.size(), 40u) << "no version given twice";
  EXPECT_EQ(*all.begin(), 1);
  EXPECT_EQ(*all.rbegin(), 40);
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  EXPECT_TRUE(std::is_sorted(b.begin(), b.end())) << "versions are monotonic for each writer";
}

// store.hpp: one instance may be called from several threads at once.
TEST_P(StoreContract, OneInstanceServesSeveralThreadsAtOnce) {
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  const std::int64_t base = last_sequence(store);
  constexpr int kThreads = 4, kEach = 15;
  const std::string doc = skill_document("threads");
  std::vector<std::vector<std::int64_t>> versions(kThreads);
  std::atomic<int> read_failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kEach; ++i) {
        versions[static_cast<std::size_t>(t)].push_back(
            store.upload_skill(spoon.id, "feed", doc, provenance("t")));
        store.put_object(object("o" + std::to_string(t) + "_" + std::to_string(i)));
        const auto latest = store.download_skill(spoon.id, "feed", std::nullopt);
        if (!latest || latest->document != doc) ++read_failures;
        store.events_since(base);
      }
    });
  }
  for (auto& t : threads) t.join();
  std::set<std::int64_t> all;
  for (const auto& v : versions) {
    all.insert(v.begin(), v.end());
    EXPECT_TRUE(std::is_sorted(v.begin(), v.end())) << "versions are monotonic for each thread";
  }
  EXPECT_EQ(all.size(), static_cast<std::size_t>(kThreads * kEach)) << "no version given twice";
  EXPECT_EQ(*all.begin(), 1);
  EXPECT_EQ(*all.rbegin(), kThreads * kEach);
  EXPECT_EQ(read_failures.load(), 0) << "a read during the uploads lost the latest version";
  EXPECT_EQ(store.skill_versions(spoon.id, "feed").size(),
            static_cast<std::size_t>(kThreads * kEach));
  EXPECT_EQ(events_of(store, base, spoon.id).size(), static_cast<std::size_t>(kThreads * kEach));
  EXPECT_EQ(store.find_objects({{"contract_run", prefix_}}).size(),
            static_cast<std::size_t>(1 + kThreads * kEach));
}

// --- 1.1: remove_object(), skill_versions() and restore_skill() ----------------------------

TEST_P(StoreContract, RemovingAnObjectRemovesItsSkillsAndReceipts) {
  RHR_REQUIRE_STORE(1, 1, "remove_object");
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon"), cup = object("cup");
  store.put_object(spoon);
  store.put_object(cup);
  for (int v = 1; v <= 3; ++v) {
    store.upload_skill(spoon.id, "feed", skill_document("feed " + std::to_string(v)),
                       provenance("t"));
  }
  store.upload_skill(spoon.id, "stir", skill_document("stir"), provenance("t"));
  store.upload_skill(cup.id, "feed", skill_document("cup feed"), provenance("t"));
  store.acknowledge({"robot_a", spoon.id, "feed", 3, 1.0});
  store.acknowledge({"robot_a", cup.id, "feed", 1, 2.0});

  EXPECT_TRUE(store.remove_object(spoon.id));
  EXPECT_FALSE(store.get_object(spoon.id).has_value());
  EXPECT_EQ(ids_of(store.find_objects({{"contract_run", prefix_}})),
            (std::set<std::string>{cup.id}))
      << "a removed object is found no more";
  EXPECT_TRUE(store.list_skills(spoon.id).empty()) << "its skills go with it";
  EXPECT_TRUE(store.skill_versions(spoon.id, "feed").empty());
  for (std::int64_t v = 1; v <= 3; ++v) {
    EXPECT_FALSE(store.download_skill(spoon.id, "feed", v).has_value()) << "version " << v;
  }
  EXPECT_FALSE(store.download_skill(spoon.id, "stir", std::nullopt).has_value());
  EXPECT_TRUE(store.acknowledgements(spoon.id, "feed").empty()) << "its receipts go with it";

  // The other object keeps everything.
  EXPECT_TRUE(store.get_object(cup.id).has_value());
  EXPECT_EQ(store.skill_versions(cup.id, "feed"), (std::vector<std::int64_t>{1}));
  EXPECT_EQ(store.acknowledgements(cup.id, "feed").size(), 1u);

  EXPECT_FALSE(store.remove_object(spoon.id)) << "nothing left to remove";
  EXPECT_FALSE(store.remove_object(id("ghost"))) << "no such object";
}

TEST_P(StoreContract, VersionsAreNotReusedAfterARemoval) {
  RHR_REQUIRE_STORE(1, 1, "remove_object");
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  for (int v = 1; v <= 3; ++v) {
    store.upload_skill(spoon.id, "feed", skill_document("old " + std::to_string(v)),
                       provenance("t"));
  }
  ASSERT_TRUE(store.remove_object(spoon.id));
  store.put_object(spoon);
  EXPECT_TRUE(store.list_skills(spoon.id).empty()) << "the object came back without its skills";
  EXPECT_EQ(store.upload_skill(spoon.id, "feed", skill_document("new"), provenance("t")), 4)
      << "the skill continues from the last version it had";
  EXPECT_EQ(store.skill_versions(spoon.id, "feed"), (std::vector<std::int64_t>{4}));
  EXPECT_EQ(store.upload_skill(spoon.id, "stir", skill_document("stir"), provenance("t")), 1)
      << "a task it never had starts at 1";
}

TEST_P(StoreContract, SkillVersionsListsEveryVersionOldestFirst) {
  RHR_REQUIRE_STORE(1, 1, "skill_versions");
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  EXPECT_TRUE(store.skill_versions(spoon.id, "feed").empty());
  for (int v = 1; v <= 3; ++v) {
    store.upload_skill(spoon.id, "feed", skill_document(std::to_string(v)), provenance("t"));
  }
  store.upload_skill(spoon.id, "stir", skill_document("stir"), provenance("t"));
  EXPECT_EQ(store.skill_versions(spoon.id, "feed"), (std::vector<std::int64_t>{1, 2, 3}));
  EXPECT_EQ(store.skill_versions(spoon.id, "stir"), (std::vector<std::int64_t>{1}));
  EXPECT_TRUE(store.skill_versions(spoon.id, "pour").empty());
  EXPECT_TRUE(store.skill_versions(id("ghost"), "feed").empty());
}

TEST_P(StoreContract, ARestoredVersionIsKeptExactlyAsGiven) {
  RHR_REQUIRE_STORE(1, 1, "restore_skill");
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  store.upload_skill(spoon.id, "feed", skill_document("uploaded"), provenance("t"));
  auto heard = std::make_shared<std::vector<StoreEvent>>();
  const std::string watched = spoon.id;
  const int sub = store.subscribe([heard, watched](const StoreEvent& e) {
    if (e.object_id == watched) heard->push_back(e);
  });
  const std::int64_t base = last_sequence(store);

  const SkillRecord restored{
      spoon.id, "feed", 7, skill_document("restored", kHostile), provenance("old"), 1500000000.375};
  store.restore_skill(restored);
  const auto got = store.download_skill(spoon.id, "feed", 7);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->version, 7);
  EXPECT_EQ(got->document, restored.document);
  EXPECT_EQ(got->created_s, restored.created_s) << "created_s is kept as given, not the clock's";
  expect_same_provenance(got->provenance, restored.provenance);
  EXPECT_EQ(store.download_skill(spoon.id, "feed", std::nullopt)->version, 7)
      << "the restored version is the latest";
  EXPECT_EQ(store.skill_versions(spoon.id, "feed"), (std::vector<std::int64_t>{1, 7}));

  const auto events = events_of(store, base, spoon.id);
  ASSERT_EQ(events.size(), 1u) << "a restore is an event";
  EXPECT_EQ(events[0].version, 7);
  poll_until(
      store, [&] { return !heard->empty(); }, 5000ms);
  poll_a_little_longer(store);
  ASSERT_EQ(heard->size(), 1u) << "subscribers hear of a restore once";
  EXPECT_EQ((*heard)[0].version, 7);
  store.unsubscribe(sub);

  EXPECT_EQ(store.upload_skill(spoon.id, "feed", skill_document("next"), provenance("t")), 8)
      << "uploads continue after the restored version";
}

TEST_P(StoreContract, ARestoreNotAboveTheLatestOrOfAnUnknownObjectIsRefused) {
  RHR_REQUIRE_STORE(1, 1, "restore_skill");
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  store.upload_skill(spoon.id, "feed", skill_document("v1"), provenance("t"));
  store.upload_skill(spoon.id, "feed", skill_document("v2"), provenance("t"));
  const std::int64_t base = last_sequence(store);

  SkillRecord r{spoon.id, "feed", 2, skill_document("equal"), provenance("x"), 1.0};
  refusal([&] { store.restore_skill(r); });
  EXPECT_EQ(store.download_skill(spoon.id, "feed", 2)->document, skill_document("v2"))
      << "an equal version replaced the stored one";
  r.version = 1;
  refusal([&] { store.restore_skill(r); });
  EXPECT_EQ(store.download_skill(spoon.id, "feed", 1)->document, skill_document("v1"));
  EXPECT_EQ(store.skill_versions(spoon.id, "feed"), (std::vector<std::int64_t>{1, 2}));

  SkillRecord ghost{id("ghost"), "feed", 1, skill_document("ghost"), provenance("x"), 1.0};
  const std::string m = refusal([&] { store.restore_skill(ghost); });
  EXPECT_TRUE(has(m, id("ghost"))) << m;
  EXPECT_FALSE(store.download_skill(id("ghost"), "feed", std::nullopt).has_value());
  EXPECT_TRUE(events_of(store, base, prefix_).empty()) << "a refused restore left an event";
  EXPECT_EQ(store.upload_skill(spoon.id, "feed", skill_document("v3"), provenance("t")), 3);
}

// --- 1.2: import_contents() and find_damage() -------------------------------------------

SkillRecord version_of(const std::string& object_id, const std::string& task, std::int64_t v,
                       double created_s) {
  return SkillRecord{
      object_id, task, v, skill_document(task + " v" + std::to_string(v)), provenance("importer"),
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
  RHR_REQUIRE_STORE(1, 2, "import_contents");
  Store& store = *subject_;
  const std::int64_t base = last_sequence(store);
  auto heard = std::make_shared<std::vector<StoreEvent>>();
  const std::string watched = prefix_;
  const int sub = store.subscribe([heard, watched](const StoreEvent& e) {
    if (e.object_id.rfind(watched, 0) == 0) heard->push_back(e);
  });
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
  EXPECT_EQ(events_of(store, base, prefix_).size(), 3u) << "each imported version is an event";
  poll_until(
      store, [&] { return heard->size() >= 3; }, 5000ms);
  poll_a_little_longer(store);
  EXPECT_EQ(heard->size(), 3u) << "subscribers hear of each imported version once";
  store.unsubscribe(sub);
  EXPECT_EQ(store.upload_skill(id("spoon"), "feed", skill_document("feed v6"), provenance("t")), 6)
      << "uploads continue after the imported versions";
}

TEST_P(StoreContract, ARefusedImportWritesNothingAndTheFixedOneThenGoesIn) {
  RHR_REQUIRE_STORE(1, 2, "import_contents");
  Store& store = *subject_;
  const ObjectRecord kept = object("kept");
  store.put_object(kept);
  for (int i = 0; i < 3; ++i) {
    store.upload_skill(kept.id, "feed", skill_document("kept"), provenance("t"));
  }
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
  EXPECT_TRUE(events_of(store, base, id("spoon")).empty()) << "a refused import left an event";

  store.import_contents(fresh);
  EXPECT_TRUE(store.get_object(id("spoon")).has_value());
  EXPECT_EQ(store.skill_versions(id("spoon"), "feed"), (std::vector<std::int64_t>{2, 5}));
  EXPECT_TRUE(store.get_behaviour(id("lunch")).has_value());
}

TEST_P(StoreContract, AnImportDoesNotReuseTheVersionsOfARemovedObject) {
  RHR_REQUIRE_STORE(1, 2, "import_contents");
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  for (int i = 1; i <= 3; ++i) {
    store.upload_skill(spoon.id, "feed", skill_document("old " + std::to_string(i)),
                       provenance("t"));
  }
  ASSERT_TRUE(store.remove_object(spoon.id));
  sdk::StoreContents c;
  c.objects = {spoon};
  c.versions = {version_of(spoon.id, "feed", 2, 1.0)};
  const std::string m = refusal([&] { store.import_contents(c); });
  EXPECT_TRUE(has(m, spoon.id)) << m;
  EXPECT_FALSE(store.get_object(spoon.id).has_value()) << "the refused import wrote its object";
  c.versions = {version_of(spoon.id, "feed", 4, 1.0)};
  store.import_contents(c);
  EXPECT_EQ(store.skill_versions(spoon.id, "feed"), (std::vector<std::int64_t>{4}));
}

TEST_P(StoreContract, AnImportThatRepeatsARecordOrHasANulByteIsRefusedNamingIt) {
  RHR_REQUIRE_STORE(1, 2, "import_contents");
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
  RHR_REQUIRE_STORE(1, 2, "shared name checks (store_support.hpp)");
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
  EXPECT_TRUE(has(refusal([&] {
                    store.upload_skill(o.id, "feed" + nul, skill_document("doc"), provenance("t"));
                  }),
                  "NUL"));
  EXPECT_TRUE(store.list_skills(o.id).empty());
  Behaviour b{id("behaviour") + nul, "goal", {}};
  EXPECT_TRUE(has(refusal([&] { store.put_behaviour(b); }), "NUL"));
  EXPECT_FALSE(store.get_behaviour(b.name).has_value());
  EXPECT_FALSE(store.get_behaviour(id("behaviour") + "a").has_value());
}

TEST_P(StoreContract, AHealthyStoreShowsNoDamage) {
  RHR_REQUIRE_STORE(1, 2, "find_damage");
  Store& store = *subject_;
  store.import_contents(sample(id("spoon"), id("cup"), id("lunch")));
  store.acknowledge({"robot_b", id("cup"), "stir", 1, 2.0});
  store.acknowledge({"robot_b", id("spoon"), "feed", 2, 2.5});  // not the latest version
  // A removal through the interface is no damage: nothing of the object is left behind.
  const ObjectRecord gone = object("gone");
  store.put_object(gone);
  store.upload_skill(gone.id, "feed", skill_document("gone"), provenance("t"));
  store.acknowledge({"robot_b", gone.id, "feed", 1, 3.0});
  ASSERT_TRUE(store.remove_object(gone.id));
  const sdk::StoreDamage damage = store.find_damage();
  // A shared store may hold others' damage; none of it is this test's.
  for (const auto& s : damage.orphaned_skills) {
    EXPECT_NE(s.object_id.rfind(prefix_, 0), 0u) << s.object_id << "/" << s.task;
  }
  for (const auto& a : damage.orphaned_acknowledgements) {
    EXPECT_NE(a.object_id.rfind(prefix_, 0), 0u) << a.object_id << "/" << a.task;
  }
  EXPECT_TRUE(damage.faults.empty()) << damage.faults.front();
}

// ---- 1.3: skill requests ---------------------------------------------------------------

sdk::SkillRequest request_for(const std::string& object_id, const std::string& task,
                              const std::string& robot, const std::string& reason = "",
                              std::int64_t rejected = 0) {
  sdk::SkillRequest r;
  r.object_id = object_id;
  r.task = task;
  r.robot = robot;
  r.reason = reason;
  r.rejected_version = rejected;
  return r;
}

// The requests of objects whose id starts with `prefix`, by id.
std::vector<sdk::SkillRequest> requests_of(const Store& store, const std::string& prefix,
                                           bool open_only) {
  std::vector<sdk::SkillRequest> out;
  for (const auto& r : store.skill_requests(open_only)) {
    if (r.object_id.rfind(prefix, 0) == 0) out.push_back(r);
  }
  return out;
}

TEST_P(StoreContract, ARequestStaysOpenUntilATeacherServesIt) {
  RHR_REQUIRE_STORE(1, 3, "skill requests");
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  const std::int64_t base = last_sequence(store);
  const double before = wall_s();
  const std::int64_t first = store.request_skill(request_for(spoon.id, "feed", "robot_a"));
  EXPECT_GT(first, 0);
  EXPECT_EQ(store.request_skill(request_for(spoon.id, "feed", "robot_b")), first)
      << "an open request of the same skill is the one a second robot waits for";
  const std::int64_t refine =
      store.request_skill(request_for(spoon.id, "feed", "robot_b", kHostile, 1));
  EXPECT_GT(refine, first) << "a rejection of version 1 is a request of its own, filed later";
  EXPECT_TRUE(events_of(store, base, prefix_).empty()) << "filing a request is no event";

  auto open = requests_of(store, prefix_, true);
  ASSERT_EQ(open.size(), 2u);
  EXPECT_EQ(open[0].id, first);
  EXPECT_EQ(open[0].robot, "robot_a");
  EXPECT_EQ(open[0].task, "feed");
  EXPECT_EQ(open[0].reason, "");
  EXPECT_EQ(open[0].rejected_version, 0);
  EXPECT_TRUE(open[0].open);
  EXPECT_EQ(open[0].served_version, 0);
  EXPECT_GE(open[0].created_s, before - 1);
  EXPECT_LE(open[0].created_s, wall_s() + 1);
  EXPECT_EQ(open[1].id, refine);
  EXPECT_EQ(open[1].reason, kHostile) << "the reason is kept verbatim";
  EXPECT_EQ(open[1].rejected_version, 1);

  const Provenance by = provenance("teacher; " + kHostile);
  EXPECT_EQ(store.serve_request(first, skill_document("served"), by), 1);
  const auto got = store.download_skill(spoon.id, "feed", std::nullopt);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->version, 1);
  EXPECT_EQ(got->document, skill_document("served"));
  expect_same_provenance(got->provenance, by);
  const auto events = events_of(store, base, prefix_);
  ASSERT_EQ(events.size(), 1u) << "serving uploads a version, with its event";
  EXPECT_EQ(events[0].version, 1);

  open = requests_of(store, prefix_, true);
  ASSERT_EQ(open.size(), 1u);
  EXPECT_EQ(open[0].id, refine);
  const auto all = requests_of(store, prefix_, false);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].id, first);
  EXPECT_FALSE(all[0].open);
  EXPECT_EQ(all[0].served_version, 1);
  EXPECT_EQ(all[0].served_by, by.taught_by);

  // A served request is served once; a new one of the same skill may be filed again.
  EXPECT_TRUE(
      has(refusal([&] { store.serve_request(first, skill_document("again"), by); }), "closed"));
  const std::int64_t ghost = std::max(refine, all.back().id) + 1000000;
  EXPECT_TRUE(has(refusal([&] { store.serve_request(ghost, skill_document("ghost"), by); }),
                  "no such request"));
  EXPECT_EQ(store.skill_versions(spoon.id, "feed"), (std::vector<std::int64_t>{1}));
  EXPECT_EQ(store.serve_request(refine, skill_document("v2"), by), 2);
  EXPECT_TRUE(requests_of(store, prefix_, true).empty());
  const std::int64_t again = store.request_skill(request_for(spoon.id, "feed", "robot_a"));
  EXPECT_GT(again, refine) << "a closed request is not reopened";
}

TEST_P(StoreContract, ARefusedServeWritesNothingAndLeavesTheRequestOpen) {
  RHR_REQUIRE_STORE(1, 3, "skill requests");
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  const std::int64_t base = last_sequence(store);
  const std::int64_t id = store.request_skill(request_for(spoon.id, "feed", "robot_a"));
  Provenance bad = provenance("teacher");
  bad.taught_by = std::string("teach\0er", 8);
  EXPECT_TRUE(has(refusal([&] { store.serve_request(id, skill_document("doc"), bad); }), "NUL"));
  auto open = requests_of(store, prefix_, true);
  ASSERT_EQ(open.size(), 1u);
  EXPECT_EQ(open[0].id, id);
  EXPECT_TRUE(store.skill_versions(spoon.id, "feed").empty());
  EXPECT_TRUE(events_of(store, base, prefix_).empty());
  EXPECT_EQ(store.serve_request(id, skill_document("doc"), provenance("teacher")), 1)
      << "no version was used up by the refusal";

  // A store that validates documents refuses a malformed one the same way.
  auto validating = with_validation(true);
  if (!validating) return;
  const ObjectRecord cup = object("cup");
  validating->put_object(cup);
  const std::int64_t cup_base = last_sequence(*validating);
  const std::int64_t cup_id = validating->request_skill(request_for(cup.id, "pour", "robot_a"));
  refusal([&] { validating->serve_request(cup_id, "format: rhr-skill\n", provenance("t")); });
  open = requests_of(*validating, prefix_ + "_cup", true);
  ASSERT_EQ(open.size(), 1u);
  EXPECT_TRUE(validating->skill_versions(cup.id, "pour").empty());
  EXPECT_TRUE(events_of(*validating, cup_base, prefix_ + "_cup").empty());
}

TEST_P(StoreContract, ARequestForAnUnknownObjectOrWithBadNamesIsRefused) {
  RHR_REQUIRE_STORE(1, 3, "skill requests");
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon");
  store.put_object(spoon);
  EXPECT_TRUE(has(refusal([&] { store.request_skill(request_for(id("ghost"), "feed", "r")); }),
                  "unknown object"));
  refusal([&] { store.request_skill(request_for(spoon.id, "feed", "")); });
  refusal([&] { store.request_skill(request_for(spoon.id, "", "robot_a")); });
  EXPECT_TRUE(has(
      refusal([&] { store.request_skill(request_for(spoon.id, std::string("fe\0ed", 5), "r")); }),
      "NUL"));
  refusal([&] { store.request_skill(request_for(spoon.id, "feed", "r", "why", -1)); });
  EXPECT_TRUE(requests_of(store, prefix_, false).empty()) << "nothing of a refusal is kept";
}

TEST_P(StoreContract, RemovingAnObjectRemovesItsRequests) {
  RHR_REQUIRE_STORE(1, 3, "skill requests");
  Store& store = *subject_;
  const ObjectRecord spoon = object("spoon"), cup = object("cup");
  store.put_object(spoon);
  store.put_object(cup);
  store.request_skill(request_for(spoon.id, "feed", "robot_a"));
  const std::int64_t kept = store.request_skill(request_for(cup.id, "pour", "robot_a"));
  ASSERT_TRUE(store.remove_object(spoon.id));
  const auto left = requests_of(store, prefix_, false);
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left[0].id, kept);
}

TEST_P(StoreContract, ATeacherOnAnotherInstanceSeesAndServesARobotsRequest) {
  RHR_REQUIRE_STORE(1, 3, "skill requests");
  Store& robot = *subject_;
  std::shared_ptr<Store> teacher = fresh();
  ASSERT_NE(teacher, nullptr);
  const ObjectRecord spoon = object("spoon");
  robot.put_object(spoon);
  if (!teacher->get_object(spoon.id)) RHR_NOT_RUN(unshared());
  auto heard = std::make_shared<std::vector<StoreEvent>>();
  const std::string watched = spoon.id;
  const int sub = robot.subscribe([heard, watched](const StoreEvent& e) {
    if (e.object_id == watched) heard->push_back(e);
  });
  const std::int64_t id = robot.request_skill(request_for(spoon.id, "feed", "robot_a"));
  const auto seen = requests_of(*teacher, prefix_, true);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].id, id);
  EXPECT_EQ(teacher->serve_request(id, skill_document("taught"), provenance("teacher")), 1);
  poll_until(
      robot, [&] { return !heard->empty(); }, 5000ms);
  ASSERT_EQ(heard->size(), 1u) << "the robot hears of the version that served its request";
  EXPECT_EQ((*heard)[0].version, 1);
  EXPECT_TRUE(requests_of(robot, prefix_, true).empty());
  robot.unsubscribe(sub);
}
}  // namespace

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(StoreContract);
INSTANTIATE_TEST_SUITE_P(Contract, StoreContract, ::testing::ValuesIn(subjects(sdk::Kind::Store)),
                         detail::subject_test_name);

}  // namespace rhr::testing
