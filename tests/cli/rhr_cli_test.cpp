// The `rhr` command as a user runs it: real processes, real files, exit codes and output.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>
#include <utility>
#include <vector>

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

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rhr_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `rhr ARGS` in the test's directory, with a time limit so nothing can hang.
  Result rhr(const std::string& args, int timeout_s = 60) {
    const fs::path out = dir_ / "stdout", err = dir_ / "stderr";
    const std::string cmd = "cd '" + dir_.string() + "' && timeout " + std::to_string(timeout_s) +
                            " '" RHR_BINARY "' " + args + " >'" + out.string() + "' 2>'" +
                            err.string() + "'";
    int status = std::system(cmd.c_str());
    Result r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }

  fs::path write(const std::string& name, const std::string& text) {
    fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

  fs::path dir_;
};

const std::string kHello = RHR_SOURCE_DIR "/config/examples/hello.yaml";

bool has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

TEST_F(Cli, VersionAndHelp) {
  auto v = rhr("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_TRUE(has(v.out, "rhr 0.1.0 (SDK 1.1.0)")) << v.out;
  for (const char* cmd : {"run", "validate", "plugins", "describe"}) {
    auto h = rhr(std::string(cmd) + " --help");
    EXPECT_EQ(h.exit_code, 0) << cmd;
    EXPECT_TRUE(has(h.out, std::string("usage: rhr ") + cmd)) << h.out;
  }
  auto none = rhr("");
  EXPECT_EQ(none.exit_code, 2);
  auto bad = rhr("fly");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_TRUE(has(bad.err, "unknown command 'fly'"));
  auto opt = rhr("run --until");
  EXPECT_EQ(opt.exit_code, 2);
  EXPECT_TRUE(has(opt.err, "--until needs a value"));
  auto lvl = rhr("--log-level loud plugins");
  EXPECT_EQ(lvl.exit_code, 2);
}

TEST_F(Cli, HelloRunsEndToEndAndWritesItsTranscript) {
  auto r = rhr("run '" + kHello + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(has(r.out, "real time")) << r.out;
  const std::string t = slurp(dir_ / "hello-transcript.txt");
  EXPECT_TRUE(has(t, "> CONNECT operator")) << t;
  EXPECT_TRUE(has(t, "< OK COMMAND 3 QUEUED")) << t;
  EXPECT_TRUE(has(t, "< OK COMMAND 3 COMPLETED")) << t;
  EXPECT_TRUE(has(t, "< POSITION 0.000 0.000 1.00")) << t;
  EXPECT_TRUE(has(t, "< SENSOR encoders")) << t;
  EXPECT_TRUE(has(t, "< KO COMMAND 7 502")) << t;
  EXPECT_TRUE(has(t, "< OK COMMAND 9 COMPLETED")) << t;
  // One named logger per component.
  EXPECT_TRUE(has(r.err, "[rhr.robot.plant]")) << r.err;
  EXPECT_TRUE(has(r.err, "[rhr.operator.console]")) << r.err;
  // Simulated time is deterministic: a second run writes the same transcript.
  ASSERT_EQ(rhr("run '" + kHello + "'").exit_code, 0);
  EXPECT_EQ(slurp(dir_ / "hello-transcript.txt"), t);
}

TEST_F(Cli, OneRolePerProcess) {
  auto robot = rhr("run '" + kHello + "' --role robot --until 0.5");
  EXPECT_EQ(robot.exit_code, 0) << robot.err;
  EXPECT_TRUE(has(robot.out, "ran 0.500 s")) << robot.out;
  auto op = rhr("run '" + kHello + "' --role operator --until 0.5");
  EXPECT_EQ(op.exit_code, 1);
  EXPECT_TRUE(has(op.err, "roles.operator: cannot connect to link 'earth_robot'")) << op.err;
  EXPECT_TRUE(has(op.err, "socket transport")) << op.err;
  auto none = rhr("run '" + kHello + "' --role teacher");
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_TRUE(has(none.err, "no role named 'teacher'")) << none.err;
}

TEST_F(Cli, ValidateReportsEveryProblemWithItsPlace) {
  const auto g = write("bad.yaml",
                       "rhr: 1\n"
                       "links:\n"
                       "  l: { plugin: inproc }\n"
                       "roles:\n"
                       "  robot:\n"
                       "    kind: robot\n"
                       "    components:\n"
                       "      plant: { plugin: kinematc, params: { model: x } }\n"
                       "    serves: { rcp: k }\n"
                       "  op:\n"
                       "    kind: operater\n");
  auto r = rhr("validate bad.yaml");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "bad.yaml:9:20: roles.robot.serves.rcp: no link named 'k'")) << r.err;
  EXPECT_TRUE(has(r.err, "bad.yaml:11:11: roles.op.kind: unknown role kind 'operater'")) << r.err;
  EXPECT_TRUE(has(r.err, "did you mean 'operator'?")) << r.err;
  EXPECT_TRUE(has(r.err, "nothing was started")) << r.err;
  // Structure fixed, the plugin problems appear, all at once.
  write("bad2.yaml",
        "rhr: 1\n"
        "roles:\n"
        "  robot:\n"
        "    kind: robot\n"
        "    components:\n"
        "      plant: { plugin: kinematc }\n"
        "      other: { plugin: inproc, kind: locomotion }\n"
        "      third: { plugin: kinematic, params: { speed_scal: 2, initial: 3 } }\n");
  auto r2 = rhr("validate bad2.yaml");
  EXPECT_EQ(r2.exit_code, 1);
  EXPECT_TRUE(has(r2.err,
                  "bad2.yaml:6:24: roles.robot.components.plant.plugin: unknown plugin "
                  "'kinematc' (did you mean 'kinematic'?)"))
      << r2.err;
  EXPECT_TRUE(has(r2.err,
                  "roles.robot.components.other.plugin: plugin 'inproc' is a transport; "
                  "this slot needs a locomotion"))
      << r2.err;
  EXPECT_TRUE(has(r2.err,
                  "unknown parameter 'speed_scal' of plugin 'kinematic' (did you mean "
                  "'speed_scale'?)"))
      << r2.err;
  EXPECT_TRUE(
      has(r2.err, "roles.robot.components.third.params.initial: expected a list of numbers"))
      << r2.err;
  EXPECT_TRUE(has(r2.err, "4 problems")) << r2.err;
  auto ok = rhr("validate '" + kHello + "'");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(has(ok.out, "valid: 2 roles, 2 components, 1 link")) << ok.out;
}

TEST_F(Cli, RequiredMistypedAndOutOfRangeParameters) {
  write("params.yaml",
        "rhr: 1\n"
        "plugin_paths: ['" RHR_FIXTURE_DIR
        "']\n"
        "roles:\n"
        "  robot:\n"
        "    kind: robot\n"
        "    components:\n"
        "      plant: { plugin: kinematic, params: { speed_scale: 100 } }\n"
        "      a: { plugin: fx_params }\n"
        "      b: { plugin: fx_params, params: { port: http, codec: h265 } }\n"
        "      c: { plugin: fx_params, params: { port: 70000 } }\n");
  auto r = rhr("validate params.yaml");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err,
                  "params.yaml:7:58: roles.robot.components.plant.params.speed_scale: "
                  "value 100 is outside [0.001, 10]"))
      << r.err;
  EXPECT_TRUE(has(r.err,
                  "params.yaml:8:7: roles.robot.components.a.params: missing required "
                  "parameter 'port' (int: TCP port of the fixture server)"))
      << r.err;
  EXPECT_TRUE(has(r.err,
                  "roles.robot.components.b.params.port: expected an integer, got a "
                  "scalar 'http'"))
      << r.err;
  EXPECT_TRUE(has(r.err,
                  "roles.robot.components.b.params.codec: 'h265' is not one of: h264, "
                  "mjpeg"))
      << r.err;
  EXPECT_TRUE(has(r.err, "roles.robot.components.c.params.port: value 70000 is outside [1, 65535]"))
      << r.err;
  EXPECT_TRUE(has(r.err, "5 problems")) << r.err;
}

TEST_F(Cli, BadInputFilesGetAClearErrorNeverACrash) {
  std::vector<std::pair<fs::path, std::string>> cases;
  cases.push_back({write("empty.yaml", ""), "the graph file is empty"});
  std::string garbage(4096, '\0');
  std::mt19937 rng(7);
  for (auto& c : garbage) c = static_cast<char>(rng());
  cases.push_back({write("garbage.yaml", garbage), "not a text file"});
  std::string big;
  big.reserve(11u << 20);
  big += "rhr: 1\nroles:\n";
  for (int i = 0; big.size() < (10u << 20); ++i) {
    big += "  r" + std::to_string(i) +
           ": { kind: robot, components: { plant: { plugin: kinematic } } }\n";
  }
  cases.push_back({write("big.yaml", big), "the limit is 4194304 (4 MiB)"});
  cases.push_back({write("deep.yaml", "rhr: 1\nroles: " + std::string(10000, '[')), "too deep"});
  cases.push_back({write("types.yaml", "rhr: 1\nroles: [1, 2]\nclock: 5\nlinks: x\n"),
                   "'roles' must be a mapping"});
  cases.push_back({dir_ / "missing.yaml", "no such file"});
  cases.push_back({dir_, "not a regular file"});
  for (const auto& [file, expected] : cases) {
    auto r = rhr("validate '" + file.string() + "'");
    EXPECT_EQ(r.exit_code, 1) << file;
    EXPECT_TRUE(has(r.err, expected)) << file << ": " << r.err;
    EXPECT_TRUE(has(r.err, file.string())) << r.err;
    auto run = rhr("run '" + file.string() + "'");
    EXPECT_EQ(run.exit_code, 1) << file;
  }
}

// What `rhr store import` reads is held to the same limits as every reader: 200,000
// nested collections (refused by yaml-cpp as "bad file" before), an alias cycle, and a
// file above 64 MiB are refused with the place, and the store is left as it was.
TEST_F(Cli, StoreImportRefusesDeepAndOversizedExports) {
  const std::string head = "format: rhr-store-export\nformat_version: 1\nobjects: ";
  const auto deep = write("deep.yaml", head + std::string(200000, '['));
  const auto cycle = write("cycle.yaml", head + "&o [*o]\nbehaviours: []\n");
  const auto big = write("big.yaml", head + "[]\nbehaviours: []\n");
  // Found by the fuzz target: yaml-cpp's base64 decoder read outside its table on a byte
  // above 0x7f, and `rhr store import` died of SIGSEGV.
  // Found by the fuzz target too: a figure that is a mapping gave yaml-cpp's bare "bad
  // conversion", naming neither the file nor the place.
  const auto figures = write("figures.yaml", head +
                                                 "\n  - {id: x, name: x, attributes: {a: {b: 1}}, "
                                                 "skills: []}\nbehaviours: []\n");
  const auto base64 = write("base64.yaml", head +
                                               "\n  - id: x\n    name: x\n    attributes: {}\n"
                                               "    skills:\n      - task: t\n        versions:\n"
                                               "          - {version: 1, created_s: 0, taught_by: "
                                               "a, robot: r, demonstrations: 1, figures: {}, "
                                               "acknowledgements: [], document_base64: "
                                               "\"Zm9y\xff\xff"
                                               "bWF0\"}\nbehaviours: []\n");
  fs::resize_file(big, std::uintmax_t{1} << 32);  // sparse: nothing is written
  const std::vector<std::pair<fs::path, std::string>> cases = {
      {deep, deep.string() + ":3:73: nesting is too deep: more than 64 levels"},
      {cycle, cycle.string() + ":3:14: alias '*o' is inside the node it names (a cycle)"},
      {big, big.string() + ": file is 4294967296 bytes; the limit is 67108864 (64 MiB)"},
      {base64, base64.string() + ":10:135: 'document_base64' is not base64"},
      {figures, figures.string() + ":4:35: 'attributes' must map names to text"},
  };
  for (const auto& [file, message] : cases) {
    const auto r = rhr("store import --url sqlite:s.sqlite --in '" + file.string() + "'");
    EXPECT_EQ(r.exit_code, 1) << file << ": " << r.err;
    EXPECT_TRUE(has(r.err, message)) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "s.sqlite")) << "a refused import creates no store";
}

TEST_F(Cli, PluginPathWithFilesAndBrokenLibraries) {
  const auto text = write("notes.txt", "not a directory");
  auto p = rhr("plugins --path '" + text.string() + ":/no/such/dir'");
  EXPECT_EQ(p.exit_code, 0) << p.err;
  EXPECT_TRUE(has(p.out, text.string() + " (--path): not a directory")) << p.out;
  EXPECT_TRUE(has(p.out, "/no/such/dir (--path): does not exist")) << p.out;
  EXPECT_TRUE(has(p.out, "kinematic")) << p.out;
  // The loader's fixture directory: every broken plugin listed with its own status.
  auto f = rhr("plugins --path '" RHR_FIXTURE_DIR "'");
  EXPECT_EQ(f.exit_code, 1);
  for (const char* status : {"no factory symbol", "ABI mismatch", "unresolved symbol",
                             "not a shared library", "constructor threw"}) {
    if (std::string(status) == "constructor threw") continue;  // listing does not construct
    EXPECT_TRUE(has(f.out, status)) << status << "\n" << f.out;
  }
  EXPECT_TRUE(has(f.err, "fx_broken_manifest.rhr.yaml")) << f.err;
  auto d = rhr("describe no_such_plugin");
  EXPECT_EQ(d.exit_code, 1);
  EXPECT_TRUE(has(d.err, "cannot load plugin 'no_such_plugin': not found")) << d.err;
  EXPECT_TRUE(has(d.err, "searched:")) << d.err;
  auto k = rhr("describe kinematic");
  EXPECT_EQ(k.exit_code, 0);
  EXPECT_TRUE(has(k.out, "speed_scale")) << k.out;
  EXPECT_TRUE(has(k.out, "range [0.001, 10]")) << k.out;
}

TEST_F(Cli, AFailingComponentIsNamedAndNothingElseRuns) {
  write("fail.yaml",
        "rhr: 1\nroles:\n  moon_robot:\n    kind: robot\n    components:\n"
        "      plant: { plugin: kinematic, params: { model: no/such/robot.urdf } }\n");
  auto r = rhr("run fail.yaml --until 1");
  EXPECT_EQ(r.exit_code, 1);
  // The plugin's validate() finds it before anything is created, at the graph's place.
  EXPECT_TRUE(has(r.err,
                  "fail.yaml:6:52: roles.moon_robot.components.plant.params.model: cannot find "
                  "'no/such/robot.urdf'; tried:"))
      << r.err;
  EXPECT_TRUE(has(r.err, "nothing was started")) << r.err;
  EXPECT_FALSE(has(r.out, "ran ")) << r.out;
}

// What `rhr run` would fail on, `rhr validate` reports first, each at the graph's
// file:line:col: a scene, a model, an address and a users file, as the plugins and the
// robot role read them.
TEST_F(Cli, ValidateChecksTheFilesAndAddressesTheRunWouldUse) {
  write("bad-scene.yaml",
        "rhr_scene: 1\nobjects:\n  - { id: a, mass: 1e300, shape: sphere, size: [0.1] }\n");
  const std::string robot =
      "rhr: 1\n"                                                        // 1
      "links:\n"                                                        // 2
      "  l: { plugin: tcp, address: \"tcp:127.0.0.1:99999\" }\n"        // 3
      "roles:\n"                                                        // 4
      "  robot:\n"                                                      // 5
      "    kind: robot\n"                                               // 6
      "    serves: { rcp: l, users: users.fifo }\n"                     // 7
      "    components:\n"                                               // 8
      "      plant:\n"                                                  // 9
      "        plugin: simbody\n"                                       // 10
      "        params: { scene: bad-scene.yaml, model: /dev/zero }\n";  // 11
  write("g.yaml", robot);
  ASSERT_EQ(::mkfifo((dir_ / "users.fifo").c_str(), 0600), 0);
  auto r = rhr("validate g.yaml", 20);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  // A model that is a device: said so, not "not found"; the model comes first, so the scene
  // is checked once the model is fixed.
  EXPECT_TRUE(has(r.err,
                  "g.yaml:11:49: roles.robot.components.plant.params.model: /dev/zero: not a "
                  "regular file (a character device)"))
      << r.err;
  EXPECT_FALSE(has(r.err, "not found")) << r.err;
  EXPECT_TRUE(has(r.err,
                  "g.yaml:3:30: links.l.address: tcp address 'tcp:127.0.0.1:99999': port "
                  "out of range"))
      << r.err;
  EXPECT_TRUE(has(r.err, "g.yaml:7:30: roles.robot.serves.users: " + std::string("./users.fifo") +
                             ": not a regular file (a FIFO)"))
      << r.err;
  EXPECT_TRUE(has(r.err, "3 problems")) << r.err;
  // `rhr run` refuses the same graph at once, the FIFO included: nothing waits on it.
  auto run = rhr("run g.yaml --until 1", 20);
  EXPECT_EQ(run.exit_code, 1) << run.err;
  EXPECT_TRUE(has(run.err, "not a regular file (a FIFO)")) << run.err;

  // The model fixed: the scene's absurd mass, at the scene parameter, with the scene's place.
  std::string fixed = robot;
  fixed.replace(fixed.find(", model: /dev/zero"), std::string(", model: /dev/zero").size(), "");
  fixed.replace(fixed.find("tcp:127.0.0.1:99999"), std::string("tcp:127.0.0.1:99999").size(),
                "no-port");
  fixed.replace(fixed.find(", users: users.fifo"), std::string(", users: users.fifo").size(),
                ", users: users.yaml");
  write("users.yaml", "profiles: { operator: operator }\nusers: {}\n");
  write("g.yaml", fixed);
  r = rhr("validate g.yaml", 20);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(has(r.err, "g.yaml:11:26: roles.robot.components.plant.params.scene: " +
                             std::string("./bad-scene.yaml") +
                             ":3:20: objects[0].mass: 1e300 is out of range"))
      << r.err;
  EXPECT_TRUE(has(r.err,
                  "g.yaml:3:30: links.l.address: tcp address 'no-port' is not "
                  "tcp:HOST:PORT"))
      << r.err;
  EXPECT_TRUE(has(r.err, "g.yaml:7:30: roles.robot.serves.users: " + std::string("./users.yaml") +
                             ": no users"))
      << r.err;
  // A link without an address takes its name, which is no tcp address either.
  write("noaddr.yaml",
        "rhr: 1\nlinks:\n  l: { plugin: tcp }\nroles:\n  robot:\n    kind: robot\n"
        "    serves: { rcp: l }\n    components: { plant: { plugin: kinematic } }\n");
  r = rhr("validate noaddr.yaml", 20);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(has(r.err,
                  "noaddr.yaml:3:3: links.l.address: tcp address 'l' is not tcp:HOST:PORT "
                  "(a link's address defaults to its name)"))
      << r.err;
}

TEST_F(Cli, SigintStopsAWallClockRunCleanly) {
  write("wall.yaml",
        "rhr: 1\nclock: { mode: wall, step_s: 0.01 }\nroles:\n  robot:\n    kind: robot\n"
        "    components: { plant: { plugin: kinematic } }\n");
  const fs::path out = dir_ / "out";
  pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (!std::freopen(out.c_str(), "w", stdout)) _exit(99);
    if (!std::freopen((dir_ / "err").c_str(), "w", stderr)) _exit(99);
    ::execl(RHR_BINARY, RHR_BINARY, "run", (dir_ / "wall.yaml").c_str(), nullptr);
    _exit(98);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_TRUE(has(slurp(out), "stopped by signal")) << slurp(out) << slurp(dir_ / "err");
}
