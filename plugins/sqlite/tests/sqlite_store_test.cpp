// The sqlite store beyond its contract: real files, real child processes. Its source is
// linked in statically (RHR_STATIC_COMPONENTS).
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <sqlite3.h>
#include <sys/stat.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr_test/store_processes.hpp"
#include "rhr_test/temp_dir.hpp"
#include "sqlite_schema.hpp"

namespace {

using rhr::sdk::Provenance;
using rhr::sdk::Store;
using rhr::sdk::StoreError;
using namespace std::chrono_literals;

const std::string kInjection = "x'); DROP TABLE objects; --";

std::shared_ptr<Store> open_store(const std::filesystem::path& base, rhr::sdk::Params p = {}) {
  static rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  auto handle =
      std::make_shared<rhr::core::ComponentHandle>(loader.create("sqlite", rhr::sdk::Kind::Store));
  p.apply_defaults(handle->info().parameters);
  rhr::sdk::ComponentContext ctx;
  ctx.role = "test";
  ctx.name = "store";
  ctx.logger = spdlog::default_logger();
  ctx.base_dir = base;
  (*handle)->configure(ctx, p);
  return std::shared_ptr<Store>(handle, handle->as<Store>());
}

rhr::sdk::Params at(const std::filesystem::path& file) {
  rhr::sdk::Params p;
  p.set("path", file.string());
  return p;
}

// Runs SQL on the file directly, as another program would.
std::string raw(const std::filesystem::path& file, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
  std::string out;
  char* err = nullptr;
  sqlite3_exec(
      db, sql.c_str(),
      [](void* o, int n, char** values, char**) {
        auto* s = static_cast<std::string*>(o);
        for (int i = 0; i < n; ++i) *s += std::string(values[i] ? values[i] : "NULL") + "|";
        return 0;
      },
      &out, &err);
  if (err) {
    ADD_FAILURE() << sql << ": " << err;
    sqlite3_free(err);
  }
  sqlite3_close(db);
  return out;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const StoreError& e) {
    return e.what();
  }
  return "(no StoreError)";
}

bool has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

class SqliteStore : public ::testing::Test {
 protected:
  void SetUp() override {
    spdlog::set_level(spdlog::level::warn);
    file_ = dir_.path() / "store.sqlite";
  }
  std::shared_ptr<Store> store(rhr::sdk::Params p = {}) {
    if (!p.has("path")) p.set("path", file_.string());
    return open_store(dir_.path(), p);
  }
  rhr_test::TempDir dir_{"rhr_sqlite"};
  std::filesystem::path file_;
};

TEST_F(SqliteStore, ARealSkillRoundTripsWithItsProvenance) {
  auto s = store();
  s->put_object({"spoon", "spoon", {{"colour", "silver"}, {"rfid", "04:A2"}}});
  const std::string doc = rhr_test::skill_document(6, 7, 3);
  Provenance p = rhr_test::provenance_of("operator", 5);
  p.figures["certified"] = "true";
  EXPECT_EQ(s->upload_skill("spoon", "feed", doc, p), 1);
  const auto got = s->download_skill("spoon", "feed", std::nullopt);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->document, doc);
  EXPECT_EQ(got->provenance.figures, p.figures);
  const auto model = rhr::sdk::from_document(got->document);
  EXPECT_EQ(model.components(), 6u);
  EXPECT_EQ(model.dimension(), 7u);
  // Another instance on the same file sees it.
  EXPECT_EQ(store()->download_skill("spoon", "feed", std::nullopt)->document, doc);
}

TEST_F(SqliteStore, RelativePathsResolveAgainstTheGraphDirectory) {
  rhr::sdk::Params p;
  p.set("path", std::string("nested.sqlite"));
  auto s = open_store(dir_.path(), p);
  s->put_object({"cup", "cup", {}});
  EXPECT_TRUE(std::filesystem::exists(dir_.path() / "nested.sqlite"));
  EXPECT_TRUE(std::filesystem::exists(dir_.path() / "nested.sqlite-wal")) << "WAL mode";
}

TEST_F(SqliteStore, AMalformedDocumentIsRefusedSayingWhyAndWritesNothing) {
  auto s = store();
  s->put_object({"spoon", "spoon", {}});
  std::string doc = rhr_test::skill_document(2, 2, 1);
  doc.replace(doc.find("priors:"), 7, "prior:");
  const std::string m = message_of([&] { s->upload_skill("spoon", "feed", doc, {}); });
  EXPECT_TRUE(has(m, "malformed skill document")) << m;
  EXPECT_TRUE(has(m, "spoon/feed")) << m;
  EXPECT_TRUE(has(m, file_.string())) << m;
  EXPECT_TRUE(
      has(message_of([&] { s->upload_skill("spoon", "feed", "not: [yaml", {}); }), "spoon/feed"));
  EXPECT_FALSE(s->download_skill("spoon", "feed", std::nullopt));
  EXPECT_TRUE(s->events_since(0).empty());
  EXPECT_EQ(raw(file_, "SELECT count(*) FROM skill_heads"), "0|") << "no version was taken";
}

TEST_F(SqliteStore, AnOversizedDocumentIsRefusedBeforeAnythingIsWritten) {
  rhr::sdk::Params p;
  p.set("max_document_bytes", std::int64_t{2000});
  auto s = store(p);
  s->put_object({"spoon", "spoon", {}});
  const std::string doc = rhr_test::skill_document(6, 7, 1);
  ASSERT_GT(doc.size(), 2000u);
  const std::string m = message_of([&] { s->upload_skill("spoon", "feed", doc, {}); });
  EXPECT_TRUE(has(m, "max_document_bytes (2000)")) << m;
  EXPECT_TRUE(has(m, std::to_string(doc.size()) + " bytes")) << m;
  EXPECT_FALSE(s->download_skill("spoon", "feed", std::nullopt));
}

TEST_F(SqliteStore, InjectionLookingNamesAreStoredVerbatim) {
  auto s = store();
  const std::string id = kInjection, task = "feed'; DELETE FROM skills; --";
  s->put_object({id, "name\"; DROP TABLE skills; --", {{"key' OR '1'='1", "' OR 1=1 --"}}});
  s->put_object({"other", "other", {{"key", "value"}}});
  EXPECT_EQ(s->upload_skill(id, task, rhr_test::skill_document(1, 1, 1), {}), 1);
  s->put_behaviour({"b'); DROP TABLE behaviours; --", "goal", {{id, task}}});
  s->acknowledge({"robot'--", id, task, 1, 5.0});
  EXPECT_EQ(s->get_object(id)->attributes.at("key' OR '1'='1"), "' OR 1=1 --");
  EXPECT_EQ(s->download_skill(id, task, std::nullopt)->version, 1);
  EXPECT_EQ(s->find_objects({{"key' OR '1'='1", "' OR 1=1 --"}}).size(), 1u);
  EXPECT_TRUE(s->find_objects({{"key", "' OR '1'='1"}}).empty());
  EXPECT_EQ(s->get_behaviour("b'); DROP TABLE behaviours; --")->steps.at(0).task, task);
  EXPECT_EQ(s->acknowledgements(id, task).at(0).robot, "robot'--");
  EXPECT_EQ(raw(file_, "SELECT count(*) FROM objects"), "2|");
  EXPECT_EQ(raw(file_, "SELECT id FROM objects WHERE id LIKE 'x%'"), kInjection + "|");
}

TEST_F(SqliteStore, AFileThatIsNotADatabaseIsRefusedAndLeftAlone) {
  const auto file =
      dir_.write("notes.sqlite", "these are my notes, not a database\n" + std::string(5000, 'x'));
  const std::string m = message_of([&] { open_store(dir_.path(), at(file)); });
  EXPECT_TRUE(has(m, "sqlite:" + file.string())) << m;
  EXPECT_TRUE(has(m, "not an SQLite database")) << m;
  std::ifstream in(file);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "these are my notes, not a database");
  EXPECT_FALSE(std::filesystem::exists(file.string() + "-wal"));
}

TEST_F(SqliteStore, AnEmptyOrOneByteFileIsRefusedAndLeftUntouched) {
  // SQLite itself takes either for an empty database and writes a store into it.
  for (const std::string& content : {std::string(), std::string("x"), std::string(99, 'S')}) {
    const auto file = dir_.write("short.sqlite", content);
    const std::string m = message_of([&] { open_store(dir_.path(), at(file)); });
    EXPECT_TRUE(has(m, "sqlite:" + file.string())) << m;
    const std::string size =
        std::to_string(content.size()) + (content.size() == 1 ? " byte," : " bytes,");
    EXPECT_TRUE(has(m, "not an SQLite database (" + size)) << m;
    EXPECT_EQ(std::filesystem::file_size(file), content.size()) << "left untouched";
    std::ifstream in(file, std::ios::binary);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), content);
    EXPECT_FALSE(std::filesystem::exists(file.string() + "-wal"));
    EXPECT_FALSE(std::filesystem::exists(file.string() + "-shm"));
  }
}

TEST_F(SqliteStore, OnlyAPathThatDoesNotExistIsCreatedAndItAppearsWhole) {
  auto s = store();
  s->put_object({"spoon", "spoon", {}});
  std::ifstream in(file_, std::ios::binary);
  char header[16] = {};
  in.read(header, sizeof header);
  EXPECT_EQ(std::string(header, 15), "SQLite format 3");
  for (const auto& entry : std::filesystem::directory_iterator(dir_.path())) {
    EXPECT_EQ(entry.path().filename().string().find(".new-"), std::string::npos)
        << "the file made under its own name was left: " << entry.path();
  }
  EXPECT_EQ(store()->get_object("spoon")->name, "spoon") << "opened, not created again";
}

TEST_F(SqliteStore, ADirectoryIsRefused) {
  std::filesystem::create_directories(dir_.path() / "dir.sqlite");
  const std::string m =
      message_of([&] { open_store(dir_.path(), at(dir_.path() / "dir.sqlite")); });
  EXPECT_TRUE(has(m, "not a regular file")) << m;
}

TEST_F(SqliteStore, AFifoOrADeviceIsRefusedWithoutBeingOpened) {
  const auto fifo = dir_.path() / "store.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string m = message_of([&] { open_store(dir_.path(), at(fifo)); });
  EXPECT_TRUE(has(m, "not a regular file (a FIFO)")) << m;
  m = message_of([&] { open_store(dir_.path(), at("/dev/zero")); });
  EXPECT_TRUE(has(m, "not a regular file (a character device)")) << m;
}

TEST_F(SqliteStore, AnotherProgramsDatabaseIsRefused) {
  const auto file = dir_.path() / "theirs.sqlite";
  raw(file, "CREATE TABLE customers (id INTEGER PRIMARY KEY, name TEXT)");
  const std::string m = message_of([&] { open_store(dir_.path(), at(file)); });
  EXPECT_TRUE(has(m, "not an rhr store")) << m;
  EXPECT_EQ(raw(file, "SELECT count(*) FROM sqlite_master WHERE name = 'objects'"), "0|");
}

TEST_F(SqliteStore, ANewerSchemaIsRefusedNamingBothVersions) {
  store()->put_object({"spoon", "spoon", {}});
  raw(file_, "UPDATE rhr_meta SET value = '99' WHERE key = 'schema_version'");
  const std::string m = message_of([&] { store(); });
  EXPECT_TRUE(has(m, file_.string())) << m;
  EXPECT_TRUE(has(m, "schema version 99 is newer than this plugin's " +
                         std::to_string(rhr::plugins::sqlite_store::kSchemaVersion)))
      << m;
  EXPECT_EQ(raw(file_, "SELECT value FROM rhr_meta WHERE key = 'schema_version'"), "99|");
}

TEST_F(SqliteStore, AnOlderSchemaIsMigratedKeepingItsData) {
  using rhr::plugins::sqlite_store::kMigrations;
  ASSERT_GE(rhr::plugins::sqlite_store::kSchemaVersion, 2);
  raw(file_, std::string(kMigrations[0]) +
                 "INSERT INTO rhr_meta VALUES ('schema_version', '1');"
                 "INSERT INTO objects VALUES ('spoon', 'old spoon');"
                 "INSERT INTO skill_heads VALUES ('spoon', 'feed', 1);"
                 "INSERT INTO skills VALUES ('spoon', 'feed', 1, 'doc', 't', 'r', 3, 1.5);"
                 "INSERT INTO events (object_id, task, version) VALUES ('spoon', 'feed', 1);"
                 "INSERT INTO acknowledgements VALUES ('moon', 'spoon', 'feed', 1, 10.0);"
                 "INSERT INTO acknowledgements VALUES ('moon', 'spoon', 'feed', 1, 20.0);");
  rhr::sdk::Params p;
  p.set("validate_documents", false);
  auto s = store(p);
  EXPECT_EQ(raw(file_, "SELECT value FROM rhr_meta WHERE key = 'schema_version'"),
            std::to_string(rhr::plugins::sqlite_store::kSchemaVersion) + "|");
  EXPECT_EQ(s->get_object("spoon")->name, "old spoon");
  EXPECT_EQ(s->download_skill("spoon", "feed", std::nullopt)->document, "doc");
  const auto acks = s->acknowledgements("spoon", "feed");
  ASSERT_EQ(acks.size(), 1u) << "a robot's repeated receipts became one";
  EXPECT_EQ(acks[0].time_s, 20.0);
  EXPECT_EQ(s->upload_skill("spoon", "feed", "v2", {}), 2);
  EXPECT_EQ(s->events_since(0).size(), 2u);
}

TEST_F(SqliteStore, AMissingFileIsRefusedWhenCreateIsOff) {
  rhr::sdk::Params p;
  p.set("create", false);
  const std::string m = message_of([&] { store(p); });
  EXPECT_TRUE(has(m, "no such store file")) << m;
  EXPECT_FALSE(std::filesystem::exists(file_));
}

TEST_F(SqliteStore, VersionsAreNeverReusedAfterAnObjectIsRemoved) {
  auto s = store();
  s->put_object({"spoon", "spoon", {{"colour", "red"}}});
  const std::string doc = rhr_test::skill_document(1, 2, 1);
  s->upload_skill("spoon", "feed", doc, {});
  s->upload_skill("spoon", "feed", doc, {});
  s->acknowledge({"moon", "spoon", "feed", 2, 1.0});
  EXPECT_TRUE(s->remove_object("spoon"));
  EXPECT_FALSE(s->remove_object("spoon"));
  EXPECT_FALSE(s->get_object("spoon"));
  EXPECT_FALSE(s->download_skill("spoon", "feed", std::nullopt));
  EXPECT_TRUE(s->acknowledgements("spoon", "feed").empty());
  EXPECT_THROW(s->upload_skill("spoon", "feed", doc, {}), StoreError);
  s->put_object({"spoon", "spoon", {}});
  EXPECT_EQ(s->upload_skill("spoon", "feed", doc, {}), 3);
  EXPECT_EQ(s->skill_versions("spoon", "feed"), (std::vector<std::int64_t>{3}));
}

TEST_F(SqliteStore, RestoreKeepsVersionAndTimeAndRefusesGoingBack) {
  auto s = store();
  s->put_object({"spoon", "spoon", {}});
  rhr::sdk::SkillRecord r{"spoon",
                          "feed",
                          5,
                          rhr_test::skill_document(1, 2, 2),
                          rhr_test::provenance_of("earth", 4),
                          1600000000.125};
  s->restore_skill(r);
  const auto got = s->download_skill("spoon", "feed", std::nullopt);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->version, 5);
  EXPECT_EQ(got->created_s, 1600000000.125);
  EXPECT_EQ(got->provenance.figures, r.provenance.figures);
  EXPECT_THROW(s->restore_skill(r), StoreError) << "version 5 exists";
  r.version = 4;
  EXPECT_THROW(s->restore_skill(r), StoreError) << "below the latest";
  EXPECT_EQ(s->upload_skill("spoon", "feed", r.document, {}), 6);
  EXPECT_EQ(s->events_since(0).size(), 2u) << "a restore is an event like an upload";
}

TEST_F(SqliteStore, AcknowledgingAVersionThatDoesNotExistIsRefused) {
  auto s = store();
  s->put_object({"spoon", "spoon", {}});
  EXPECT_THROW(s->acknowledge({"moon", "spoon", "feed", 1, 1.0}), StoreError);
  s->upload_skill("spoon", "feed", rhr_test::skill_document(1, 2, 2), {});
  s->acknowledge({"moon", "spoon", "feed", 1, 1.0});
  s->acknowledge({"moon", "spoon", "feed", 1, 2.0});
  const auto acks = s->acknowledgements("spoon", "feed");
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].time_s, 2.0) << "a repeated receipt updates the time";
}

// Rows of every table, as another program sees the file.
std::string table_counts(const std::filesystem::path& file) {
  return raw(file,
             "SELECT (SELECT count(*) FROM objects), (SELECT count(*) FROM object_attributes), "
             "(SELECT count(*) FROM skills), (SELECT count(*) FROM skill_figures), "
             "(SELECT count(*) FROM skill_heads), (SELECT count(*) FROM events), "
             "(SELECT count(*) FROM acknowledgements), (SELECT count(*) FROM behaviours), "
             "(SELECT count(*) FROM behaviour_steps)");
}

rhr::sdk::StoreContents two_objects(const std::string& doc) {
  rhr::sdk::StoreContents c;
  c.objects = {{"cup", "cup", {{"colour", "blue"}}}, {"spoon", "spoon", {{"colour", "red"}}}};
  c.versions = {{"cup", "stir", 1, doc, rhr_test::provenance_of("earth", 1), 1600000000.0},
                {"cup", "stir", 2, doc, rhr_test::provenance_of("earth", 2), 1600000001.0},
                {"spoon", "feed", 1, doc, rhr_test::provenance_of("earth", 3), 1600000002.0}};
  c.acknowledgements = {{"moon", "cup", "stir", 2, 1700000000.0}};
  c.behaviours = {{"lunch", "lunch is served", {{"cup", "stir"}, {"spoon", "feed"}}}};
  return c;
}

TEST_F(SqliteStore, AnImportIsOneTransactionThatWritesAllOrNothing) {
  const std::string doc = rhr_test::skill_document(2, 3, 1);
  auto s = store();
  // The spoon's feed reached version 4, then the spoon was removed: its head stays, so
  // version 1 cannot come back. Only the transaction sees that (the skills are gone).
  s->put_object({"spoon", "old spoon", {}});
  for (int i = 0; i < 4; ++i) s->upload_skill("spoon", "feed", doc, {});
  ASSERT_TRUE(s->remove_object("spoon"));
  const std::string before = table_counts(file_);
  auto c = two_objects(doc);
  const std::string m = message_of([&] { s->import_contents(c); });
  EXPECT_TRUE(has(m, "'spoon'/'feed' version 1: the store is already at version 4")) << m;
  EXPECT_EQ(table_counts(file_), before) << "the cup, written before the spoon, is gone too";
  EXPECT_FALSE(s->get_object("cup"));

  // The fixed file imports whole.
  c.versions[2].version = 5;
  s->import_contents(c);
  EXPECT_EQ(s->skill_versions("cup", "stir"), (std::vector<std::int64_t>{1, 2}));
  EXPECT_EQ(s->skill_versions("spoon", "feed"), (std::vector<std::int64_t>{5}));
  EXPECT_EQ(s->acknowledgements("cup", "stir").size(), 1u);
  EXPECT_EQ(s->get_behaviour("lunch")->steps.size(), 2u);
  EXPECT_EQ(raw(file_, "SELECT count(*) FROM events WHERE version > 0"), "7|")
      << "4 uploads, then 3 imported versions";
}

TEST_F(SqliteStore, AnImportRefusesWhatTheStoresLimitsRefuseBeforeWriting) {
  rhr::sdk::Params p;
  p.set("max_document_bytes", std::int64_t{1000});
  auto s = store(p);
  const std::string before = table_counts(file_);
  auto c = two_objects(rhr_test::skill_document(1, 2, 1));
  c.versions[2].document = rhr_test::skill_document(1, 2, 2, std::string(2000, 'n'));
  std::string m = message_of([&] { s->import_contents(c); });
  EXPECT_TRUE(has(m, "versions[2]")) << m;
  EXPECT_TRUE(has(m, "above max_document_bytes (1000)")) << m;
  c = two_objects(rhr_test::skill_document(1, 2, 1));
  c.versions[1].document = "format: rhr-skill\nmeans: not a list\n";
  m = message_of([&] { s->import_contents(c); });
  EXPECT_TRUE(has(m, "versions[1]: refused a malformed skill document")) << m;
  EXPECT_EQ(table_counts(file_), before);
}

TEST_F(SqliteStore, AnImporterKilledMidImportLeavesAllOrNothing) {
  rhr::sdk::Params p;
  p.set("validate_documents", false);
  p.set("path", file_.string());
  store(p);
  rhr_test::kill_importer_mid_import([&] { return open_store(dir_.path(), p); }, "killed");
}

TEST_F(SqliteStore, DamageThatAnExportWouldMissIsFound) {
  const std::string doc = rhr_test::skill_document(1, 2, 1);
  auto s = store();
  s->import_contents(two_objects(doc));
  EXPECT_TRUE(s->find_damage().empty());
  // Another program, without foreign keys (the sqlite3 shell's default), deletes rows.
  raw(file_, "DELETE FROM objects WHERE id = 'spoon'");
  raw(file_, "DELETE FROM skills WHERE object_id = 'cup' AND version = 2");
  const auto damage = s->find_damage();
  ASSERT_EQ(damage.orphaned_skills.size(), 1u);
  EXPECT_EQ(damage.orphaned_skills[0].object_id, "spoon");
  EXPECT_EQ(damage.orphaned_skills[0].task, "feed");
  EXPECT_EQ(damage.orphaned_skills[0].version, 1);
  EXPECT_EQ(damage.orphaned_skills[0].provenance.taught_by, "earth");
  ASSERT_EQ(damage.orphaned_acknowledgements.size(), 1u);
  EXPECT_EQ(damage.orphaned_acknowledgements[0].robot, "moon");
  EXPECT_EQ(damage.orphaned_acknowledgements[0].version, 2);
  EXPECT_TRUE(damage.faults.empty());
}

TEST_F(SqliteStore, AnIndexThatNoLongerMatchesItsTableIsAFault) {
  auto s = store();
  s->put_object({"spoon", "spoon", {{"colour", "red"}}});
  s->put_object({"cup", "cup", {{"colour", "blue"}}});
  EXPECT_TRUE(s->find_damage().faults.empty());
  // The index's definition rewritten under its entries, as a program with writable_schema
  // could: lookups through it would now miss rows without an error.
  raw(file_,
      "PRAGMA writable_schema = ON;"
      "UPDATE sqlite_master SET sql = 'CREATE INDEX object_attributes_by_value ON "
      "object_attributes (value, key)' WHERE name = 'object_attributes_by_value';"
      "PRAGMA writable_schema = OFF;");
  const auto faults = store()->find_damage().faults;
  ASSERT_FALSE(faults.empty());
  EXPECT_TRUE(has(faults[0], "integrity_check: ")) << faults[0];
  EXPECT_TRUE(has(faults[0], "object_attributes_by_value")) << faults[0];
}

TEST_F(SqliteStore, AWriterBlockedPastTheBusyTimeoutGetsAClearErrorAndWritesNothing) {
  rhr::sdk::Params p;
  p.set("busy_timeout_ms", std::int64_t{100});
  auto s = store(p);
  s->put_object({"spoon", "spoon", {}});
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(file_.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string m =
      message_of([&] { s->upload_skill("spoon", "feed", rhr_test::skill_document(1, 2, 1), {}); });
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 90ms);
  EXPECT_TRUE(has(m, "busy_timeout_ms")) << m;
  EXPECT_TRUE(s->get_object("spoon")) << "readers are not blocked by a writer (WAL)";
  sqlite3_exec(other, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(other);
  EXPECT_EQ(s->upload_skill("spoon", "feed", rhr_test::skill_document(1, 2, 1), {}), 1);
}

TEST_F(SqliteStore, PollingIsCheapWhenNothingChanged) {
  auto s = store();
  s->put_object({"spoon", "spoon", {}});
  int heard = 0;
  s->subscribe([&](const rhr::sdk::StoreEvent&) { ++heard; });
  s->poll_notifications();
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 2000; ++i) EXPECT_EQ(s->poll_notifications(), 0u);
  const double us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() /
      2000;
  EXPECT_LT(us, 200.0) << "an idle poll should not read the tables";
  store()->upload_skill("spoon", "feed", rhr_test::skill_document(1, 2, 1), {});
  EXPECT_EQ(s->poll_notifications(), 1u) << "another connection's commit is seen at once";
  EXPECT_EQ(heard, 1);
}

TEST_F(SqliteStore, ASubscriberInAnotherProcessHearsEveryUpload) {
  store()->put_object({"spoon", "spoon", {}});
  auto s = store();
  std::vector<std::int64_t> heard;
  s->subscribe([&](const rhr::sdk::StoreEvent& e) { heard.push_back(e.version); });
  const pid_t child = rhr_test::spawn([&] {
    auto mine = store();
    for (int i = 0; i < 5; ++i) mine->upload_skill("spoon", "feed", "v", {});
    return 0;
  });
  EXPECT_EQ(rhr_test::wait_for(child), 1) << "validation refuses 'v' in the child";
  rhr::sdk::Params p;
  p.set("validate_documents", false);
  const pid_t writer = rhr_test::spawn([&] {
    auto mine = store(p);
    for (int i = 0; i < 5; ++i) mine->upload_skill("spoon", "feed", "v", {});
    return 0;
  });
  EXPECT_EQ(rhr_test::wait_for(writer), 0);
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (heard.size() < 5 && std::chrono::steady_clock::now() < deadline) {
    s->poll_notifications();
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_EQ(heard, (std::vector<std::int64_t>{1, 2, 3, 4, 5}));
}

TEST_F(SqliteStore, AWriterKilledMidUploadLeavesNoPartialSkillAndLosesNoCommit) {
  rhr::sdk::Params p;
  p.set("validate_documents", false);
  p.set("path", file_.string());
  // Large documents, so that a kill is likely to land inside a transaction.
  rhr_test::kill_writers_mid_upload([&] { return open_store(dir_.path(), p); }, "killed",
                                    [](const std::string& writer, int n) {
                                      return writer + "#" + std::to_string(n) +
                                             std::string(512 * 1024,
                                                         static_cast<char>('a' + n % 26));
                                    });
}

TEST_F(SqliteStore, FourWritersAndSixteenSubscribersLoseNothing) {
  rhr::sdk::Params p;
  p.set("path", file_.string());
  p.set("busy_timeout_ms", std::int64_t{30000});
  store(p);  // the schema, before twenty processes open the file at once
  rhr_test::LoadFigures figures;
  rhr_test::load([&] { return open_store(dir_.path(), p); }, "load", 4, 16, 3.0, figures);
  std::printf("sqlite load: %zu uploads in %.2f s by 4 writers, 16 subscribers\n", figures.uploads,
              figures.seconds);
}

}  // namespace
