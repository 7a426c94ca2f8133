// The postgres store beyond its contract, against a real server: the one named by
// RHR_TEST_POSTGRES_URL (scripts/postgres-test-server.sh starts one). Without it every
// test is skipped, saying why. Each test works in a schema of its own, dropped at the end.
// The component's source is linked in statically (RHR_STATIC_COMPONENTS).
#include <gtest/gtest.h>
#include <libpq-fe.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <thread>

#include "postgres_schema.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr_test/store_processes.hpp"

namespace {

using rhr::sdk::Store;
using rhr::sdk::StoreError;
using namespace std::chrono_literals;

// The server's URL, or why there is none.
struct Server {
  std::string url, why_not;
};

const Server& server() {
  static const Server s = [] {
    Server out;
    const char* url = std::getenv("RHR_TEST_POSTGRES_URL");
    if (!url || !*url) {
      out.why_not =
          "RHR_TEST_POSTGRES_URL is not set (scripts/postgres-test-server.sh start DIR prints "
          "one)";
      return out;
    }
    PGconn* c = PQconnectdb(url);
    if (PQstatus(c) != CONNECTION_OK) {
      out.why_not =
          std::string("the server at RHR_TEST_POSTGRES_URL is unreachable: ") + PQerrorMessage(c);
    } else {
      out.url = url;
    }
    PQfinish(c);
    return out;
  }();
  return s;
}

// Runs SQL on the server directly, as another program would; the first column of each row.
std::string raw(const std::string& sql) {
  PGconn* c = PQconnectdb(server().url.c_str());
  PQclear(PQexec(c, "SET client_min_messages TO warning"));  // no NOTICEs of cascades
  PGresult* r = PQexec(c, sql.c_str());
  std::string out;
  const auto status = PQresultStatus(r);
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
    ADD_FAILURE() << sql << ": " << PQresultErrorMessage(r);
  }
  for (int i = 0; i < PQntuples(r); ++i) out += std::string(PQgetvalue(r, i, 0)) + "|";
  PQclear(r);
  PQfinish(c);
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

std::shared_ptr<Store> open_store(rhr::sdk::Params p) {
  static rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  auto handle = std::make_shared<rhr::core::ComponentHandle>(
      loader.create("postgres", rhr::sdk::Kind::Store));
  if (!p.has("url")) p.set("url", server().url);
  p.apply_defaults(handle->info().parameters);
  rhr::sdk::ComponentContext ctx;
  ctx.role = "test";
  ctx.name = "store";
  ctx.logger = spdlog::default_logger();
  (*handle)->configure(ctx, p);
  return std::shared_ptr<Store>(handle, handle->as<Store>());
}

class PostgresStore : public ::testing::Test {
 protected:
  void SetUp() override {
    if (server().url.empty()) GTEST_SKIP() << server().why_not;
    spdlog::set_level(spdlog::level::warn);
    static std::atomic<int> counter{0};
    schema_ = "t_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
  }
  void TearDown() override {
    if (!server().url.empty()) raw("DROP SCHEMA IF EXISTS " + schema_ + " CASCADE");
  }
  rhr::sdk::Params params(rhr::sdk::Params p = {}) const {
    if (!p.has("schema")) p.set("schema", schema_);
    // Dozens of processes connect at once on a loaded machine: give the server time.
    if (!p.has("connect_timeout_s")) p.set("connect_timeout_s", std::int64_t{60});
    return p;
  }
  std::shared_ptr<Store> store(rhr::sdk::Params p = {}) const { return open_store(params(p)); }
  std::string schema_;
};

TEST_F(PostgresStore, ARealSkillRoundTripsWithItsProvenance) {
  auto s = store();
  s->put_object({"spoon", "spoon", {{"colour", "silver"}}});
  const std::string doc = rhr_test::skill_document(6, 7, 3);
  const auto p = rhr_test::provenance_of("operator", 5);
  EXPECT_EQ(s->upload_skill("spoon", "feed", doc, p), 1);
  EXPECT_EQ(s->upload_skill("spoon", "feed", doc, p), 2);
  const auto got = store()->download_skill("spoon", "feed", std::nullopt);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->version, 2);
  EXPECT_EQ(got->document, doc);
  EXPECT_EQ(got->provenance.figures, p.figures);
  EXPECT_EQ(rhr::sdk::from_document(got->document).components(), 6u);
}

TEST_F(PostgresStore, BinaryDocumentsRoundTripWhenValidationIsOff) {
  rhr::sdk::Params p;
  p.set("validate_documents", false);
  auto s = store(p);
  s->put_object({"spoon", "spoon", {}});
  std::string bytes;
  for (int i = 0; i < 1024; ++i) bytes += static_cast<char>(i % 256);
  s->upload_skill("spoon", "blob", bytes, {});
  EXPECT_TRUE(s->download_skill("spoon", "blob", std::nullopt)->document == bytes)
      << "NUL and high bytes kept";
}

TEST_F(PostgresStore, MalformedAndOversizedDocumentsAreRefusedAndWriteNothing) {
  rhr::sdk::Params p;
  p.set("max_document_bytes", std::int64_t{2000});
  auto s = store(p);
  s->put_object({"spoon", "spoon", {}});
  std::string m = message_of([&] { s->upload_skill("spoon", "feed", "format: nope", {}); });
  EXPECT_TRUE(has(m, "malformed skill document")) << m;
  EXPECT_TRUE(has(m, "spoon/feed")) << m;
  m = message_of([&] { s->upload_skill("spoon", "feed", rhr_test::skill_document(6, 7, 1), {}); });
  EXPECT_TRUE(has(m, "above max_document_bytes (2000)")) << m;
  EXPECT_FALSE(s->download_skill("spoon", "feed", std::nullopt));
  EXPECT_TRUE(s->events_since(0).empty());
  EXPECT_EQ(raw("SELECT count(*) FROM " + schema_ + ".skill_heads"), "0|");
}

TEST_F(PostgresStore, InjectionLookingNamesAreStoredVerbatim) {
  auto s = store();
  const std::string id = "x'); DROP TABLE objects; --", task = "feed\"; DELETE FROM skills; --";
  s->put_object({id, "$1 $$ '' \\", {{"key' OR '1'='1", "' OR 1=1 --"}}});
  s->put_object({"other", "other", {}});
  EXPECT_EQ(s->upload_skill(id, task, rhr_test::skill_document(1, 1, 1), {}), 1);
  s->acknowledge({"robot'--", id, task, 1, 5.0});
  EXPECT_EQ(s->get_object(id)->name, "$1 $$ '' \\");
  EXPECT_EQ(s->find_objects({{"key' OR '1'='1", "' OR 1=1 --"}}).size(), 1u);
  EXPECT_TRUE(s->find_objects({{"key", "' OR '1'='1"}}).empty());
  EXPECT_EQ(s->acknowledgements(id, task).at(0).robot, "robot'--");
  EXPECT_EQ(raw("SELECT count(*) FROM " + schema_ + ".objects"), "2|");
}

TEST_F(PostgresStore, ANewerSchemaIsRefusedNamingBothVersions) {
  store()->put_object({"spoon", "spoon", {}});
  raw("UPDATE " + schema_ + ".rhr_meta SET value = '99' WHERE key = 'schema_version'");
  const std::string m = message_of([&] { store(); });
  EXPECT_TRUE(has(m, "schema version 99 is newer than this plugin's " +
                         std::to_string(rhr::plugins::postgres_store::kSchemaVersion)))
      << m;
  EXPECT_TRUE(has(m, "schema " + schema_)) << m;
}

TEST_F(PostgresStore, TablesOfAnotherProgramAreRefused) {
  raw("CREATE SCHEMA " + schema_ + "; CREATE TABLE " + schema_ + ".customers (id int)");
  const std::string m = message_of([&] { store(); });
  EXPECT_TRUE(has(m, "not an rhr store")) << m;
  EXPECT_EQ(
      raw("SELECT count(*) FROM information_schema.tables WHERE table_schema = '" + schema_ + "'"),
      "1|");
}

TEST_F(PostgresStore, BadSchemaNamesAndUnreachableServersGetClearErrors) {
  rhr::sdk::Params p;
  p.set("schema", std::string("x; DROP SCHEMA public"));
  EXPECT_TRUE(has(message_of([&] { open_store(p); }), "schema must match")) << "not quoted blindly";
  rhr::sdk::Params q;
  q.set("url", std::string("postgresql://rhr:s3cret@127.0.0.1:1/none"));
  q.set("connect_timeout_s", std::int64_t{2});
  const std::string m = message_of([&] { open_store(q); });
  EXPECT_TRUE(has(m, "cannot connect")) << m;
  EXPECT_TRUE(has(m, "postgresql://rhr:***@127.0.0.1:1/none")) << m;
  EXPECT_FALSE(has(m, "s3cret")) << "the password stays out of messages";
}

TEST_F(PostgresStore, VersionsAreNeverReusedAfterAnObjectIsRemoved) {
  auto s = store();
  s->put_object({"spoon", "spoon", {}});
  const std::string doc = rhr_test::skill_document(1, 2, 1);
  s->upload_skill("spoon", "feed", doc, {});
  s->upload_skill("spoon", "feed", doc, {});
  s->acknowledge({"moon", "spoon", "feed", 2, 1.0});
  EXPECT_TRUE(s->remove_object("spoon"));
  EXPECT_FALSE(s->remove_object("spoon"));
  EXPECT_TRUE(s->acknowledgements("spoon", "feed").empty());
  s->put_object({"spoon", "spoon", {}});
  EXPECT_EQ(s->upload_skill("spoon", "feed", doc, {}), 3);
  EXPECT_EQ(s->skill_versions("spoon", "feed"), (std::vector<std::int64_t>{3}));
}

TEST_F(PostgresStore, RestoreKeepsVersionAndTimeAndRefusesGoingBack) {
  auto s = store();
  s->put_object({"spoon", "spoon", {}});
  rhr::sdk::SkillRecord r{"spoon",
                          "feed",
                          5,
                          rhr_test::skill_document(1, 2, 2),
                          rhr_test::provenance_of("earth", 4),
                          1600000000.125};
  s->restore_skill(r);
  const auto got = s->download_skill("spoon", "feed", 5);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->created_s, 1600000000.125);
  EXPECT_EQ(got->provenance.figures, r.provenance.figures);
  EXPECT_THROW(s->restore_skill(r), StoreError);
  EXPECT_EQ(s->upload_skill("spoon", "feed", r.document, {}), 6);
  EXPECT_THROW(s->acknowledge({"moon", "spoon", "feed", 4, 1.0}), StoreError) << "no version 4";
}

TEST_F(PostgresStore, ConcurrentWritersInOneProcessGetDistinctVersions) {
  store()->put_object({"spoon", "spoon", {}});
  const std::string doc = rhr_test::skill_document(2, 2, 1);
  std::vector<std::thread> threads;
  std::vector<std::vector<std::int64_t>> got(8);
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      auto s = store();
      for (int i = 0; i < 20; ++i) got[t].push_back(s->upload_skill("spoon", "feed", doc, {}));
    });
  }
  for (auto& t : threads) t.join();
  std::set<std::int64_t> all;
  for (const auto& g : got) all.insert(g.begin(), g.end());
  EXPECT_EQ(all.size(), 160u);
  EXPECT_EQ(*all.rbegin(), 160);
}

TEST_F(PostgresStore, ASubscriberWhoseListeningConnectionDiesStillHearsEverything) {
  rhr::sdk::Params p;
  p.set("catchup_interval_ms", std::int64_t{200});
  auto s = store(p);
  s->put_object({"spoon", "spoon", {}});
  std::vector<std::int64_t> heard;
  s->subscribe([&](const rhr::sdk::StoreEvent& e) { heard.push_back(e.version); });
  auto writer = store();
  const std::string doc = rhr_test::skill_document(1, 2, 1);
  writer->upload_skill("spoon", "feed", doc, {});
  const auto wait = [&](std::size_t n) {
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (heard.size() < n && std::chrono::steady_clock::now() < deadline) {
      s->poll_notifications();
      std::this_thread::sleep_for(5ms);
    }
  };
  wait(1);
  // The server drops the listening session, as on a restart or a network cut.
  raw("SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE query LIKE 'LISTEN%' "
      "AND application_name = 'rhr-store'");
  writer->upload_skill("spoon", "feed", doc, {});
  writer->upload_skill("spoon", "feed", doc, {});
  wait(3);
  EXPECT_EQ(heard, (std::vector<std::int64_t>{1, 2, 3}));
  // An offline subscriber catches up by sequence.
  EXPECT_EQ(s->events_since(s->events_since(0).at(0).sequence).size(), 2u);
}

TEST_F(PostgresStore, PollingIsCheapWhenNothingChanged) {
  auto s = store();
  s->subscribe([](const rhr::sdk::StoreEvent&) {});
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 2000; ++i) s->poll_notifications();
  const double us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() /
      2000;
  EXPECT_LT(us, 200.0) << "an idle poll should not query the server";
}

TEST_F(PostgresStore, AWriterKilledMidUploadLeavesNoPartialSkillAndLosesNoCommit) {
  rhr::sdk::Params p;
  p.set("validate_documents", false);
  const auto with = params(p);
  store(with);
  rhr_test::kill_writers_mid_upload([&] { return open_store(with); }, "killed",
                                    [](const std::string& writer, int n) {
                                      return writer + "#" + std::to_string(n) +
                                             std::string(512 * 1024,
                                                         static_cast<char>('a' + n % 26));
                                    });
}

// Rows of every table of `schema`, as another program sees them.
std::string table_counts(const std::string& schema) {
  std::string sql = "SELECT concat_ws(',' ";
  for (const char* t : {"objects", "object_attributes", "skills", "skill_figures", "skill_heads",
                        "events", "acknowledgements", "behaviours", "behaviour_steps"}) {
    sql += std::string(", (SELECT count(*) FROM ") + schema + "." + t + ")";
  }
  return raw(sql + ")");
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

TEST_F(PostgresStore, AnImportIsOneTransactionThatWritesAllOrNothing) {
  const std::string doc = rhr_test::skill_document(2, 3, 1);
  auto s = store();
  // The spoon's feed reached version 4, then the spoon was removed: its head stays, so
  // version 1 cannot come back. Only the transaction sees that (the skills are gone).
  s->put_object({"spoon", "old spoon", {}});
  for (int i = 0; i < 4; ++i) s->upload_skill("spoon", "feed", doc, {});
  ASSERT_TRUE(s->remove_object("spoon"));
  const std::string before = table_counts(schema_);
  auto c = two_objects(doc);
  const std::string m = message_of([&] { s->import_contents(c); });
  EXPECT_TRUE(has(m, "'spoon'/'feed' version 1: the store is already at version 4")) << m;
  EXPECT_EQ(table_counts(schema_), before) << "the cup, written before the spoon, is gone too";
  EXPECT_FALSE(s->get_object("cup"));

  c.versions[2].version = 5;
  const auto heard = std::make_shared<std::vector<rhr::sdk::StoreEvent>>();
  auto listener = store();
  listener->subscribe([heard](const rhr::sdk::StoreEvent& e) { heard->push_back(e); });
  s->import_contents(c);
  EXPECT_EQ(s->skill_versions("cup", "stir"), (std::vector<std::int64_t>{1, 2}));
  EXPECT_EQ(s->skill_versions("spoon", "feed"), (std::vector<std::int64_t>{5}));
  EXPECT_EQ(s->acknowledgements("cup", "stir").size(), 1u);
  EXPECT_EQ(s->get_behaviour("lunch")->steps.size(), 2u);
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (heard->size() < 3 && std::chrono::steady_clock::now() < deadline) {
    listener->poll_notifications();
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ(heard->size(), 3u) << "another process hears each imported version";
  EXPECT_LT((*heard)[0].sequence, (*heard)[1].sequence);
  EXPECT_LT((*heard)[1].sequence, (*heard)[2].sequence);
}

TEST_F(PostgresStore, TextTheServerCannotKeepIsRefusedBeforeItIsSent) {
  auto s = store();
  const std::string before = table_counts(schema_);
  auto c = two_objects(rhr_test::skill_document(1, 2, 1));
  // 1,025 bytes: indexed with its key, a few more KB would be past the server's 2,704.
  c.objects[1].attributes["note"] = std::string(1025, 'n');
  std::string m = message_of([&] { s->import_contents(c); });
  EXPECT_TRUE(has(m, "objects[1]")) << m;
  EXPECT_TRUE(has(m, "1025 bytes, above the 1024")) << m;
  c = two_objects(rhr_test::skill_document(1, 2, 1));
  c.behaviours[0].goal = "caf\xc3";  // cut inside a character
  m = message_of([&] { s->import_contents(c); });
  EXPECT_TRUE(has(m, "behaviours[0]")) << m;
  EXPECT_TRUE(has(m, "not UTF-8 text (at byte 3)")) << m;
  EXPECT_EQ(table_counts(schema_), before);
}

TEST_F(PostgresStore, AnImporterKilledMidImportLeavesAllOrNothing) {
  rhr::sdk::Params p;
  p.set("validate_documents", false);
  const auto with = params(p);
  store(with);
  rhr_test::kill_importer_mid_import([&] { return open_store(with); }, "killed");
}

TEST_F(PostgresStore, DamageThatAnExportWouldMissIsFound) {
  auto s = store();
  s->import_contents(two_objects(rhr_test::skill_document(1, 2, 1)));
  EXPECT_TRUE(s->find_damage().empty());
  // Another program deletes rows with the foreign keys' triggers off (a superuser can).
  raw("SET session_replication_role = replica; DELETE FROM " + schema_ +
      ".objects WHERE id = 'spoon'");
  raw("DELETE FROM " + schema_ + ".skills WHERE object_id = 'cup' AND version = 2");
  const auto damage = s->find_damage();
  ASSERT_EQ(damage.orphaned_skills.size(), 1u);
  EXPECT_EQ(damage.orphaned_skills[0].object_id, "spoon");
  EXPECT_EQ(damage.orphaned_skills[0].version, 1);
  EXPECT_EQ(damage.orphaned_skills[0].provenance.taught_by, "earth");
  ASSERT_EQ(damage.orphaned_acknowledgements.size(), 1u);
  EXPECT_EQ(damage.orphaned_acknowledgements[0].robot, "moon");
  EXPECT_EQ(damage.orphaned_acknowledgements[0].task, "stir");
  EXPECT_EQ(damage.orphaned_acknowledgements[0].version, 2);
}

TEST_F(PostgresStore, SixteenWritersAndSixtyFourSubscribersLoseNothing) {
  const auto with = params();
  store(with);
  rhr_test::LoadFigures figures;
  rhr_test::load([&] { return open_store(with); }, "load", 16, 64, 3.0, figures);
  std::printf("postgres load: %zu uploads in %.2f s by 16 writers, 64 subscribers\n",
              figures.uploads, figures.seconds);
}

}  // namespace
