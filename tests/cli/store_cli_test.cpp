// `rhr store` as a user runs it: real processes, real store files (and the PostgreSQL
// server of RHR_TEST_POSTGRES_URL, when there is one), exit codes and output.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rhr_test/store_processes.hpp"
#include "rhr_test/temp_dir.hpp"

namespace fs = std::filesystem;

namespace {

struct Result {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// Runs SQL on an SQLite file as another program would (no foreign keys, as the sqlite3
// shell); the rows, '|'-separated.
std::string sql(const fs::path& file, const std::string& statements) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
  std::string out;
  char* err = nullptr;
  sqlite3_exec(
      db, statements.c_str(),
      [](void* o, int n, char** values, char**) {
        auto* s = static_cast<std::string*>(o);
        for (int i = 0; i < n; ++i) *s += std::string(values[i] ? values[i] : "NULL") + "|";
        return 0;
      },
      &out, &err);
  if (err) {
    ADD_FAILURE() << statements << ": " << err;
    sqlite3_free(err);
  }
  sqlite3_close(db);
  return out;
}

// The number of lines of `text` before `offset`, plus one: the line `offset` is on.
int line_of(const std::string& text, std::size_t offset) {
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + offset, '\n'));
}

// A YAML double-quoted scalar of `text`.
std::string yaml_quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

const std::string kHostile = "spoon'); DROP TABLE objects; --";

// `text` for the inside of a double-quoted sh word.
std::string escaped(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '"' || c == '\\' || c == '$' || c == '`') out += '\\';
    out += c;
  }
  return out;
}

class StoreCli : public ::testing::Test {
 protected:
  Result rhr(const std::string& args) { return shell("'" RHR_BINARY "' store " + args); }
  // `command` in the test's directory, under sh, with a time limit.
  Result shell(const std::string& command) {
    const fs::path out = dir_.path() / "stdout", err = dir_.path() / "stderr";
    const std::string cmd = "cd '" + dir_.path().string() + "' && timeout 120 sh -c \"" +
                            escaped(command) + "\" >'" + out.string() + "' 2>'" + err.string() +
                            "'";
    const int status = std::system(cmd.c_str());
    Result r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }

  // An export written by hand: hostile names, a gap in versions, receipts, a behaviour.
  fs::path hand_written() {
    doc1_ = rhr_test::skill_document(6, 7, 1);
    doc2_ = rhr_test::skill_document(6, 7, 2);
    std::ostringstream y;
    y << "format: rhr-store-export\nformat_version: 1\nobjects:\n"
      << "  - id: " << yaml_quoted(kHostile) << "\n    name: \"a spoon\"\n"
      << "    attributes: {colour: silver, rfid: \"04:A2\", note: " << yaml_quoted("it's \"x\"; --")
      << "}\n    skills:\n"
      << "      - task: feed\n        versions:\n"
      << "          - {version: 1, created_s: 1700000000.25, taught_by: alice, robot: hoap3,\n"
      << "             demonstrations: 4, figures: {rmse: \"0.0125\"}, acknowledgements: [],\n"
      << "             document: " << yaml_quoted(doc1_) << "}\n"
      << "          - {version: 3, created_s: 1700000100.5, taught_by: bob, robot: hoap3,\n"
      << "             demonstrations: 7, figures: {rmse: \"0.01\", certified: \"true\"},\n"
      << "             acknowledgements: [{robot: moon_robot, time_s: 1700000200.75}],\n"
      << "             document: " << yaml_quoted(doc2_) << "}\n"
      << "      - task: stir\n        versions:\n"
      << "          - {version: 1, created_s: 1700000300, taught_by: alice, robot: hoap3,\n"
      << "             demonstrations: 3, figures: {}, acknowledgements: [],\n"
      << "             document: " << yaml_quoted(doc1_) << "}\n"
      << "  - {id: table, name: table, attributes: {}, skills: []}\n"
      << "behaviours:\n"
      << "  - name: set_the_table\n    goal: \"lunch is served\"\n"
      << "    steps: [{object: plate, task: place}, {object: " << yaml_quoted(kHostile)
      << ", task: feed}]\n";
    return dir_.write("hand.yaml", y.str());
  }

  // An export without the lines that name where and when it was made.
  std::string content_of(const fs::path& file) {
    std::istringstream in(slurp(file));
    std::string out;
    for (std::string l; std::getline(in, l);) {
      if (l.rfind("source:", 0) == 0 || l.rfind("exported:", 0) == 0) continue;
      out += l + "\n";
    }
    return out;
  }

  rhr_test::TempDir dir_{"rhr_store_cli"};
  std::string doc1_, doc2_;
};

TEST_F(StoreCli, ImportListShowExportRoundTrip) {
  const auto in = hand_written();
  auto r = rhr("import --url sqlite:a.sqlite --in " + in.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(has(r.out, "imported 2 objects, 3 skill versions, 1 acknowledgements, 1 behaviours"))
      << r.out;

  r = rhr("ls --url sqlite:a.sqlite");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(has(r.out, "2 objects")) << r.out;
  EXPECT_TRUE(has(r.out, kHostile)) << r.out;
  EXPECT_TRUE(has(r.out,
                  "feed             v3  taught by bob on hoap3, 7 demonstrations, "
                  "2023-11-14T22:15:00Z"))
      << r.out;
  EXPECT_TRUE(has(r.out, "set_the_table: lunch is served  [place plate, feed " + kHostile + "]"))
      << r.out;

  r = rhr("show --url sqlite:a.sqlite \"" + kHostile + "\"");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(has(r.out, "skill feed (latest v3)")) << r.out;
  EXPECT_TRUE(has(r.out, "  v1  2023-11-14T22:13:20Z  taught by alice")) << r.out;
  EXPECT_TRUE(has(r.out, "received by moon_robot at 2023-11-14T22:16:40Z")) << r.out;
  EXPECT_TRUE(has(r.out, "certified=true rmse=0.01")) << r.out;
  EXPECT_FALSE(has(r.out, "  v2 ")) << "version 2 was never there";

  r = rhr("show --url sqlite:a.sqlite \"" + kHostile + "\" feed --version 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out == doc1_) << "show prints the document exactly";
  EXPECT_TRUE(r.err.empty()) << r.err;

  r = rhr("export --url sqlite:a.sqlite --out a.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(has(r.out, "2 objects, 3 skill versions, 1 acknowledgements, 1 behaviours")) << r.out;
  EXPECT_TRUE(has(slurp(dir_.path() / "a.yaml"), "format: rhr-store-export"));
}

TEST_F(StoreCli, AStoreMovesToAnotherBackendWithoutLoss) {
  ASSERT_EQ(rhr("import --url sqlite:a.sqlite --in " + hand_written().string()).exit_code, 0);
  ASSERT_EQ(rhr("export --url sqlite:a.sqlite --out a.yaml").exit_code, 0);
  // To PostgreSQL when a server is there, else to another SQLite file.
  std::string target = "sqlite:b.sqlite";
  const char* pg = std::getenv("RHR_TEST_POSTGRES_URL");
  if (pg && *pg) {
    target = std::string("'") + pg + "' --schema cli_" + std::to_string(::getpid());
  } else {
    std::printf("RHR_TEST_POSTGRES_URL is not set: moving SQLite to SQLite instead\n");
  }
  auto r = rhr("import --url " + target + " --in a.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(rhr("export --url " + target + " --out b.yaml").exit_code, 0);
  EXPECT_EQ(content_of(dir_.path() / "b.yaml"), content_of(dir_.path() / "a.yaml"))
      << "the second store exports exactly what the first did";

  // Importing again would take skills back in version: refused, nothing written.
  r = rhr("import --url " + target + " --in a.yaml");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "nothing imported")) << r.err;
  ASSERT_EQ(rhr("export --url " + target + " --out c.yaml").exit_code, 0);
  EXPECT_EQ(content_of(dir_.path() / "c.yaml"), content_of(dir_.path() / "a.yaml"));
  if (pg && *pg) {
    rhr("rm --url " + target + " object \"" + kHostile + "\"");
    rhr("rm --url " + target + " object table");
    rhr("rm --url " + target + " behaviour set_the_table");
  }
}

TEST_F(StoreCli, RemovingObjectsAndBehaviours) {
  ASSERT_EQ(rhr("import --url sqlite:a.sqlite --in " + hand_written().string()).exit_code, 0);
  auto r = rhr("rm --url sqlite:a.sqlite object \"" + kHostile + "\"");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = rhr("rm --url sqlite:a.sqlite object \"" + kHostile + "\"");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "no object")) << r.err;
  EXPECT_EQ(rhr("rm --url sqlite:a.sqlite behaviour set_the_table").exit_code, 0);
  r = rhr("ls --url sqlite:a.sqlite");
  EXPECT_TRUE(has(r.out, "1 object\n")) << r.out;
  EXPECT_TRUE(has(r.out, "0 behaviours")) << r.out;
  EXPECT_EQ(rhr("rm --url sqlite:a.sqlite thing x").exit_code, 2);
}

TEST_F(StoreCli, BadFilesAndUrlsGetClearErrorsAndWriteNothing) {
  const auto in = hand_written();
  std::string text = slurp(in);
  const auto bad = dir_.write("bad.yaml", text.replace(text.find("format: rhr-store-export"), 24,
                                                       "format: something-else"));
  auto r = rhr("import --url sqlite:a.sqlite --in " + bad.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "not an rhr store export")) << r.err;
  const auto newer = dir_.write("newer.yaml", "format: rhr-store-export\nformat_version: 9\n");
  r = rhr("import --url sqlite:a.sqlite --in " + newer.string());
  EXPECT_TRUE(has(r.err, "export format version 9")) << r.err;
  const auto broken = dir_.write("broken.yaml",
                                 "format: rhr-store-export\nformat_version: 1\nobjects:\n"
                                 "  - {id: x, name: x, attributes: {}, skills: [{task: t}]}\n"
                                 "behaviours: []\n");
  r = rhr("import --url sqlite:a.sqlite --in " + broken.string());
  EXPECT_TRUE(has(r.err, "broken.yaml:4:")) << r.err;
  EXPECT_TRUE(has(r.err, "missing 'versions'")) << r.err;
  // A malformed skill document in the last version: refused before anything is written.
  text = slurp(in);
  const auto at = text.rfind("document: \"format: rhr-skill");
  const auto malformed =
      dir_.write("malformed.yaml", text.replace(at, 30, "document: \"format: nonsense"));
  r = rhr("import --url sqlite:a.sqlite --in " + malformed.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "nothing imported")) << r.err;
  EXPECT_TRUE(has(r.err, "/stir version 1")) << r.err;
  EXPECT_FALSE(fs::exists(dir_.path() / "a.sqlite")) << "a refused import creates no store";

  const auto notes = dir_.write("notes.txt", std::string(4096, 'n'));
  r = rhr("ls --url sqlite:" + notes.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "not an SQLite database")) << r.err;
  EXPECT_EQ(rhr("ls --url mysql://x").exit_code, 2);
  EXPECT_EQ(rhr("ls").exit_code, 2) << "--url or --plugin is required";
  EXPECT_EQ(rhr("ls --url sqlite:a.sqlite --plugin sqlite").exit_code, 2) << "not both";
  r = rhr("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(has(r.out, "rhr store export STORE --out FILE"));
  EXPECT_TRUE(has(r.out, "--plugin NAME [--param NAME=VALUE]..."));
}

// --- section 5 of issue 17: imports that write half, report more than they store, or grow
// --- through aliases; short files taken for stores; damage an export would hide.

// An export of one object whose skill `feed` has `n` versions (documents `doc`), with the
// text of each version given by `version(i)`.
std::string export_text(const std::string& objects, const std::string& behaviours = "[]") {
  return "format: rhr-store-export\nformat_version: 1\nobjects:\n" + objects +
         "behaviours: " + behaviours + "\n";
}

std::string version_line(int v, const std::string& document, const std::string& acks = "[]") {
  return "          - {version: " + std::to_string(v) +
         ", created_s: 1700000000, taught_by: t, robot: r, demonstrations: 1, figures: {}, "
         "acknowledgements: " +
         acks + ", document: " + document + "}\n";
}

TEST_F(StoreCli, AFailedImportWritesNothingAndTheFixedFileThenImports) {
  const std::string doc = yaml_quoted(rhr_test::skill_document(2, 3, 1));
  // A task given twice for one object: it wrote two objects and four versions, then failed.
  const std::string twice =
      "  - {id: cup, name: cup, attributes: {}, skills: []}\n"
      "  - id: spoon\n    name: spoon\n    attributes: {}\n    skills:\n"
      "      - task: feed\n        versions:\n" +
      version_line(1, doc) + version_line(2, doc) + "      - task: feed\n        versions:\n" +
      version_line(3, doc) + version_line(4, doc);
  const std::string text = export_text(twice);
  const auto file = dir_.write("twice.yaml", text);
  auto r = rhr("import --url sqlite:a.sqlite --in " + file.string());
  EXPECT_EQ(r.exit_code, 1);
  const int second = line_of(text, text.rfind("- task: feed"));
  EXPECT_TRUE(has(r.err, file.string() + ":" + std::to_string(second) +
                             ":9: task 'feed' of "
                             "object 'spoon' given "
                             "twice"))
      << r.err;
  EXPECT_TRUE(has(r.err, "nothing imported")) << r.err;
  EXPECT_FALSE(fs::exists(dir_.path() / "a.sqlite"))
      << "a refused import does not create the store";

  // Fixed: one task with four versions.
  const std::string fixed = export_text(
      "  - {id: cup, name: cup, attributes: {}, skills: []}\n"
      "  - id: spoon\n    name: spoon\n    attributes: {}\n    skills:\n"
      "      - task: feed\n        versions:\n" +
      version_line(1, doc) + version_line(2, doc) + version_line(3, doc) + version_line(4, doc));
  r = rhr("import --url sqlite:a.sqlite --in " + dir_.write("fixed.yaml", fixed).string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(has(r.out, "imported 2 objects, 4 skill versions")) << r.out;
  EXPECT_EQ(
      sql(dir_.path() / "a.sqlite", "SELECT count(*) FROM objects; SELECT count(*) FROM skills"),
      "2|4|");

  // Refused inside the store's transaction: the spoon was removed, its feed stays at
  // version 4, so version 1 cannot come back; the cup before it is not written either.
  ASSERT_EQ(rhr("rm --url sqlite:a.sqlite object spoon").exit_code, 0);
  ASSERT_EQ(rhr("rm --url sqlite:a.sqlite object cup").exit_code, 0);
  r = rhr("import --url sqlite:a.sqlite --in " + (dir_.path() / "fixed.yaml").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "'spoon'/'feed' version 1: the store is already at version 4")) << r.err;
  EXPECT_TRUE(has(r.err, "nothing imported from " + (dir_.path() / "fixed.yaml").string()))
      << r.err;
  EXPECT_TRUE(has(rhr("ls --url sqlite:a.sqlite").out, "0 objects"));
}

TEST_F(StoreCli, TheCommandAppliesTheStoresDocumentLimitBeforeWriting) {
  // 5 MiB passes the 16 MiB a skill document may have, not the store's 4 MiB default.
  const std::string big = std::string(5 << 20, 'x');
  const std::string text = export_text(
      "  - {id: cup, name: cup, attributes: {}, skills: []}\n"
      "  - id: spoon\n    name: spoon\n    attributes: {}\n    skills:\n"
      "      - task: feed\n        versions:\n" +
      version_line(1, "small") + version_line(2, big));
  const auto file = dir_.write("big.yaml", text);
  auto r = rhr("import --no-validate --url sqlite:a.sqlite --in " + file.string());
  EXPECT_EQ(r.exit_code, 1);
  const int line = line_of(text, text.find("{version: 2"));
  EXPECT_TRUE(has(r.err, file.string() + ":" + std::to_string(line) +
                             ":13: skill document for "
                             "spoon/feed version 2 is "
                             "5242880 bytes, above "
                             "max_document_bytes "
                             "(4194304); nothing "
                             "imported"))
      << r.err;
  EXPECT_FALSE(fs::exists(dir_.path() / "a.sqlite"));
  // --no-validate is the store's too: the command and the store accept the same.
  const std::string small = export_text(
      "  - id: spoon\n    name: spoon\n    attributes: {}\n    skills:\n"
      "      - task: feed\n        versions:\n" +
      version_line(1, "not a skill document"));
  r = rhr("import --no-validate --url sqlite:a.sqlite --in " +
          dir_.write("small.yaml", small).string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = rhr("import --url sqlite:b.sqlite --in " + (dir_.path() / "small.yaml").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "refused a malformed skill document")) << r.err;
}

TEST_F(StoreCli, RepeatedRecordsAndNulBytesAreRefusedNamingTheirPlace) {
  const std::string doc = yaml_quoted(rhr_test::skill_document(2, 3, 1));
  const std::string spoon =
      "  - id: spoon\n    name: spoon\n    attributes: {}\n    skills:\n"
      "      - task: feed\n        versions:\n" +
      version_line(1, doc, "[{robot: moon, time_s: 1}]");
  struct Case {
    const char* name;
    std::string text;
    std::string find;  // where the refused record begins
    std::string said;
  };
  const std::vector<Case> cases = {
      {"object twice",
       export_text(spoon + "  - {id: spoon, name: again, attributes: {}, skills: []}\n"),
       "{id: spoon, name: again", "object 'spoon' is given twice (first at "},
      {"behaviour twice",
       export_text(spoon, "[{name: lunch, goal: a, steps: []}, {name: lunch, goal: b, steps: []}]"),
       "{name: lunch, goal: b", "behaviour 'lunch' is given twice (first at "},
      {"receipt twice",
       export_text("  - id: spoon\n    name: spoon\n    attributes: {}\n    skills:\n"
                   "      - task: feed\n        versions:\n" +
                   version_line(1, doc, "[{robot: moon, time_s: 1}, {robot: moon, time_s: 2}]")),
       "{robot: moon, time_s: 2}", "robot 'moon' acknowledges 'spoon'/'feed' version 1 twice"},
      {"NUL in an object id",
       export_text(spoon + "  - {id: \"c\\0up\", name: cup, attributes: {}, skills: []}\n"),
       "{id: \"c\\0up\"", "object id 'c\\0up' holds a NUL byte"},
      {"NUL in a behaviour name", export_text(spoon, "[{name: \"lun\\0ch\", goal: a, steps: []}]"),
       "{name: \"lun", "behaviour name 'lun\\0ch' holds a NUL byte"},
      {"NUL in an attribute",
       export_text("  - {id: cup, name: cup, attributes: {\"col\\0our\": red}, skills: []}\n"),
       "{id: cup", "object 'cup': attribute key 'col\\0our' holds a NUL byte"},
  };
  for (const auto& k : cases) {
    const auto file = dir_.write("case.yaml", k.text);
    const auto r = rhr("import --url sqlite:a.sqlite --in " + file.string());
    EXPECT_EQ(r.exit_code, 1) << k.name;
    const auto at = k.text.find(k.find);
    ASSERT_NE(at, std::string::npos) << k.name;
    const std::size_t line_start = k.text.rfind('\n', at) + 1;
    const std::string place = file.string() + ":" + std::to_string(line_of(k.text, at)) + ":" +
                              std::to_string(at - line_start + 1);
    EXPECT_TRUE(has(r.err, place + ": " + k.said)) << k.name << ": want " << place << "\n" << r.err;
    EXPECT_TRUE(has(r.err, "nothing imported")) << k.name;
    EXPECT_EQ(r.err.find('\0'), std::string::npos) << k.name << ": the NUL is shown as \\0";
    EXPECT_FALSE(fs::exists(dir_.path() / "a.sqlite")) << k.name;
  }
}

TEST_F(StoreCli, AnAliasBombIsRefusedQuicklyInLittleMemory) {
  // The attack: a 1.4 MB document once, then 2,000 versions that alias it: about 1.6 MB of
  // file for 2.8 GB of documents.
  std::string versions = version_line(1, "&d \"" + std::string(1400000, 'x') + "\"");
  for (int v = 2; v <= 2000; ++v) versions += version_line(v, "*d");
  const std::string bomb = export_text(
      "  - id: spoon\n    name: spoon\n    attributes: {}\n    skills:\n"
      "      - task: feed\n        versions:\n" +
      versions);
  const auto file = dir_.write("bomb.yaml", bomb);
  ASSERT_LT(bomb.size(), 1700000u);
  // 600 MB of address space for the whole command: a tenth of what the expansion needs.
  const std::string limited = "ulimit -v 600000 && '" RHR_BINARY
                              "' store import --no-validate "
                              "--url sqlite:a.sqlite --in '" +
                              file.string() + "'";
  auto r = shell(limited);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(has(r.err, file.string() + ":")) << r.err;
  EXPECT_TRUE(has(r.err, "expands through its aliases to more than")) << r.err;
  EXPECT_TRUE(has(r.err, "nothing imported")) << r.err;
  EXPECT_FALSE(fs::exists(dir_.path() / "a.sqlite"));

  // Billion laughs: ten lists of ten, nine deep, 10^9 scalars from 500 bytes.
  std::string laughs = "format: rhr-store-export\nformat_version: 1\nl0: &l0 [lol";
  for (int i = 1; i < 10; ++i) laughs += ", lol";
  laughs += "]\n";
  for (int d = 1; d <= 9; ++d) {
    laughs += "l" + std::to_string(d) + ": &l" + std::to_string(d) + " [";
    for (int i = 0; i < 10; ++i) laughs += (i ? ", *l" : "*l") + std::to_string(d - 1);
    laughs += "]\n";
  }
  laughs += "objects: []\nbehaviours: []\n";
  r = shell("ulimit -v 600000 && '" RHR_BINARY "' store import --url sqlite:a.sqlite --in '" +
            dir_.write("laughs.yaml", laughs).string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(has(r.err, "expands through its aliases to more than")) << r.err;

  // An alias inside the collection it names would never end.
  r = rhr("import --url sqlite:a.sqlite --in " +
          dir_.write("loop.yaml",
                     "format: rhr-store-export\nformat_version: 1\n"
                     "objects: &o [*o]\nbehaviours: []\n")
              .string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(has(r.err, "loop.yaml:")) << r.err;
  EXPECT_FALSE(fs::exists(dir_.path() / "a.sqlite"));
}

TEST_F(StoreCli, AnEmptyOrOneByteStoreFileIsRefusedAndLeftUntouched) {
  const std::string good = hand_written().string();
  for (const std::string& content : {std::string(), std::string("x")}) {
    const auto file = dir_.write("short.sqlite", content);
    for (const std::string& command : {std::string("ls --url sqlite:short.sqlite"),
                                       "import --url sqlite:short.sqlite --in " + good}) {
      const auto r = rhr(command);
      EXPECT_EQ(r.exit_code, 1) << command;
      EXPECT_TRUE(has(r.err, "sqlite:" + file.string() + ": not an SQLite database (" +
                                 std::to_string(content.size())))
          << r.err;
      EXPECT_EQ(fs::file_size(file), content.size()) << command << ": left untouched";
      EXPECT_FALSE(fs::exists(file.string() + "-wal")) << command;
    }
  }
  // A missing file is refused, not created (a mistyped path), unless --create asks.
  auto r = rhr("ls --url sqlite:new.sqlite");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "sqlite:new.sqlite: no such store file; give --create")) << r.err;
  EXPECT_FALSE(fs::exists(dir_.path() / "new.sqlite"));
  r = rhr("ls --plugin sqlite --param path=new.sqlite");
  EXPECT_EQ(r.exit_code, 1) << "--plugin alike";
  EXPECT_TRUE(has(r.err, "no such store file")) << r.err;
  EXPECT_FALSE(fs::exists(dir_.path() / "new.sqlite"));
  // Only a path that does not exist is created.
  r = rhr("ls --url sqlite:new.sqlite --create");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(has(r.out, "0 objects")) << r.out;
  EXPECT_GT(fs::file_size(dir_.path() / "new.sqlite"), 0u);
}

// `--plugin NAME --param K=V` reaches any store plugin; the URLs are shorthands for it.
TEST_F(StoreCli, AnyStorePluginIsReachedByNameWithItsParameters) {
  ASSERT_EQ(rhr("import --url sqlite:a.sqlite --in " + hand_written().string()).exit_code, 0);
  const auto by_url = rhr("ls --url sqlite:a.sqlite");
  const auto by_plugin =
      rhr("ls --plugin sqlite --param path=a.sqlite --param busy_timeout_ms=100");
  ASSERT_EQ(by_plugin.exit_code, 0) << by_plugin.err;
  EXPECT_TRUE(has(by_plugin.out, "2 objects")) << by_plugin.out;
  EXPECT_EQ(by_url.out.substr(by_url.out.find('\n')),
            by_plugin.out.substr(by_plugin.out.find('\n')))
      << "the same store by URL and by plugin";
  auto r = rhr("ls --plugin sqlite --param pth=a.sqlite");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(has(r.err, "--param pth: store 'sqlite' has no such parameter (it has path"))
      << r.err;
  r = rhr("ls --plugin sqlite --param path=a.sqlite --param busy_timeout_ms=soon");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(has(r.err, "--param busy_timeout_ms: 'soon' is not an integer")) << r.err;
  r = rhr("ls --plugin sqlite --param path");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(has(r.err, "is not NAME=VALUE")) << r.err;
  r = rhr("ls --plugin no_such_store --param x=1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "no_such_store")) << r.err;
  r = rhr("ls --url memstore:");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(has(r.err, "--plugin NAME")) << "the error says how to reach other stores: " << r.err;
  r = rhr("ls --url sqlite:a.sqlite --param path=b.sqlite");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(has(r.err, "--param is for --plugin")) << r.err;
}

TEST_F(StoreCli, ExportOfADamagedStoreNamesWhatItWouldLeaveOut) {
  ASSERT_EQ(rhr("import --url sqlite:a.sqlite --in " + hand_written().string()).exit_code, 0);
  const auto file = dir_.path() / "a.sqlite";
  // Another program deletes rows, foreign keys off: the object with its skills still
  // there, and a version whose receipt stays.
  sql(file, "DELETE FROM skills WHERE task = 'feed' AND version = 3");
  sql(file,
      "DELETE FROM objects WHERE id = '" + std::string("spoon''); DROP TABLE objects; --") + "'");
  auto r = rhr("export --url sqlite:a.sqlite --out a.yaml");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "sqlite:a.sqlite is damaged: an export would leave out 3 records"))
      << r.err;
  EXPECT_TRUE(has(r.err, "2 skill versions of objects the store no longer has")) << r.err;
  EXPECT_TRUE(has(r.err, "'" + std::string("spoon\\'); DROP TABLE objects; --") +
                             "'/'feed' version 1 (taught by 'alice'"))
      << r.err;
  EXPECT_TRUE(has(r.err, "1 acknowledgements of versions the store does not have")) << r.err;
  EXPECT_TRUE(has(r.err, "/'feed' version 3 received by 'moon_robot'")) << r.err;
  EXPECT_TRUE(has(r.err, "nothing written to a.yaml; --skip-damaged")) << r.err;
  EXPECT_FALSE(fs::exists(dir_.path() / "a.yaml"));
  EXPECT_FALSE(fs::exists(dir_.path() / "a.yaml.tmp"));

  r = rhr("export --skip-damaged --url sqlite:a.sqlite --out a.yaml");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(has(r.out, "1 objects, 0 skill versions, 0 acknowledgements, 1 behaviours")) << r.out;
  EXPECT_TRUE(has(r.err,
                  "warning: sqlite:a.sqlite is damaged: left out 2 skill versions, 1 "
                  "acknowledgements"))
      << r.err;
  EXPECT_TRUE(fs::exists(dir_.path() / "a.yaml"));
}

}  // namespace
