// Role graphs: parsing, structural checks with file:line:col diagnostics, hostile input,
// and checking components against the in-tree plugins.
#include "rhr/core/graph/graph.hpp"
#include "rhr_test/temp_dir.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "rhr/core/plugin/catalog.hpp"
#include "rhr/core/plugin/loader.hpp"

#ifndef RHR_TEST_PLUGIN_DIR
#error "RHR_TEST_PLUGIN_DIR must name the build tree's plugin directory"
#endif

namespace {

namespace fs = std::filesystem;
using rhr::core::ClockMode;
using rhr::core::Diagnostic;
using rhr::core::Graph;
using rhr::core::GraphError;
using rhr::core::RoleKind;

// ---------------------------------------------------------------------------------------
// Helpers

std::string dump(const std::vector<Diagnostic>& diags) {
  std::string out;
  for (const auto& d : diags) out += "  " + d.str() + "\n";
  return out.empty() ? "  (no diagnostics)\n" : out;
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

// The diagnostics of a graph that must be rejected; a failure when it is accepted or when
// anything but GraphError escapes.
std::vector<Diagnostic> errors_of(const std::string& text, const std::string& file = "g.yaml") {
  try {
    rhr::core::parse_graph_text(text, file);
  } catch (const GraphError& e) {
    EXPECT_FALSE(e.diagnostics().empty()) << "a GraphError must carry diagnostics";
    return e.diagnostics();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw something other than GraphError: " << e.what();
    return {};
  } catch (...) {
    ADD_FAILURE() << "threw something that is not a std::exception";
    return {};
  }
  ADD_FAILURE() << "the graph was accepted:\n" << text.substr(0, 2000);
  return {};
}

// Same for a file.
std::vector<Diagnostic> errors_of_file(const fs::path& file) {
  try {
    rhr::core::parse_graph(file);
  } catch (const GraphError& e) {
    EXPECT_FALSE(e.diagnostics().empty()) << "a GraphError must carry diagnostics";
    return e.diagnostics();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw something other than GraphError: " << e.what();
    return {};
  } catch (...) {
    ADD_FAILURE() << "threw something that is not a std::exception";
    return {};
  }
  ADD_FAILURE() << "the graph file was accepted: " << file;
  return {};
}

// The first diagnostic whose message contains `needle`, or nullptr.
const Diagnostic* find_diag(const std::vector<Diagnostic>& diags, const std::string& needle) {
  for (const auto& d : diags) {
    if (contains(d.message, needle)) return &d;
  }
  return nullptr;
}

// The whole GraphError text of a rejected graph ("" and a failure when accepted).
std::string message_of(const std::string& text) {
  const auto diags = errors_of(text);
  std::string out;
  for (const auto& d : diags) out += d.str() + "\n";
  return out;
}

// A role or link that must exist; a missing one fails the test through the exception.
const rhr::core::RoleSpec& role_of(const Graph& g, const std::string& name) {
  const auto* r = g.role(name);
  if (!r) throw std::runtime_error("the graph has no role '" + name + "'");
  return *r;
}
const rhr::core::LinkSpec& link_of(const Graph& g, const std::string& name) {
  const auto* l = g.link(name);
  if (!l) throw std::runtime_error("the graph has no link '" + name + "'");
  return *l;
}

// Each test's files live in their own temporary directory.
class TempDir : public rhr_test::TempDir {
 public:
  TempDir() : rhr_test::TempDir("rhr_core_graph_test") {}
};

// A minimal valid graph to build variants from.
const char* const kMinimal =
    "rhr: 1\n"
    "links:\n"
    "  earth: { plugin: inproc }\n"
    "roles:\n"
    "  robot:\n"
    "    kind: robot\n"
    "    serves: { rcp: earth }\n"
    "    components:\n"
    "      plant: { plugin: kinematic }\n";

// ---------------------------------------------------------------------------------------
// A valid graph

const char* const kFullGraph =
    "rhr: 1\n"                                                                                 // 1
    "name: demo\n"                                                                             // 2
    "seed: 42\n"                                                                               // 3
    "plugin_paths: [plugins, /opt/rhr/plugins]\n"                                              // 4
    "clock: { mode: wall, step_s: 0.002 }\n"                                                   // 5
    "links:\n"                                                                                 // 6
    "  earth_robot:\n"                                                                         // 7
    "    plugin: inproc\n"                                                                     // 8
    "    address: mars1\n"                                                                     // 9
    "    delay: { one_way_s: 1.3, jitter_s: 0.25, bandwidth_bps: 8000, queue_bytes: 4096 }\n"  // 10
    "  lab: { plugin: inproc }\n"                                                              // 11
    "roles:\n"                                                                                 // 12
    "  robot:\n"                                                                               // 13
    "    kind: robot\n"                                                                        // 14
    "    serves: { rcp: earth_robot }\n"                                                       // 15
    "    components:\n"                                                                        // 16
    "      plant: { plugin: kinematic, rate_hz: 500, params: { speed_scale: 0.5 } }\n"         // 17
    "      eyes: { plugin: camera, kind: perception }\n"                                       // 18
    "  coach:\n"                                                                               // 19
    "    kind: teacher\n"                                                                      // 20
    "    teaches: robot\n"                                                                     // 21
    "  operator:\n"                                                                            // 22
    "    kind: operator\n"                                                                     // 23
    "    connects: { rcp: earth_robot }\n"                                                     // 24
    "    components:\n"                                                                        // 25
    "      console: { plugin: scripted_operator }\n";                                          // 26

TEST(GraphParse, ValidGraphFromFile) {
  TempDir tmp;
  const fs::path file = tmp.write("sub/graph.yaml", kFullGraph);
  const Graph g = rhr::core::parse_graph(file);

  EXPECT_EQ(g.file, file);
  EXPECT_EQ(g.base_dir, tmp.path() / "sub");
  EXPECT_EQ(g.name, "demo");
  EXPECT_EQ(g.seed, 42u);
  EXPECT_EQ(g.clock_mode, ClockMode::Wall);
  EXPECT_DOUBLE_EQ(g.step_s, 0.002);
  ASSERT_EQ(g.plugin_paths.size(), 2u);
  EXPECT_EQ(g.plugin_paths[0], tmp.path() / "sub" / "plugins");
  EXPECT_EQ(g.plugin_paths[1], fs::path("/opt/rhr/plugins"));
  EXPECT_FALSE(g.store.has_value());

  ASSERT_EQ(g.links.size(), 2u);
  EXPECT_EQ(g.links[0].name, "earth_robot");
  EXPECT_EQ(g.links[1].name, "lab");
  const auto* earth = g.link("earth_robot");
  ASSERT_NE(earth, nullptr);
  EXPECT_EQ(earth->address, "mars1");
  EXPECT_EQ(earth->transport.plugin, "inproc");
  EXPECT_EQ(earth->transport.slot_kind, rhr::sdk::Kind::Transport);
  EXPECT_DOUBLE_EQ(earth->delay.one_way_s, 1.3);
  EXPECT_DOUBLE_EQ(earth->delay.jitter_s, 0.25);
  EXPECT_DOUBLE_EQ(earth->delay.bandwidth_bps, 8000);
  EXPECT_DOUBLE_EQ(earth->delay.queue_bytes, 4096);
  EXPECT_TRUE(earth->delay.active());
  EXPECT_EQ(earth->where.line, 7);
  EXPECT_EQ(earth->where.column, 3);
  const auto* lab = g.link("lab");
  ASSERT_NE(lab, nullptr);
  EXPECT_EQ(lab->address, "lab") << "the address defaults to the link's name";
  EXPECT_FALSE(lab->delay.active());
  EXPECT_EQ(lab->where.line, 11);
  EXPECT_EQ(g.link("mars"), nullptr);

  ASSERT_EQ(g.roles.size(), 3u);
  EXPECT_EQ(g.roles[0].name, "robot");
  EXPECT_EQ(g.roles[1].name, "coach");
  EXPECT_EQ(g.roles[2].name, "operator");
  const auto* robot = g.role("robot");
  ASSERT_NE(robot, nullptr);
  EXPECT_EQ(robot->kind, RoleKind::Robot);
  EXPECT_STREQ(rhr::core::to_string(robot->kind), "robot");
  EXPECT_EQ(robot->serves_rcp, "earth_robot");
  EXPECT_EQ(robot->where.line, 13);
  EXPECT_EQ(robot->where.column, 3);
  ASSERT_EQ(robot->components.size(), 2u);
  const auto& plant = robot->components[0];
  EXPECT_EQ(plant.name, "plant");
  EXPECT_EQ(plant.plugin, "kinematic");
  EXPECT_EQ(plant.slot_kind, rhr::sdk::Kind::Plant) << "named after a kind";
  EXPECT_DOUBLE_EQ(plant.rate_hz, 500);
  EXPECT_EQ(plant.path, "roles.robot.components.plant");
  EXPECT_EQ(plant.where.line, 17);
  EXPECT_EQ(plant.where.column, 7);
  ASSERT_EQ(plant.raw_params.size(), 1u);
  EXPECT_EQ(plant.raw_params[0].name, "speed_scale");
  EXPECT_EQ(plant.raw_params[0].text, "0.5");
  const auto& eyes = robot->components[1];
  EXPECT_EQ(eyes.plugin, "camera");
  EXPECT_EQ(eyes.slot_kind, rhr::sdk::Kind::Perception) << "from its kind key";
  EXPECT_LT(eyes.rate_hz, 0) << "no rate_hz: the component's default";

  const auto* coach = g.role("coach");
  ASSERT_NE(coach, nullptr);
  EXPECT_EQ(coach->kind, RoleKind::Teacher);
  EXPECT_EQ(coach->teaches, "robot");
  EXPECT_TRUE(coach->components.empty());
  const auto* op = g.role("operator");
  ASSERT_NE(op, nullptr);
  EXPECT_EQ(op->kind, RoleKind::Operator);
  EXPECT_EQ(op->connects_rcp, "earth_robot");
  ASSERT_EQ(op->components.size(), 1u);
  EXPECT_EQ(op->components[0].slot_kind, rhr::sdk::Kind::Console);
  EXPECT_EQ(g.role("nobody"), nullptr);
}

TEST(GraphParse, DefaultsAndBaseDirOfText) {
  const Graph g = rhr::core::parse_graph_text(kMinimal, "some/dir/g.yaml");
  EXPECT_EQ(g.base_dir, fs::path("some/dir"));
  EXPECT_EQ(g.clock_mode, ClockMode::Simulated);
  EXPECT_DOUBLE_EQ(g.step_s, 0.001);
  EXPECT_EQ(g.seed, 1u);
  EXPECT_TRUE(g.plugin_paths.empty());
  EXPECT_TRUE(g.name.empty());

  const Graph bare = rhr::core::parse_graph_text(kMinimal, "g.yaml");
  EXPECT_EQ(bare.base_dir, fs::path(".")) << "a bare file name resolves against '.'";
}

TEST(GraphParse, StoreIsAStoreSlot) {
  const Graph g = rhr::core::parse_graph_text(
      std::string(kMinimal) + "store: { plugin: sqlite_store, params: { path: x.db } }\n",
      "g.yaml");
  ASSERT_TRUE(g.store.has_value());
  EXPECT_EQ(g.store->plugin, "sqlite_store");
  EXPECT_EQ(g.store->slot_kind, rhr::sdk::Kind::Store);
  EXPECT_EQ(g.store->where.line, 10);
}

// `rhr run GRAPH --set PATH=VALUE`: one file, several deployments (issue 14 §4).
TEST(GraphOverrides, SetValuesAddKeysAndReplaceWholeNodes) {
  const std::string text =
      std::string(kMinimal) + "store: { plugin: sqlite, params: { path: x.db } }\n";
  const Graph g =
      rhr::core::parse_graph_text(text, "g.yaml",
                                  {{"store.plugin", "postgres"},
                                   {"store.params", "{ url: 'postgresql://u@127.0.0.1:5432/rhr' }"},
                                   {"seed", "42"},
                                   {"clock.step_s", "0.002"},
                                   {"report.subtasks", "[{ name: a, from: GOTO }]"}});
  ASSERT_TRUE(g.store.has_value());
  EXPECT_EQ(g.store->plugin, "postgres");
  ASSERT_EQ(g.store->raw_params.size(), 1u) << "the whole params mapping was replaced";
  EXPECT_EQ(g.store->raw_params[0].name, "url");
  EXPECT_EQ(g.store->raw_params[0].text, "postgresql://u@127.0.0.1:5432/rhr");
  EXPECT_EQ(g.seed, 42u);
  EXPECT_DOUBLE_EQ(g.step_s, 0.002) << "'clock' was added as a mapping";
  ASSERT_EQ(g.report.subtasks.size(), 1u);
  EXPECT_EQ(g.report.subtasks[0].to, "GOTO");
  // Later overrides see earlier ones.
  const Graph h = rhr::core::parse_graph_text(
      text, "g.yaml", {{"store.params.path", "a.db"}, {"store.params.path", "b.db"}});
  ASSERT_EQ(h.store->raw_params.size(), 1u);
  EXPECT_EQ(h.store->raw_params[0].text, "b.db");
}

TEST(GraphOverrides, ABadSetIsRefusedNamingTheSet) {
  const auto refused = [](const std::vector<rhr::core::GraphOverride>& sets) {
    try {
      rhr::core::parse_graph_text(kMinimal, "g.yaml", sets);
    } catch (const GraphError& e) {
      return dump(e.diagnostics());
    }
    ADD_FAILURE() << "accepted";
    return std::string();
  };
  EXPECT_TRUE(contains(refused({{"rhr.x", "1"}}),
                       "g.yaml (--set rhr.x): rhr.x: 'rhr' is not a mapping, so it has no 'x'"))
      << refused({{"rhr.x", "1"}});
  EXPECT_TRUE(contains(refused({{"a..b", "1"}}), "keys separated by dots"));
  EXPECT_TRUE(contains(refused({{"name", "[1"}}), "the value is not valid YAML"));
  const std::string unknown = refused({{"clock.speed", "2"}});
  EXPECT_TRUE(contains(unknown, "g.yaml (--set clock.speed): clock.speed: unknown key 'speed'"))
      << unknown;
  EXPECT_TRUE(
      contains(refused({{"seed", "-3"}}), "g.yaml (--set seed): seed: expected a non-negative"));
}

TEST(GraphParse, ExampleHelloGraphParses) {
  const fs::path hello =
      fs::path(__FILE__).parent_path().parent_path().parent_path() / "config/examples/hello.yaml";
  if (!fs::exists(hello)) GTEST_SKIP() << "source tree not found from " << __FILE__;
  const Graph g = rhr::core::parse_graph(hello);
  EXPECT_EQ(g.name, "hello");
  ASSERT_NE(g.role("robot"), nullptr);
  ASSERT_NE(g.role("operator"), nullptr);
  EXPECT_EQ(role_of(g, "operator").connects_rcp, "earth_robot");
  ASSERT_NE(g.link("earth_robot"), nullptr);
}

// ---------------------------------------------------------------------------------------
// Diagnostics

TEST(GraphDiagnostics, StrFormat) {
  Diagnostic d{{"a/b.yaml", 12, 7}, "roles.robot.kind", "unknown role kind 'x'"};
  EXPECT_EQ(d.str(), "a/b.yaml:12:7: roles.robot.kind: unknown role kind 'x'");
  Diagnostic no_path{{"b.yaml", 3, 1}, "", "missing key 'rhr'"};
  EXPECT_EQ(no_path.str(), "b.yaml:3:1: missing key 'rhr'");
  Diagnostic no_line{{"b.yaml", 0, 0}, "", "no such file"};
  EXPECT_EQ(no_line.str(), "b.yaml: no such file");

  GraphError e({d, no_path});
  EXPECT_EQ(std::string(e.what()),
            "a/b.yaml:12:7: roles.robot.kind: unknown role kind 'x'\n"
            "b.yaml:3:1: missing key 'rhr'");
  EXPECT_EQ(e.diagnostics().size(), 2u);
}

// Five independent mistakes: five diagnostics, each at its own place.
TEST(GraphDiagnostics, AllProblemsReportedAtOnce) {
  const std::string text =
      "rhr: 1\n"                                            // 1
      "clock: { mode: simulatd, step_s: 0.001 }\n"          // 2  bad clock mode
      "links:\n"                                            // 3
      "  earth: { plugin: inproc }\n"                       // 4
      "roles:\n"                                            // 5
      "  robot:\n"                                          // 6
      "    kind: robot\n"                                   // 7
      "    serves: { rcp: earth }\n"                        // 8
      "    components:\n"                                   // 9
      "      plant: { plugin: kinematic, rate_hzz: 10 }\n"  // 10 unknown key
      "  helper:\n"                                         // 11
      "    kind: teachr\n"                                  // 12 unknown role kind
      "  operator:\n"                                       // 13
      "    kind: operator\n"                                // 14
      "    connects: { rcp: eart }\n"                       // 15 dangling link
      "  bad-name:\n"                                       // 16 not an identifier
      "    kind: teacher\n";                                // 17
  const auto diags = errors_of(text, "graphs/five.yaml");
  ASSERT_EQ(diags.size(), 5u) << dump(diags);

  std::multiset<int> lines;
  for (const auto& d : diags) {
    lines.insert(d.where.line);
    EXPECT_EQ(d.where.file, "graphs/five.yaml");
  }
  EXPECT_EQ(lines, (std::multiset<int>{2, 10, 12, 15, 16})) << dump(diags);

  const auto* mode = find_diag(diags, "unknown clock mode");
  ASSERT_NE(mode, nullptr) << dump(diags);
  EXPECT_EQ(mode->str(),
            "graphs/five.yaml:2:16: clock.mode: unknown clock mode 'simulatd' (simulated or "
            "wall) (did you mean 'simulated'?)");

  const auto* key = find_diag(diags, "unknown key 'rate_hzz'");
  ASSERT_NE(key, nullptr) << dump(diags);
  EXPECT_EQ(key->str(),
            "graphs/five.yaml:10:35: roles.robot.components.plant.rate_hzz: unknown key "
            "'rate_hzz' (did you mean 'rate_hz'?)");

  const auto* kind = find_diag(diags, "unknown role kind");
  ASSERT_NE(kind, nullptr) << dump(diags);
  EXPECT_EQ(kind->str(),
            "graphs/five.yaml:12:11: roles.helper.kind: unknown role kind 'teachr' (robot, "
            "teacher or operator) (did you mean 'teacher'?)");

  const auto* link = find_diag(diags, "no link named");
  ASSERT_NE(link, nullptr) << dump(diags);
  EXPECT_EQ(link->str(),
            "graphs/five.yaml:15:22: roles.operator.connects.rcp: no link named 'eart' (did you "
            "mean 'earth'?)");

  const auto* name = find_diag(diags, "must be an identifier");
  ASSERT_NE(name, nullptr) << dump(diags);
  EXPECT_EQ(name->where.line, 16);
  EXPECT_EQ(name->where.column, 3);
  EXPECT_EQ(name->path, "roles.bad-name");
  EXPECT_TRUE(contains(name->message, "role name 'bad-name'")) << name->message;

  // what() lists every diagnostic, one per line.
  try {
    rhr::core::parse_graph_text(text, "graphs/five.yaml");
    FAIL() << "accepted";
  } catch (const GraphError& e) {
    const std::string what = e.what();
    EXPECT_EQ(std::count(what.begin(), what.end(), '\n'), 4) << what;
    for (const auto& d : diags) EXPECT_TRUE(contains(what, d.str())) << what;
  }
}

TEST(GraphDiagnostics, UnknownKeyWithSuggestion) {
  const auto diags = errors_of(
      "rhr: 1\n"
      "roles:\n"
      "  robot:\n"
      "    kind: robot\n"
      "    compnents:\n"
      "      plant: { plugin: kinematic }\n");
  const auto* d = find_diag(diags, "unknown key 'compnents'");
  ASSERT_NE(d, nullptr) << dump(diags);
  EXPECT_EQ(d->str(),
            "g.yaml:5:5: roles.robot.compnents: unknown key 'compnents' (did you mean "
            "'components'?)");
  // Without its components the robot has no plant, which is said too.
  ASSERT_EQ(diags.size(), 2u) << dump(diags);
  EXPECT_NE(find_diag(diags, "needs a plant"), nullptr) << dump(diags);
}

TEST(GraphDiagnostics, UnknownTopLevelKeyWithSuggestion) {
  const auto diags = errors_of(std::string(kMinimal) + "seeed: 3\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), "g.yaml:10:1: seeed: unknown key 'seeed' (did you mean 'seed'?)");
}

TEST(GraphDiagnostics, UnknownKeyFarFromEverythingHasNoSuggestion) {
  const auto diags = errors_of(std::string(kMinimal) + "zzzzzzzz: 1\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message, "unknown key 'zzzzzzzz'");
}

TEST(GraphDiagnostics, UnknownRoleKindWithSuggestion) {
  const auto diags = errors_of(
      "rhr: 1\n"
      "roles:\n"
      "  r:\n"
      "    kind: robott\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(),
            "g.yaml:4:11: roles.r.kind: unknown role kind 'robott' (robot, teacher or operator) "
            "(did you mean 'robot'?)");
}

TEST(GraphDiagnostics, MissingRoleKind) {
  const auto diags = errors_of(
      "rhr: 1\n"
      "roles:\n"
      "  r:\n"
      "    teaches: x\n");
  const auto* d = find_diag(diags, "missing key 'kind'");
  ASSERT_NE(d, nullptr) << dump(diags);
  EXPECT_EQ(d->path, "roles.r");
  EXPECT_EQ(d->where.line, 4);
}

TEST(GraphDiagnostics, UnknownComponentKindWithSuggestion) {
  const auto diags = errors_of(
      "rhr: 1\n"
      "roles:\n"
      "  robot:\n"
      "    kind: robot\n"
      "    components:\n"
      "      plant: { plugin: kinematic }\n"
      "      eyes: { plugin: camera, kind: perceptoin }\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(),
            "g.yaml:7:37: roles.robot.components.eyes.kind: unknown kind 'perceptoin' (did you "
            "mean 'perception'?)");
}

TEST(GraphDiagnostics, DuplicateKeys) {
  const auto diags = errors_of(
      "rhr: 1\n"                                              // 1
      "roles:\n"                                              // 2
      "  robot:\n"                                            // 3
      "    kind: robot\n"                                     // 4
      "    components:\n"                                     // 5
      "      plant:\n"                                        // 6
      "        plugin: kinematic\n"                           // 7
      "        params: { speed_scale: 1, speed_scale: 2 }\n"  // 8
      "      plant: { plugin: kinematic }\n"                  // 9
      "  robot:\n"                                            // 10
      "    kind: operator\n");                                // 11
  ASSERT_EQ(diags.size(), 3u) << dump(diags);
  std::vector<std::string> seen;
  for (const auto& d : diags) seen.push_back(d.str());
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(seen, (std::vector<std::string>{
                      "g.yaml:10:3: roles.robot: duplicate key 'robot'",
                      "g.yaml:8:35: roles.robot.components.plant.params.speed_scale: duplicate "
                      "key 'speed_scale'",
                      "g.yaml:9:7: roles.robot.components.plant: duplicate key 'plant'",
                  }))
      << dump(diags);
}

TEST(GraphDiagnostics, DuplicateTopLevelKey) {
  const auto diags = errors_of(std::string(kMinimal) + "rhr: 1\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), "g.yaml:10:1: rhr: duplicate key 'rhr'");
}

TEST(GraphDiagnostics, DanglingServesWithSuggestion) {
  const auto diags = errors_of(
      "rhr: 1\n"
      "links:\n"
      "  earth_robot: { plugin: inproc }\n"
      "roles:\n"
      "  robot:\n"
      "    kind: robot\n"
      "    serves: { rcp: earth_robto }\n"
      "    components:\n"
      "      plant: { plugin: kinematic }\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(),
            "g.yaml:7:20: roles.robot.serves.rcp: no link named 'earth_robto' (did you mean "
            "'earth_robot'?)");
}

TEST(GraphDiagnostics, DanglingLinkWithoutAnyLinks) {
  const auto diags = errors_of(
      "rhr: 1\n"
      "roles:\n"
      "  op:\n"
      "    kind: operator\n"
      "    connects: { rcp: earth }\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message, "no link named 'earth'");
  EXPECT_EQ(diags[0].where.line, 5);
}

TEST(GraphDiagnostics, TeachesMissingOrNonRobotRole) {
  const auto diags = errors_of(
      "rhr: 1\n"                                            // 1
      "roles:\n"                                            // 2
      "  robot:\n"                                          // 3
      "    kind: robot\n"                                   // 4
      "    components: { plant: { plugin: kinematic } }\n"  // 5
      "  coach:\n"                                          // 6
      "    kind: teacher\n"                                 // 7
      "    teaches: robt\n"                                 // 8
      "  helper:\n"                                         // 9
      "    kind: teacher\n"                                 // 10
      "    teaches: op\n"                                   // 11
      "  op:\n"                                             // 12
      "    kind: operator\n");                              // 13
  ASSERT_EQ(diags.size(), 2u) << dump(diags);
  EXPECT_EQ(diags[0].str(),
            "g.yaml:8:14: roles.coach.teaches: no role named 'robt' (did you mean 'robot'?)");
  EXPECT_EQ(diags[1].str(), "g.yaml:11:14: roles.helper.teaches: role 'op' is not a robot");
}

TEST(GraphDiagnostics, OnlyTeachersTeachOnlyOperatorsConnect) {
  const auto diags = errors_of(
      "rhr: 1\n"                                            // 1
      "links: { earth: { plugin: inproc } }\n"              // 2
      "roles:\n"                                            // 3
      "  robot:\n"                                          // 4
      "    kind: robot\n"                                   // 5
      "    serves: { rcp: earth }\n"                        // 6
      "    connects: { rcp: earth }\n"                      // 7
      "    components: { plant: { plugin: kinematic } }\n"  // 8
      "  op:\n"                                             // 9
      "    kind: operator\n"                                // 10
      "    teaches: robot\n"                                // 11
      "    serves: { rcp: earth }\n");                      // 12
  const auto* connects = find_diag(diags, "only an operator role connects");
  ASSERT_NE(connects, nullptr) << dump(diags);
  EXPECT_EQ(connects->path, "roles.robot.connects");
  EXPECT_EQ(connects->where.line, 4);
  const auto* teaches = find_diag(diags, "only a teacher role teaches");
  ASSERT_NE(teaches, nullptr) << dump(diags);
  EXPECT_EQ(teaches->path, "roles.op.teaches");
  const auto* serves = find_diag(diags, "only a robot role serves RCP");
  ASSERT_NE(serves, nullptr) << dump(diags);
  EXPECT_EQ(serves->path, "roles.op.serves");
  EXPECT_EQ(serves->where.line, 9);
}

TEST(GraphDiagnostics, RobotWithoutPlant) {
  const auto diags = errors_of(
      "rhr: 1\n"                                             // 1
      "roles:\n"                                             // 2
      "  robot:\n"                                           // 3
      "    kind: robot\n"                                    // 4
      "    components:\n"                                    // 5
      "      plant: { plugin: camera, kind: perception }\n"  // 6
      "  bare:\n"                                            // 7
      "    kind: robot\n");                                  // 8
  ASSERT_EQ(diags.size(), 2u) << dump(diags);
  EXPECT_EQ(diags[0].str(),
            "g.yaml:3:3: roles.robot.components: a robot role needs a plant (a component named "
            "'plant' or with kind: plant)");
  EXPECT_EQ(diags[1].where.line, 7);
  EXPECT_EQ(diags[1].path, "roles.bare.components");
}

TEST(GraphDiagnostics, OneComponentPerSlot) {
  const auto diags = errors_of(
      "rhr: 1\n"                                            // 1
      "roles:\n"                                            // 2
      "  robot:\n"                                          // 3
      "    kind: robot\n"                                   // 4
      "    components:\n"                                   // 5
      "      plant: { plugin: kinematic }\n"                // 6
      "      body: { plugin: kinematic, kind: plant }\n"    // 7
      "      eyes: { plugin: camera, kind: perception }\n"  // 8
      "      perception: { plugin: camera }\n"              // 9
      "      spare: { plugin: kinematic }\n");              // 10 no slot: allowed
  ASSERT_EQ(diags.size(), 2u) << dump(diags);
  EXPECT_EQ(diags[0].str(),
            "g.yaml:7:7: roles.robot.components.body: the plant slot is filled twice: by "
            "'plant' (line 6) and by 'body'; a role has one component per slot");
  EXPECT_EQ(diags[1].where.line, 9);
  EXPECT_EQ(diags[1].path, "roles.robot.components.perception");
}

TEST(GraphDiagnostics, ASlotTheRoleKindDoesNotHave) {
  const auto diags = errors_of(
      "rhr: 1\n"                                                 // 1
      "roles:\n"                                                 // 2
      "  robot:\n"                                               // 3
      "    kind: robot\n"                                        // 4
      "    components:\n"                                        // 5
      "      plant: { plugin: kinematic }\n"                     // 6
      "      console: { plugin: scripted_operator }\n"           // 7
      "      store: { plugin: sqlite }\n"                        // 8
      "  op:\n"                                                  // 9
      "    kind: operator\n"                                     // 10
      "    components:\n"                                        // 11
      "      legs: { plugin: lipm_walk, kind: locomotion }\n");  // 12
  ASSERT_EQ(diags.size(), 3u) << dump(diags);
  EXPECT_EQ(diags[0].str(),
            "g.yaml:7:7: roles.robot.components.console: a robot role has no console slot "
            "(its slots: plant, perception, locomotion, manipulation, learner)");
  EXPECT_EQ(diags[1].where.line, 8);
  EXPECT_TRUE(contains(diags[1].message, "the store is the graph's own 'store:'"))
      << diags[1].message;
  EXPECT_EQ(diags[2].str(),
            "g.yaml:12:7: roles.op.components.legs: an operator role has no locomotion slot "
            "(its slots: console)");
}

TEST(GraphRoles, EachRoleKindNeedsItsSlots) {
  const Graph g = rhr::core::parse_graph_text(
      "rhr: 1\n"                                             // 1
      "roles:\n"                                             // 2
      "  robot:\n"                                           // 3
      "    kind: robot\n"                                    // 4
      "    components: { plant: { plugin: kinematic } }\n"   // 5
      "  coach:\n"                                           // 6
      "    kind: teacher\n"                                  // 7
      "    components: { learner: { plugin: seds_gmm } }\n"  // 8
      "  tutor:\n"                                           // 9
      "    kind: teacher\n"                                  // 10
      "    teaches: robot\n"                                 // 11
      "    components:\n"                                    // 12
      "      demonstrator: { plugin: scripted_teacher }\n"   // 13
      "      learner: { plugin: seds_gmm }\n"                // 14
      "  op:\n"                                              // 15
      "    kind: operator\n",                                // 16
      "g.yaml");
  std::vector<Diagnostic> diags;
  try {
    rhr::core::check_roles(g);
  } catch (const GraphError& e) {
    diags = e.diagnostics();
  }
  ASSERT_EQ(diags.size(), 3u) << dump(diags);
  EXPECT_EQ(diags[0].str(),
            "g.yaml:6:3: roles.coach.components: a teacher role needs a plant (a component "
            "named 'plant' or with kind: plant), or 'teaches:' naming the robot whose plant "
            "it uses");
  EXPECT_EQ(diags[1].str(),
            "g.yaml:6:3: roles.coach.components: a teacher role needs a demonstrator (a "
            "component named 'demonstrator' or with kind: demonstrator)");
  EXPECT_EQ(diags[2].str(),
            "g.yaml:15:3: roles.op.components: an operator role needs a console (a component "
            "named 'console' or with kind: console)");
  // The tutor teaches a robot of this graph and uses its plant.
  for (const auto& d : diags) EXPECT_NE(d.path, "roles.tutor.components") << d.str();

  EXPECT_TRUE(rhr::core::slots_of(rhr::core::RoleKind::Robot).at(0).required);
  EXPECT_EQ(rhr::core::slots_of(rhr::core::RoleKind::Operator).size(), 1u);
}

TEST(GraphDiagnostics, PlantByKindKey) {
  const Graph g = rhr::core::parse_graph_text(
      "rhr: 1\n"
      "roles:\n"
      "  robot:\n"
      "    kind: robot\n"
      "    components:\n"
      "      body: { plugin: kinematic, kind: plant }\n",
      "g.yaml");
  ASSERT_EQ(g.roles.size(), 1u);
  ASSERT_EQ(g.roles[0].components.size(), 1u);
  EXPECT_EQ(g.roles[0].components[0].slot_kind, rhr::sdk::Kind::Plant);
}

TEST(GraphDiagnostics, TwoRolesServeOneLink) {
  const auto diags = errors_of(
      "rhr: 1\n"                                              // 1
      "links: { earth: { plugin: inproc } }\n"                // 2
      "roles:\n"                                              // 3
      "  r1:\n"                                               // 4
      "    kind: robot\n"                                     // 5
      "    serves: { rcp: earth }\n"                          // 6
      "    components: { plant: { plugin: kinematic } }\n"    // 7
      "  r2:\n"                                               // 8
      "    kind: robot\n"                                     // 9
      "    serves: { rcp: earth }\n"                          // 10
      "    components: { plant: { plugin: kinematic } }\n");  // 11
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(),
            "g.yaml:8:3: roles.r2.serves.rcp: link 'earth' is already served by another role");
}

TEST(GraphDiagnostics, OperatorConnectsToUnservedLink) {
  const auto diags = errors_of(
      "rhr: 1\n"                                            // 1
      "links:\n"                                            // 2
      "  earth: { plugin: inproc }\n"                       // 3
      "  lab: { plugin: inproc }\n"                         // 4
      "roles:\n"                                            // 5
      "  robot:\n"                                          // 6
      "    kind: robot\n"                                   // 7
      "    serves: { rcp: earth }\n"                        // 8
      "    components: { plant: { plugin: kinematic } }\n"  // 9
      "  op:\n"                                             // 10
      "    kind: operator\n"                                // 11
      "    connects: { rcp: lab }\n");                      // 12
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), "g.yaml:10:3: roles.op.connects.rcp: no robot role serves link 'lab'");
}

TEST(GraphDiagnostics, NamesMustBeIdentifiers) {
  const auto diags = errors_of(
      "rhr: 1\n"                                                // 1
      "links:\n"                                                // 2
      "  earth-link: { plugin: inproc }\n"                      // 3
      "roles:\n"                                                // 4
      "  1robot:\n"                                             // 5
      "    kind: robot\n"                                       // 6
      "    serves: { rcp: earth-link }\n"                       // 7
      "    components:\n"                                       // 8
      "      my plant: { plugin: kinematic, kind: plant }\n");  // 9
  ASSERT_EQ(diags.size(), 3u) << dump(diags);
  EXPECT_EQ(diags[0].str(),
            "g.yaml:3:3: links.earth-link: link name 'earth-link' must be an identifier "
            "(letters, digits, '_', at most 64)");
  EXPECT_EQ(diags[1].where.line, 5);
  EXPECT_EQ(diags[1].where.column, 3);
  EXPECT_TRUE(contains(diags[1].message, "role name '1robot'")) << diags[1].message;
  EXPECT_EQ(diags[2].where.line, 9);
  EXPECT_EQ(diags[2].where.column, 7);
  EXPECT_TRUE(contains(diags[2].message, "component name 'my plant'")) << diags[2].message;
}

TEST(GraphDiagnostics, NameLengthLimit) {
  const std::string ok(64, 'a');
  const std::string too_long(65, 'a');
  auto graph_with_role = [](const std::string& role) {
    return "rhr: 1\nroles:\n  " + role + ":\n    kind: operator\n";
  };
  EXPECT_NO_THROW(rhr::core::parse_graph_text(graph_with_role(ok), "g.yaml"));
  const auto diags = errors_of(graph_with_role(too_long));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_TRUE(contains(diags[0].message, "must be an identifier")) << diags[0].message;
}

TEST(GraphDiagnostics, VersionMissing) {
  const std::string text = std::string(kMinimal).substr(std::string("rhr: 1\n").size());
  const auto diags = errors_of(text);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), "g.yaml:1:1: missing key 'rhr' (the graph format version, 1)");
}

TEST(GraphDiagnostics, VersionUnsupported) {
  std::string text = kMinimal;
  text.replace(0, 6, "rhr: 2");
  auto diags = errors_of(text);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), "g.yaml:1:6: rhr: unsupported graph version '2' (this rhr reads 1)");

  text.replace(0, 6, "rhr: [1]");
  diags = errors_of(text);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message, "'rhr' must be a scalar, not a list");
}

TEST(GraphDiagnostics, MissingRoles) {
  auto diags = errors_of("rhr: 1\nname: x\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_TRUE(contains(diags[0].message, "missing key 'roles'")) << dump(diags);
  diags = errors_of("rhr: 1\nroles: {}\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_TRUE(contains(diags[0].message, "at least one role")) << dump(diags);
}

TEST(GraphDiagnostics, BadClock) {
  auto diags = errors_of(std::string(kMinimal) +
                         "clock:\n"        // 10
                         "  mode: fast\n"  // 11
                         "  step_s: 0\n"   // 12
                         "  tick: 1\n");   // 13
  ASSERT_EQ(diags.size(), 3u) << dump(diags);
  const auto* mode = find_diag(diags, "unknown clock mode");
  ASSERT_NE(mode, nullptr) << dump(diags);
  EXPECT_EQ(mode->str(), "g.yaml:11:9: clock.mode: unknown clock mode 'fast' (simulated or wall)");
  const auto* step = find_diag(diags, "outside");
  ASSERT_NE(step, nullptr) << dump(diags);
  EXPECT_EQ(step->str(), "g.yaml:12:11: clock.step_s: value 0 is outside [1e-06, 1]");
  const auto* tick = find_diag(diags, "unknown key 'tick'");
  ASSERT_NE(tick, nullptr) << dump(diags);
  EXPECT_EQ(tick->str(), "g.yaml:13:3: clock.tick: unknown key 'tick'");

  for (const char* bad_step : {"1.5", "-0.001", "1e-7", "nan", "inf"}) {
    SCOPED_TRACE(bad_step);
    diags = errors_of(std::string(kMinimal) + "clock: { step_s: " + bad_step + " }\n");
    ASSERT_EQ(diags.size(), 1u) << dump(diags);
    EXPECT_EQ(diags[0].path, "clock.step_s");
    EXPECT_TRUE(contains(diags[0].message, "is outside [1e-06, 1]")) << diags[0].message;
  }
  diags = errors_of(std::string(kMinimal) + "clock: { step_s: soon }\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message, "expected a number, got 'soon'");

  // The extremes of the range are accepted.
  EXPECT_DOUBLE_EQ(
      rhr::core::parse_graph_text(std::string(kMinimal) + "clock: { step_s: 1 }\n", "g.yaml")
          .step_s,
      1.0);
  EXPECT_DOUBLE_EQ(
      rhr::core::parse_graph_text(std::string(kMinimal) + "clock: { step_s: 1e-6 }\n", "g.yaml")
          .step_s,
      1e-6);
}

TEST(GraphDiagnostics, BadDelays) {
  const auto diags = errors_of(
      "rhr: 1\n"                                                                     // 1
      "links:\n"                                                                     // 2
      "  earth:\n"                                                                   // 3
      "    plugin: inproc\n"                                                         // 4
      "    delay: { one_way_s: -1, jitter_s: soon, bandwidth_bps: 1e13, lag: 1 }\n"  // 5
      "roles:\n"                                                                     // 6
      "  robot:\n"                                                                   // 7
      "    kind: robot\n"                                                            // 8
      "    serves: { rcp: earth }\n"                                                 // 9
      "    components: { plant: { plugin: kinematic } }\n");                         // 10
  ASSERT_EQ(diags.size(), 4u) << dump(diags);
  const auto* one_way = find_diag(diags, "value -1");
  ASSERT_NE(one_way, nullptr) << dump(diags);
  EXPECT_EQ(one_way->str(),
            "g.yaml:5:25: links.earth.delay.one_way_s: value -1 is outside [0, 86400]");
  const auto* jitter = find_diag(diags, "expected a number, got 'soon'");
  ASSERT_NE(jitter, nullptr) << dump(diags);
  EXPECT_EQ(jitter->path, "links.earth.delay.jitter_s");
  const auto* bandwidth = find_diag(diags, "value 1e13 is outside");
  ASSERT_NE(bandwidth, nullptr) << dump(diags);
  EXPECT_EQ(bandwidth->path, "links.earth.delay.bandwidth_bps");
  const auto* lag = find_diag(diags, "unknown key 'lag'");
  ASSERT_NE(lag, nullptr) << dump(diags);
  EXPECT_EQ(lag->path, "links.earth.delay.lag");
  for (const auto& d : diags) EXPECT_EQ(d.where.line, 5) << d.str();
}

TEST(GraphDiagnostics, DelayQueueHoldsAtLeastOneByte) {
  const auto diags = errors_of(
      "rhr: 1\n"
      "links:\n"
      "  earth: { plugin: inproc, delay: { one_way_s: 1, queue_bytes: 0 } }\n"
      "roles:\n"
      "  robot:\n"
      "    kind: robot\n"
      "    serves: { rcp: earth }\n"
      "    components: { plant: { plugin: kinematic } }\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].path, "links.earth.delay.queue_bytes");
  EXPECT_NE(diags[0].message.find("value 0 is outside [1, 1e+12]"), std::string::npos)
      << diags[0].str();
}

// ---------------------------------------------------------------------------------------
// Hostile input: always a GraphError naming the problem, never a crash or another type.

TEST(GraphBadInput, EmptyText) {
  const auto diags = errors_of("");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), "g.yaml: the graph file is empty");
}

TEST(GraphBadInput, WhitespaceOnly) {
  const auto diags = errors_of("  \n\t\n\r\n   ");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message, "the graph file is empty");
}

TEST(GraphBadInput, CommentsOnlyIsNotAMapping) {
  const auto diags = errors_of("# nothing here\n# at all\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_TRUE(contains(diags[0].message, "must be a mapping, not null")) << diags[0].message;
}

TEST(GraphBadInput, EmptyFile) {
  TempDir tmp;
  const auto diags = errors_of_file(tmp.write("empty.yaml", ""));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message, "the graph file is empty");
  EXPECT_EQ(diags[0].where.file, (tmp.path() / "empty.yaml").string());
}

TEST(GraphBadInput, BinaryWithNuls) {
  std::mt19937 rng(1234);
  std::string bytes(4096, '\0');
  for (auto& c : bytes) c = static_cast<char>(rng() & 0xff);
  bytes[100] = '\0';
  const auto diags = errors_of(bytes);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_TRUE(contains(diags[0].message, "not a text file: control byte 0x")) << diags[0].message;

  TempDir tmp;
  const auto from_file = errors_of_file(tmp.write("garbage.bin", bytes));
  ASSERT_EQ(from_file.size(), 1u) << dump(from_file);
  EXPECT_TRUE(contains(from_file[0].message, "not a text file")) << from_file[0].message;
}

TEST(GraphBadInput, ControlByteIsLocated) {
  const auto diags = errors_of(std::string("rhr: 1\nro\x01les: {}\n"));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message, "not a text file: control byte 0x01 at byte 9");
  EXPECT_EQ(diags[0].where.line, 2);

  const auto nul = errors_of(std::string("rhr: 1\n\0roles: {}\n", 18));
  ASSERT_EQ(nul.size(), 1u) << dump(nul);
  EXPECT_EQ(nul[0].message, "not a text file: control byte 0x00 at byte 7");
}

TEST(GraphBadInput, ControlCharsWithoutNuls) {
  std::mt19937 rng(99);
  std::string bytes(4096, 'x');
  for (auto& c : bytes) c = static_cast<char>(1 + rng() % 255);  // never NUL
  bytes[7] = '\x07';
  ASSERT_EQ(bytes.find('\0'), std::string::npos);
  const auto diags = errors_of(bytes);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_TRUE(contains(diags[0].message, "not a text file: control byte 0x")) << diags[0].message;
  EXPECT_FALSE(contains(diags[0].message, "0x00")) << diags[0].message;
}

TEST(GraphBadInput, HighBytesWithoutControlChars) {
  // Not UTF-8 and no control bytes: whatever YAML makes of it, the answer is a GraphError.
  std::mt19937 rng(7);
  for (int round = 0; round < 20; ++round) {
    std::string bytes(512, ' ');
    for (auto& c : bytes) c = static_cast<char>(0x80 + rng() % 0x80);
    if (round % 2) bytes = "rhr: 1\nroles:\n  " + bytes + ": x\n";
    SCOPED_TRACE(round);
    EXPECT_FALSE(errors_of(bytes).empty());
  }
}

TEST(GraphBadInput, NotYaml) {
  const auto diags = errors_of("rhr: 1\nroles: {robot: [\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_TRUE(contains(diags[0].message, "not valid YAML")) << diags[0].message;
  EXPECT_GT(diags[0].where.line, 0);

  const auto tabs = errors_of("rhr: 1\nroles:\n\trobot: x\n");
  ASSERT_FALSE(tabs.empty());
  EXPECT_TRUE(contains(tabs[0].message, "not valid YAML") || contains(tabs[0].message, "mapping"))
      << dump(tabs);
}

std::string big_graph(std::size_t at_least_bytes) {
  std::string text = "rhr: 1\nroles:\n";
  text.reserve(at_least_bytes + 64);
  for (std::size_t i = 0; text.size() < at_least_bytes; ++i) {
    text += "  r" + std::to_string(i) + ":\n    kind: operator\n";
  }
  return text;
}

TEST(GraphBadInput, TooBigText) {
  const std::string text = big_graph(10u << 20);
  const auto diags = errors_of(text);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message,
            "graph is " + std::to_string(text.size()) + " bytes; the limit is 4194304 (4 MiB)");
}

TEST(GraphBadInput, TooBigFile) {
  TempDir tmp;
  const std::string text = big_graph(10u << 20);
  const fs::path file = tmp.write("big.yaml", text);
  const auto diags = errors_of_file(file);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), file.string() + ": graph is " + std::to_string(text.size()) +
                                " bytes; the limit is 4194304 (4 MiB)");
}

TEST(GraphBadInput, ExactlyAtAndJustOverTheLimit) {
  std::string text = kMinimal;
  text += "# " + std::string(rhr::core::kMaxGraphBytes - text.size() - 3, 'x') + "\n";
  ASSERT_EQ(text.size(), rhr::core::kMaxGraphBytes);
  EXPECT_NO_THROW(rhr::core::parse_graph_text(text, "g.yaml")) << "the limit itself is accepted";
  text += "\n";
  const auto diags = errors_of(text);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_TRUE(contains(diags[0].message, "the limit is 4194304")) << diags[0].message;
}

// Nesting deeper than 64 levels is refused where it passes the limit, before yaml-cpp
// (which recursed up to its own guard of 2000 levels, and called that "bad file").
TEST(GraphBadInput, DeepFlowSequences) {
  const auto open = errors_of(std::string(200000, '['));
  ASSERT_EQ(open.size(), 1u) << dump(open);
  EXPECT_EQ(open[0].str(), "g.yaml:1:65: nesting is too deep: more than 64 levels");

  const auto closed = errors_of(std::string(200000, '[') + std::string(200000, ']'));
  ASSERT_EQ(closed.size(), 1u) << dump(closed);
  EXPECT_EQ(closed[0].str(), "g.yaml:1:65: nesting is too deep: more than 64 levels");

  // 64 levels are within the limit (and then a graph error of their own).
  const auto within = errors_of(std::string(64, '[') + std::string(64, ']'));
  ASSERT_EQ(within.size(), 1u) << dump(within);
  EXPECT_TRUE(contains(within[0].message, "must be a mapping")) << within[0].message;
}

TEST(GraphBadInput, DeepFlowMappings) {
  std::string text;
  for (int i = 0; i < 200000; ++i) text += "{a: ";
  text += "1";
  text += std::string(200000, '}');
  const auto diags = errors_of(text);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), "g.yaml:1:" + std::to_string(1 + 64 * 4) +
                                ": nesting is too deep: more than 64 levels");

  // The same inside an otherwise plausible graph.
  std::string inside = std::string(kMinimal) + "name: ";
  for (int i = 0; i < 200000; ++i) inside += "{a: ";
  const auto nested = errors_of(inside);
  ASSERT_EQ(nested.size(), 1u) << dump(nested);
  EXPECT_TRUE(contains(nested[0].message, "nesting is too deep")) << nested[0].message;
  EXPECT_EQ(nested[0].where.line, 10);
  EXPECT_EQ(nested[0].where.column, 7 + 63 * 4);
}

TEST(GraphBadInput, DeepBlockSequences) {
  std::string text;
  for (int i = 0; i < 200000; ++i) text += "- ";
  text += "x\n";
  const auto diags = errors_of(text);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), "g.yaml:1:129: nesting is too deep: more than 64 levels");
}

TEST(GraphBadInput, DeepBlockMappings) {
  // 2500 levels of "a:", each indented one space more, stay under the size limit.
  std::string text;
  for (int i = 0; i < 2500; ++i) text += std::string(static_cast<std::size_t>(i), ' ') + "a:\n";
  ASSERT_LT(text.size(), rhr::core::kMaxGraphBytes);
  const auto diags = errors_of(text);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), "g.yaml:65:65: nesting is too deep: more than 64 levels");
}

TEST(GraphBadInput, AliasesCountAsDeepAsWhatTheyName) {
  // Each anchor names the one before it 10 levels down: 11 levels of text, 70 of tree.
  std::string chain = std::string(kMinimal) + "seed: 1\nclock:\n  a0: &a0 [1]\n";
  for (int i = 1; i <= 7; ++i) {
    chain += "  a" + std::to_string(i) + ": &a" + std::to_string(i) + " [[[[[[[[[[*a" +
             std::to_string(i - 1) + "]]]]]]]]]]\n";
  }
  const auto deep = errors_of(chain);
  ASSERT_EQ(deep.size(), 1u) << dump(deep);
  EXPECT_TRUE(contains(deep[0].message, "with what alias '*a6' names")) << deep[0].message;
  EXPECT_EQ(deep[0].where.line, 19);

  // A component's parameter that contains itself is infinitely deep.
  const std::string line =
      "      console: { plugin: scripted_operator, params: { script: &s [*s] } }\n";
  const auto cycle = errors_of(std::string(kMinimal) + line);
  ASSERT_EQ(cycle.size(), 1u) << dump(cycle);
  EXPECT_EQ(cycle[0].str(), "g.yaml:10:" + std::to_string(line.find('*') + 1) +
                                ": alias '*s' is inside the node it names (a cycle)");
}

TEST(GraphBadInput, WrongTypesEverywhere) {
  const std::string robot_head =
      "rhr: 1\n"
      "roles:\n"
      "  robot:\n"
      "    kind: robot\n";
  struct Case {
    std::string text;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"rhr: 1\nroles: [robot, operator]\n", "'roles' must be a mapping, not a list"},
      {"rhr: 1\nroles: robot\n", "'roles' must be a mapping, not a scalar"},
      {robot_head + "    components: plant\n", "'components' must be a mapping, not a scalar"},
      {robot_head + "    components: [plant]\n", "'components' must be a mapping, not a list"},
      {robot_head + "    components:\n      plant: { plugin: kinematic, params: [1, 2] }\n",
       "'params' must be a mapping, not a list"},
      {robot_head + "    components:\n      plant: { plugin: kinematic, params: fast }\n",
       "'params' must be a mapping, not a scalar"},
      {robot_head + "    components:\n      plant: { plugin: kinematic, rate_hz: fast }\n",
       "expected a number, got 'fast'"},
      {robot_head + "    components:\n      plant: { plugin: kinematic, rate_hz: [1] }\n",
       "the value must be a scalar, not a list"},
      {robot_head + "    components:\n      plant: { plugin: kinematic, rate_hz: 0 }\n",
       "is outside"},
      {robot_head + "    components:\n      plant: kinematic\n",
       "a component must be a mapping, not a scalar"},
      {robot_head + "    components:\n      plant: { plugin: [kinematic] }\n",
       "'plugin' must be a scalar, not a list"},
      {robot_head + "    components:\n      plant: { params: {} }\n", "missing key 'plugin'"},
      {robot_head + "    components:\n      plant: { plugin: kinematic, kind: {a: 1} }\n",
       "'kind' must be a scalar, not a mapping"},
      {robot_head + "    serves: earth\n", "'serves' must be a mapping, not a scalar"},
      {robot_head + "    serves: { rcp: [earth] }\n", "the link name must be a scalar, not a list"},
      {robot_head + "    serves: { rcpp: earth }\n", "unknown key 'rcpp' (did you mean 'rcp'?)"},
      {"rhr: 1\nroles:\n  coach:\n    kind: teacher\n    teaches: [robot]\n",
       "'teaches' must be a scalar, not a list"},
      {"rhr: 1\nroles:\n  robot: yes\n", "a role must be a mapping, not a scalar"},
      {"rhr: 1\nroles:\n  robot: [kind, robot]\n", "a role must be a mapping, not a list"},
      {"rhr: 1\nroles:\n  robot:\n", "a role must be a mapping, not null"},
      {"rhr: 1\nroles:\n  robot:\n    kind: [robot]\n", "'kind' must be a scalar, not a list"},
      {std::string(kMinimal) + "links2: 1\n", "unknown key 'links2'"},
      {"rhr: 1\nlinks: earth\nroles:\n  op:\n    kind: operator\n",
       "'links' must be a mapping, not a scalar"},
      {"rhr: 1\nlinks: { earth: inproc }\nroles:\n  op:\n    kind: operator\n",
       "a link must be a mapping, not a scalar"},
      {"rhr: 1\nlinks: { earth: { plugin: inproc, address: [a] } }\nroles:\n  op:\n    kind: "
       "operator\n",
       "'address' must be a scalar, not a list"},
      {"rhr: 1\nlinks: { earth: { plugin: inproc, delay: 5 } }\nroles:\n  op:\n    kind: "
       "operator\n",
       "'delay' must be a mapping, not a scalar"},
      {std::string(kMinimal) + "clock: [wall]\n", "'clock' must be a mapping, not a list"},
      {std::string(kMinimal) + "clock: { mode: [wall] }\n", "'mode' must be a scalar, not a list"},
      {std::string(kMinimal) + "plugin_paths: plugins\n", "must be a list of directories"},
      {std::string(kMinimal) + "plugin_paths: [[a]]\n", "a path must be a scalar, not a list"},
      {std::string(kMinimal) + "seed: -3\n", "expected a non-negative integer"},
      {std::string(kMinimal) + "seed: lots\n", "expected a non-negative integer"},
      {std::string(kMinimal) + "seed: 1.5\n", "expected a non-negative integer"},
      {std::string(kMinimal) + "seed: [1]\n", "'seed' must be a scalar, not a list"},
      {std::string(kMinimal) + "name: {a: 1}\n", "'name' must be a scalar, not a mapping"},
      {std::string(kMinimal) + "store: sqlite\n", "a component must be a mapping, not a scalar"},
      {std::string(kMinimal) + "? [a, b]\n: 1\n", "keys must be plain names, not a list"},
      {"[1, 2]\n", "a role graph must be a mapping, not a list"},
      {"just a scalar\n", "a role graph must be a mapping, not a scalar"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const auto diags = errors_of(c.text);
    EXPECT_NE(find_diag(diags, c.message), nullptr) << "expected '" << c.message << "' among:\n"
                                                    << dump(diags);
    for (const auto& d : diags) EXPECT_GT(d.where.line, 0) << d.str();
  }
}

TEST(GraphBadInput, MessageOfWrongTypeNamesThePlace) {
  const std::string msg = message_of(
      "rhr: 1\n"
      "roles:\n"
      "  robot:\n"
      "    kind: robot\n"
      "    components:\n"
      "      plant: { plugin: kinematic, params: [1, 2] }\n");
  EXPECT_TRUE(contains(msg,
                       "g.yaml:6:43: roles.robot.components.plant.params: 'params' must be "
                       "a mapping, not a list"))
      << msg;
}

TEST(GraphBadInput, NonexistentFile) {
  TempDir tmp;
  const fs::path missing = tmp.path() / "nope.yaml";
  const auto diags = errors_of_file(missing);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), missing.string() + ": no such file");
}

TEST(GraphBadInput, DirectoryAsFile) {
  TempDir tmp;
  fs::create_directories(tmp.path() / "dir.yaml");
  const auto diags = errors_of_file(tmp.path() / "dir.yaml");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), (tmp.path() / "dir.yaml").string() + ": not a regular file");
}

TEST(GraphBadInput, ErrorsInFileNameTheFile) {
  TempDir tmp;
  const fs::path file = tmp.write("bad.yaml", "rhr: 1\nroles:\n  r:\n    kind: robott\n");
  const auto diags = errors_of_file(file);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(), file.string() +
                                ":4:11: roles.r.kind: unknown role kind 'robott' (robot, teacher "
                                "or operator) (did you mean 'robot'?)");
}

// ---------------------------------------------------------------------------------------
// check_components against the in-tree plugins

class CheckComponents : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    rhr::core::SearchPath p;
    p.add(RHR_TEST_PLUGIN_DIR, "test");
    loader_ = std::make_unique<rhr::core::PluginLoader>(rhr::core::PluginCatalog::discover(p));
  }
  static void TearDownTestSuite() { loader_.reset(); }

  void SetUp() override {
    const auto names = loader_->catalog().names();
    for (const char* n : {"inproc", "kinematic", "scripted_operator"}) {
      ASSERT_TRUE(std::find(names.begin(), names.end(), n) != names.end())
          << "plugin '" << n << "' not found in " << RHR_TEST_PLUGIN_DIR;
    }
  }

  static Graph parse(const std::string& text) {
    return rhr::core::parse_graph_text(text, "g.yaml");
  }

  // The diagnostics of a graph that parses but whose components are wrong.
  static std::vector<Diagnostic> component_errors(const std::string& text) {
    Graph g;
    try {
      g = parse(text);
    } catch (const GraphError& e) {
      ADD_FAILURE() << "the graph itself is rejected:\n" << e.what();
      return {};
    }
    try {
      rhr::core::check_components(g, *loader_);
    } catch (const GraphError& e) {
      return e.diagnostics();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "check_components threw something other than GraphError: " << e.what();
      return {};
    }
    ADD_FAILURE() << "check_components accepted:\n" << text;
    return {};
  }

  static std::unique_ptr<rhr::core::PluginLoader> loader_;
};

std::unique_ptr<rhr::core::PluginLoader> CheckComponents::loader_;

// A graph with one robot whose plant is `plant_line` (the text after "plant: ").
std::string robot_graph(const std::string& plant_value, const std::string& extra = "") {
  return "rhr: 1\n"                       // 1
         "links:\n"                       // 2
         "  earth: { plugin: inproc }\n"  // 3
         "roles:\n"                       // 4
         "  robot:\n"                     // 5
         "    kind: robot\n"              // 6
         "    serves: { rcp: earth }\n"   // 7
         "    components:\n"              // 8
         "      plant: " +
         plant_value + "\n" +  // 9
         extra;
}

TEST_F(CheckComponents, ValidGraphPassesAndFillsDefaults) {
  Graph g = parse(robot_graph("{ plugin: kinematic }",
                              "  operator:\n"
                              "    kind: operator\n"
                              "    connects: { rcp: earth }\n"
                              "    components:\n"
                              "      console:\n"
                              "        plugin: scripted_operator\n"
                              "        params: { script: [CONNECT me, DISCONNECT] }\n"));
  ASSERT_NO_THROW(rhr::core::check_components(g, *loader_));

  const auto& plant = role_of(g, "robot").components.at(0);
  EXPECT_EQ(plant.kind, rhr::sdk::Kind::Plant);
  ASSERT_TRUE(plant.params.has("speed_scale"));
  EXPECT_DOUBLE_EQ(plant.params.get_double("speed_scale"), 1.0);
  EXPECT_EQ(plant.params.get_string("model"), "hoap3/hoap3.urdf");
  EXPECT_TRUE(plant.params.get_vector("initial").empty());

  const auto& link = link_of(g, "earth").transport;
  EXPECT_EQ(link.kind, rhr::sdk::Kind::Transport);
  EXPECT_EQ(link.params.get_int("capacity_messages"), 4096);

  const auto& console = role_of(g, "operator").components.at(0);
  EXPECT_EQ(console.kind, rhr::sdk::Kind::Console);
  EXPECT_EQ(console.params.get_strings("script"),
            (std::vector<std::string>{"CONNECT me", "DISCONNECT"}));
  EXPECT_TRUE(console.params.get_bool("wait_for_reply"));
  EXPECT_DOUBLE_EQ(console.params.get_double("reply_timeout_s"), 60);
}

TEST_F(CheckComponents, GivenParamsAreKeptAndIntegersWidened) {
  Graph g =
      parse(robot_graph("{ plugin: kinematic, params: { speed_scale: 2, initial: [0.1, -0.2] } }"));
  ASSERT_NO_THROW(rhr::core::check_components(g, *loader_));
  const auto& params = role_of(g, "robot").components.at(0).params;
  EXPECT_TRUE(std::holds_alternative<double>(params.value("speed_scale")))
      << "an integer literal for a double parameter is stored as a double";
  EXPECT_DOUBLE_EQ(params.get_double("speed_scale"), 2.0);
  EXPECT_EQ(params.get_vector("initial"), (std::vector<double>{0.1, -0.2}));
}

TEST_F(CheckComponents, ExampleHelloGraphChecks) {
  const fs::path hello =
      fs::path(__FILE__).parent_path().parent_path().parent_path() / "config/examples/hello.yaml";
  if (!fs::exists(hello)) GTEST_SKIP() << "source tree not found from " << __FILE__;
  Graph g = rhr::core::parse_graph(hello);
  ASSERT_NO_THROW(rhr::core::check_components(g, *loader_));
  EXPECT_EQ(role_of(g, "operator").components.at(0).params.get_strings("script").size(), 9u);
}

TEST_F(CheckComponents, UnknownPluginWithSuggestion) {
  const auto diags = component_errors(robot_graph("{ plugin: kinematc }"));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].where.line, 9);
  EXPECT_EQ(diags[0].where.column, 24) << "points at the plugin name";
  EXPECT_EQ(diags[0].path, "roles.robot.components.plant.plugin");
  EXPECT_TRUE(contains(diags[0].message,
                       "unknown plugin 'kinematc' (did you mean 'kinematic'?) (searched: "))
      << diags[0].message;
  EXPECT_TRUE(contains(diags[0].message, RHR_TEST_PLUGIN_DIR)) << diags[0].message;
}

TEST_F(CheckComponents, UnknownPluginFarFromEverything) {
  const auto diags = component_errors(robot_graph("{ plugin: zzzzzzzzzzzz }"));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_TRUE(contains(diags[0].message, "unknown plugin 'zzzzzzzzzzzz' (searched: "))
      << diags[0].message;
}

TEST_F(CheckComponents, PluginOfWrongKindForSlot) {
  auto diags = component_errors(robot_graph("{ plugin: inproc }"));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(),
            "g.yaml:9:24: roles.robot.components.plant.plugin: plugin 'inproc' is a transport; "
            "this slot needs a plant");

  std::string text = robot_graph("{ plugin: kinematic }");
  text.replace(text.find("earth: { plugin: inproc }"), 25, "earth: { plugin: kinematic }");
  diags = component_errors(text);
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].str(),
            "g.yaml:3:20: links.earth.plugin: plugin 'kinematic' is a plant; this slot needs a "
            "transport");

  diags = component_errors(robot_graph("{ plugin: kinematic }",
                                       "      eyes: { plugin: kinematic, kind: perception }\n"));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].where.line, 10);
  EXPECT_TRUE(contains(diags[0].message, "is a plant; this slot needs a perception"))
      << diags[0].message;
}

TEST_F(CheckComponents, UnknownParameterWithSuggestion) {
  const auto diags =
      component_errors(robot_graph("{ plugin: kinematic, params: { speed_scal: 0.5 } }"));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].where.line, 9);
  EXPECT_EQ(diags[0].path, "roles.robot.components.plant.params.speed_scal");
  EXPECT_EQ(diags[0].message,
            "unknown parameter 'speed_scal' of plugin 'kinematic' (did you mean 'speed_scale'?)");
}

TEST_F(CheckComponents, MistypedParameters) {
  auto diags =
      component_errors(robot_graph("{ plugin: kinematic, params: { speed_scale: fast } }"));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].path, "roles.robot.components.plant.params.speed_scale");
  EXPECT_EQ(diags[0].message, "expected a number, got a scalar 'fast'");

  diags = component_errors(robot_graph("{ plugin: kinematic, params: { initial: 3 } }"));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message, "expected a list of numbers, got a scalar '3'");

  diags = component_errors(robot_graph("{ plugin: kinematic, params: { initial: [0, up] } }"));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message, "element 1: expected a number");

  diags = component_errors(robot_graph("{ plugin: kinematic, params: { model: [a, b] } }"));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message, "expected a string, got a list");

  diags = component_errors(robot_graph("{ plugin: kinematic }",
                                       "  operator:\n"
                                       "    kind: operator\n"
                                       "    connects: { rcp: earth }\n"
                                       "    components:\n"
                                       "      console: { plugin: scripted_operator, params: { "
                                       "script: 5, wait_for_reply: yes } }\n"));
  ASSERT_EQ(diags.size(), 2u) << dump(diags);
  const auto* script = find_diag(diags, "list of strings");
  ASSERT_NE(script, nullptr) << dump(diags);
  EXPECT_EQ(script->message, "expected a list of strings, got a scalar '5'");
  EXPECT_EQ(script->path, "roles.operator.components.console.params.script");
  EXPECT_EQ(script->where.line, 14);
  const auto* wait = find_diag(diags, "true or false");
  ASSERT_NE(wait, nullptr) << dump(diags);
  EXPECT_EQ(wait->message, "expected true or false, got a scalar 'yes'");

  diags = component_errors(
      "rhr: 1\n"
      "links:\n"
      "  earth: { plugin: inproc, params: { capacity_messages: 1.5 } }\n"
      "roles:\n"
      "  op:\n"
      "    kind: operator\n");
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message, "expected an integer, got a scalar '1.5'");
  EXPECT_EQ(diags[0].where.line, 3);
}

TEST_F(CheckComponents, OutOfRangeParameter) {
  auto diags = component_errors(robot_graph("{ plugin: kinematic, params: { speed_scale: 100 } }"));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].path, "roles.robot.components.plant.params.speed_scale");
  EXPECT_EQ(diags[0].message, "value 100 is outside [0.001, 10]");
  EXPECT_EQ(diags[0].where.line, 9);

  diags = component_errors(robot_graph("{ plugin: kinematic, params: { speed_scale: 0 } }"));
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].message, "value 0 is outside [0.001, 10]");

  // Inclusive bounds.
  Graph g = parse(robot_graph("{ plugin: kinematic, params: { speed_scale: 10 } }"));
  EXPECT_NO_THROW(rhr::core::check_components(g, *loader_));
}

TEST_F(CheckComponents, RateFasterThanClock) {
  const auto diags = component_errors(
      "rhr: 1\n"                                               // 1
      "clock: { step_s: 0.01 }\n"                              // 2
      "roles:\n"                                               // 3
      "  robot:\n"                                             // 4
      "    kind: robot\n"                                      // 5
      "    components:\n"                                      // 6
      "      plant: { plugin: kinematic, rate_hz: 1000 }\n");  // 7
  ASSERT_EQ(diags.size(), 1u) << dump(diags);
  EXPECT_EQ(diags[0].path, "roles.robot.components.plant.rate_hz");
  EXPECT_EQ(diags[0].where.line, 7);
  EXPECT_EQ(diags[0].where.column, 7);
  EXPECT_TRUE(contains(diags[0].message, "faster than the clock step")) << diags[0].message;
  EXPECT_TRUE(contains(diags[0].message, "1000")) << diags[0].message;

  // Exactly the clock rate is fine.
  Graph g = parse(
      "rhr: 1\n"
      "clock: { step_s: 0.01 }\n"
      "roles:\n"
      "  robot:\n"
      "    kind: robot\n"
      "    components:\n"
      "      plant: { plugin: kinematic, rate_hz: 100 }\n");
  EXPECT_NO_THROW(rhr::core::check_components(g, *loader_));
}

TEST_F(CheckComponents, SeveralProblemsTogether) {
  const auto diags = component_errors(
      "rhr: 1\n"                                                               // 1
      "links:\n"                                                               // 2
      "  earth: { plugin: inproc, params: { capacity_mesages: 10 } }\n"        // 3
      "roles:\n"                                                               // 4
      "  robot:\n"                                                             // 5
      "    kind: robot\n"                                                      // 6
      "    serves: { rcp: earth }\n"                                           // 7
      "    components:\n"                                                      // 8
      "      plant:\n"                                                         // 9
      "        plugin: kinematic\n"                                            // 10
      "        params:\n"                                                      // 11
      "          speed_scale: fast\n"                                          // 12
      "          initial: 3\n"                                                 // 13
      "          speed_scal: 2\n"                                              // 14
      "  operator:\n"                                                          // 15
      "    kind: operator\n"                                                   // 16
      "    connects: { rcp: earth }\n"                                         // 17
      "    components:\n"                                                      // 18
      "      console: { plugin: scripted_operator, params: { script: 5 } }\n"  // 19
      "      helper: { plugin: kinematc }\n");                                 // 20
  ASSERT_EQ(diags.size(), 6u) << dump(diags);
  struct Expect {
    const char* needle;
    int line;
    const char* path;
  };
  const Expect expected[] = {
      {"unknown parameter 'capacity_mesages' of plugin 'inproc' (did you mean "
       "'capacity_messages'?)",
       3, "links.earth.params.capacity_mesages"},
      {"expected a number, got a scalar 'fast'", 12,
       "roles.robot.components.plant.params.speed_scale"},
      {"expected a list of numbers, got a scalar '3'", 13,
       "roles.robot.components.plant.params.initial"},
      {"unknown parameter 'speed_scal'", 14, "roles.robot.components.plant.params.speed_scal"},
      {"expected a list of strings, got a scalar '5'", 19,
       "roles.operator.components.console.params.script"},
      {"unknown plugin 'kinematc' (did you mean 'kinematic'?)", 20,
       "roles.operator.components.helper.plugin"},
  };
  for (const auto& e : expected) {
    SCOPED_TRACE(e.needle);
    const auto* d = find_diag(diags, e.needle);
    ASSERT_NE(d, nullptr) << dump(diags);
    EXPECT_EQ(d->where.line, e.line) << d->str();
    EXPECT_EQ(d->path, e.path) << d->str();
    EXPECT_EQ(d->where.file, "g.yaml");
  }
}

// ---------------------------------------------------------------------------------------
// How a robot serves RCP: limits, runtime parameters and their bounds, the liveness rule

TEST(GraphServing, LimitsRuntimeBoundsAndLivenessAreRead) {
  const Graph g = rhr::core::parse_graph_text(
      "rhr: 1\n"
      "links:\n"
      "  earth: { plugin: inproc, liveness_s: 2.5 }\n"
      "roles:\n"
      "  robot:\n"
      "    kind: robot\n"
      "    components:\n"
      "      plant: { plugin: kinematic }\n"
      "    serves:\n"
      "      rcp: earth\n"
      "      limits: { max_sessions: 64, logins_per_source: 1, backoff_s: 0.5,\n"
      "                idle_timeout_s: 0 }\n"
      "      runtime:\n"
      "        watchdog_s: { value: 1, min: 0.2, max: 2 }\n"
      "        head_speed: { value: 30, max: 90 }\n"
      "        login_timeout_s: 5\n",
      "g.yaml");
  const auto& rcp = g.role("robot")->rcp;
  EXPECT_EQ(g.link("earth")->liveness_s, 2.5);
  EXPECT_EQ(rcp.max_sessions, 64u);
  EXPECT_EQ(rcp.reserved_sessions, 4u) << "max_sessions / 16";
  EXPECT_EQ(rcp.pending_sessions, 16u) << "max_sessions / 4";
  EXPECT_EQ(rcp.sessions_per_source, 16u);
  EXPECT_EQ(rcp.logins_per_source, 1u);
  EXPECT_EQ(rcp.pending_logins, 16u);
  EXPECT_EQ(rcp.backoff_s, 0.5);
  EXPECT_EQ(rcp.backoff_max_s, 60);
  EXPECT_EQ(rcp.idle_timeout_s, 0);
  EXPECT_EQ(rcp.watchdog_s.value, 1);
  EXPECT_EQ(rcp.watchdog_s.min, 0.2);
  EXPECT_EQ(rcp.watchdog_s.max, 2);
  EXPECT_EQ(rcp.head_speed.value, 30);
  EXPECT_EQ(rcp.head_speed.max, 90);
  EXPECT_EQ(rcp.login_timeout_s.value, 5);
  EXPECT_EQ(rcp.login_timeout_s.max, 300);

  // Without them: the defaults of docs/rcp.md, no liveness rule.
  const Graph plain = rhr::core::parse_graph_text(kMinimal, "g.yaml");
  const auto& d = plain.roles.front().rcp;
  EXPECT_EQ(d.max_sessions, 256u);
  EXPECT_EQ(d.reserved_sessions, 16u);
  EXPECT_EQ(d.pending_sessions, 64u);
  EXPECT_EQ(d.watchdog_s.value, 0.5);
  EXPECT_EQ(d.watchdog_s.max, 5);
  for (const auto& l : plain.links) EXPECT_EQ(l.liveness_s, 0);
}

TEST(GraphServing, BadLimitsAndBoundsAreNamedWhereTheyAre) {
  const auto diags = errors_of(
      "rhr: 1\n"                                        // 1
      "links:\n"                                        // 2
      "  earth: { plugin: inproc, liveness_s: -1 }\n"   // 3
      "roles:\n"                                        // 4
      "  robot:\n"                                      // 5
      "    kind: robot\n"                               // 6
      "    components:\n"                               // 7
      "      plant: { plugin: kinematic }\n"            // 8
      "    serves:\n"                                   // 9
      "      rcp: earth\n"                              // 10
      "      limits:\n"                                 // 11
      "        max_sessions: 8\n"                       // 12
      "        reserved_sessions: 8\n"                  // 13
      "        held_lines: lots\n"                      // 14
      "        logins_per_source: 2.5\n"                // 15
      "        backoff_s: 10\n"                         // 16
      "        backoff_max_s: 5\n"                      // 17
      "        max_session: 3\n"                        // 18
      "      runtime:\n"                                // 19
      "        watchdog_s: { value: 9, max: 2 }\n"      // 20
      "        head_speed: { max: 60 }\n"               // 21
      "        login_timeout_s: { min: 10, max: 1 }\n"  // 22
      "        warp: 9\n");                             // 23
  struct Expect {
    const char* message;
    int line, column;
    const char* path;
  };
  const Expect expected[] = {
      {"value -1 is outside [0, 86400]", 3, 40, "links.earth.liveness_s"},
      {"reserved_sessions 8 must be below max_sessions (8)", 13, 28,
       "roles.robot.serves.limits.reserved_sessions"},
      {"expected a whole number, got 'lots'", 14, 21, "roles.robot.serves.limits.held_lines"},
      {"expected a whole number, got '2.5'", 15, 28, "roles.robot.serves.limits.logins_per_source"},
      {"backoff_max_s (5 s) must be at least backoff_s (10 s)", 17, 24,
       "roles.robot.serves.limits.backoff_max_s"},
      {"unknown key 'max_session' (did you mean 'max_sessions'?)", 18, 9,
       "roles.robot.serves.limits.max_session"},
      {"value 9 is outside [0.001, 2]", 20, 30, "roles.robot.serves.runtime.watchdog_s"},
      {"the default value 0 (the joints' own limits) is not bounded by max 60; give a speed "
       "within the bounds",
       21, 21, "roles.robot.serves.runtime.head_speed"},
      {"min 10 is above max 1", 22, 26, "roles.robot.serves.runtime.login_timeout_s"},
      {"unknown key 'warp'", 23, 9, "roles.robot.serves.runtime.warp"},
  };
  EXPECT_EQ(diags.size(), std::size(expected)) << dump(diags);
  for (const auto& e : expected) {
    SCOPED_TRACE(e.message);
    const auto* d = find_diag(diags, e.message);
    ASSERT_NE(d, nullptr) << dump(diags);
    EXPECT_EQ(d->where.line, e.line) << d->str();
    EXPECT_EQ(d->where.column, e.column) << d->str();
    EXPECT_EQ(d->path, e.path) << d->str();
  }
}

// ---------------------------------------------------------------------------------------
// validate_components: what the parameters name, checked by the plugins' own hooks

class ValidateComponents : public CheckComponents {
 protected:
  // The graph's problems once its components pass check_components, or none.
  std::vector<Diagnostic> validation_errors(const std::string& text,
                                            const std::string& only_role = "") {
    Graph g = rhr::core::parse_graph_text(text, tmp_.path() / "g.yaml");
    rhr::core::check_components(g, *loader_);
    try {
      rhr::core::validate_components(g, *loader_, only_role);
    } catch (const GraphError& e) {
      return e.diagnostics();
    }
    return {};
  }
  rhr_test::TempDir tmp_;
};

TEST_F(ValidateComponents, AModelThatCannotBeReadIsReportedAtItsParameter) {
  auto d = validation_errors(robot_graph("{ plugin: kinematic, params: { model: no/such.urdf } }"));
  ASSERT_EQ(d.size(), 1u) << dump(d);
  EXPECT_EQ(d[0].path, "roles.robot.components.plant.params.model");
  EXPECT_EQ(d[0].where.line, 9);
  EXPECT_EQ(d[0].where.column, 52);
  EXPECT_TRUE(contains(d[0].message, "cannot find 'no/such.urdf'; tried:")) << d[0].message;

  d = validation_errors(robot_graph("{ plugin: kinematic, params: { model: /dev/zero } }"));
  ASSERT_EQ(d.size(), 1u) << dump(d);
  EXPECT_EQ(d[0].str(), (tmp_.path() / "g.yaml").string() +
                            ":9:52: roles.robot.components.plant.params.model: /dev/zero: not a "
                            "regular file (a character device)");

  // The model parses, but `initial` does not fit it: configure() would refuse it.
  d = validation_errors(robot_graph("{ plugin: kinematic, params: { initial: [1, 2] } }"));
  ASSERT_EQ(d.size(), 1u) << dump(d);
  EXPECT_EQ(d[0].path, "roles.robot.components.plant.params.initial");
  EXPECT_TRUE(contains(d[0].message, "'initial' has 2 angles; the model has 28 joints"))
      << d[0].message;
  EXPECT_TRUE(validation_errors(robot_graph("{ plugin: kinematic }")).empty());
}

TEST_F(ValidateComponents, AUsersFileIsReadAsRunWouldAndAFifoIsNotWaitedOn) {
  const std::string users_graph =
      "rhr: 1\n"
      "links:\n"
      "  earth: { plugin: inproc }\n"
      "roles:\n"
      "  robot:\n"
      "    kind: robot\n"
      "    serves: { rcp: earth, users: users.yaml }\n"
      "    components: { plant: { plugin: kinematic } }\n"
      "  op:\n"
      "    kind: operator\n"
      "    connects: { rcp: earth }\n"
      "    components:\n"
      "      console: { plugin: scripted_operator }\n";
  auto d = validation_errors(users_graph);
  ASSERT_EQ(d.size(), 1u) << dump(d);
  EXPECT_EQ(d[0].str(), (tmp_.path() / "g.yaml").string() + ":7:34: roles.robot.serves.users: " +
                            (tmp_.path() / "users.yaml").string() + ": no such file");
  ASSERT_EQ(::mkfifo((tmp_.path() / "users.yaml").c_str(), 0600), 0);
  d = validation_errors(users_graph);
  ASSERT_EQ(d.size(), 1u) << dump(d);
  EXPECT_TRUE(contains(d[0].message, "users.yaml: not a regular file (a FIFO)")) << d[0].message;
  fs::remove(tmp_.path() / "users.yaml");
  tmp_.write("users.yaml", "profiles: { operator: operator }\nusers:\n  a: { hash: x }\n");
  d = validation_errors(users_graph);
  ASSERT_EQ(d.size(), 1u) << dump(d);
  EXPECT_EQ(d[0].path, "roles.robot.serves.users");
  EXPECT_TRUE(contains(d[0].message, "users.a.hash: not a crypto_pwhash_str line")) << d[0].message;
  // The operator's process does not read the robot's users file.
  EXPECT_TRUE(validation_errors(users_graph, "op").empty());
}

}  // namespace
