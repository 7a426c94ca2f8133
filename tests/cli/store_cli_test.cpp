// `rhr store` as a user runs it: real processes, real store files (and the PostgreSQL
// server of RHR_TEST_POSTGRES_URL, when there is one), exit codes and output.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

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

class StoreCli : public ::testing::Test {
 protected:
  Result rhr(const std::string& args) {
    const fs::path out = dir_.path() / "stdout", err = dir_.path() / "stderr";
    const std::string cmd = "cd '" + dir_.path().string() +
                            "' && timeout 120 '" RHR_BINARY "' store " + args + " >'" +
                            out.string() + "' 2>'" + err.string() + "'";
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
  EXPECT_TRUE(has(rhr("ls --url sqlite:a.sqlite").out, "0 objects")) << "nothing half-written";

  const auto notes = dir_.write("notes.txt", std::string(4096, 'n'));
  r = rhr("ls --url sqlite:" + notes.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "not an SQLite database")) << r.err;
  EXPECT_EQ(rhr("ls --url mysql://x").exit_code, 2);
  EXPECT_EQ(rhr("ls").exit_code, 2) << "--url is required";
  r = rhr("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(has(r.out, "rhr store export --url URL --out FILE"));
}

}  // namespace
