// `rhr perceive` end to end: the antenna found from the Moon start pose where the plant's
// ground truth has it, the lab's cup and spoon with the head turned down, the frames and
// overlay written as PNG files, and bad usage or input reported with what is wrong.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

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

class Perceive : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rhr_perceive_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  Result rhr(const std::string& args) {
    const fs::path out = dir_ / "stdout", err = dir_ / "stderr";
    const std::string cmd = "cd '" + dir_.string() + "' && timeout 120 '" RHR_BINARY "' " + args +
                            " >'" + out.string() + "' 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    Result r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }

  fs::path dir_;
};

const std::string kScenes = RHR_SOURCE_DIR "/models/scenes/";

// The JSON line of one object, or "".
std::string line_of(const std::string& out, const std::string& object) {
  std::istringstream in(out);
  for (std::string l; std::getline(in, l);) {
    if (has(l, "\"object\": \"" + object + "\"")) return l;
  }
  return "";
}

// The numbers of a JSON array field.
std::vector<double> numbers(const std::string& line, const std::string& field) {
  const std::regex re("\"" + field + "\": \\[([^\\]]*)\\]");
  std::smatch m;
  std::vector<double> v;
  if (!std::regex_search(line, m, re)) return v;
  std::stringstream ss(m[1].str());
  for (std::string x; std::getline(ss, x, ',');) v.push_back(std::stod(x));
  return v;
}

double number(const std::string& line, const std::string& field) {
  const std::regex re("\"" + field + "\": ([-0-9.eE+]+)");
  std::smatch m;
  return std::regex_search(line, m, re) ? std::stod(m[1].str()) : std::nan("");
}

TEST_F(Perceive, TheAntennaFromTheMoonStartPose) {
  const auto r = rhr("perceive --scene " + kScenes + "moon.yaml --json --save-frames frames");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string a = line_of(r.out, "antenna");
  ASSERT_FALSE(a.empty()) << r.out;
  EXPECT_TRUE(has(a, "\"class\": \"blue\"")) << a;
  // Its bounding box's centre: on the rock at (1.6, -0.25), 0.16 + 0.135 m up.
  const auto world = numbers(a, "position_world");
  ASSERT_EQ(world.size(), 3u) << a;
  const double truth_distance = std::hypot(1.6, -0.25);
  EXPECT_NEAR(world[0], 1.6, 0.06) << a;
  EXPECT_NEAR(world[1], -0.25, 0.03) << a;
  EXPECT_NEAR(world[2], 0.295, 0.06) << a;
  EXPECT_NEAR(number(a, "distance_m"), truth_distance, 0.05 * truth_distance) << a;
  EXPECT_NEAR(number(a, "bearing_deg"), std::atan2(-0.25, 1.6) * 180 / 3.14159265358979, 1.5);
  EXPECT_EQ(numbers(a, "position_base").size(), 3u);
  EXPECT_EQ(numbers(a, "box_left").size(), 4u);
  EXPECT_EQ(numbers(a, "box_right").size(), 4u);
  EXPECT_GT(number(a, "confidence"), 0.5);
  // Nothing else of the catalogue is near enough to be seen, and every line is an object.
  std::istringstream in(r.out);
  for (std::string l; std::getline(in, l);) {
    EXPECT_EQ(l.front(), '{') << l;
    EXPECT_EQ(l.back(), '}') << l;
  }
  for (const char* f : {"left.png", "right.png", "overlay.png"}) {
    const std::string png = slurp(dir_ / "frames" / f);
    ASSERT_GT(png.size(), 33u) << f;
    EXPECT_EQ(png.substr(1, 3), "PNG") << f;
    // IHDR: width and height, big-endian, at bytes 16 and 20.
    const auto be32 = [&](std::size_t at) {
      return (static_cast<unsigned char>(png[at]) << 24) |
             (static_cast<unsigned char>(png[at + 1]) << 16) |
             (static_cast<unsigned char>(png[at + 2]) << 8) |
             static_cast<unsigned char>(png[at + 3]);
    };
    EXPECT_EQ(be32(16), std::string(f) == "overlay.png" ? 640u : 320u) << f;
    EXPECT_EQ(be32(20), 240u) << f;
  }
}

TEST_F(Perceive, TheLabTableWithTheHeadTurnedDown) {
  const auto r = rhr("perceive --scene " + kScenes + "lab.yaml --head 0,-40");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(has(r.out, "tilt -40.0 degrees")) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("\\n  cup +red +distance 0\\.2"))) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("\\n  spoon +silver +distance 0\\.2"))) << r.out;
}

TEST_F(Perceive, BadUsageAndInputAreReported) {
  auto r = rhr("perceive");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(has(r.err, "--scene FILE is required")) << r.err;
  r = rhr("perceive --scene " + kScenes + "moon.yaml --head left");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(has(r.err, "--head needs PAN_DEG,TILT_DEG")) << r.err;
  r = rhr("perceive --scene " + kScenes + "moon.yaml --frobnicate");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(has(r.err, "unknown option --frobnicate")) << r.err;
  r = rhr("perceive --scene no_such_scene.yaml");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "no_such_scene.yaml: cannot open the scene file")) << r.err;
  r = rhr("perceive --scene " + kScenes + "moon.yaml --plugin no_such_vision");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "cannot load plugin 'no_such_vision'")) << r.err;
  std::ofstream(dir_ / "colours.yaml")
      << "rhr_colours: 1\nclasses:\n  - { name: blue, value: [9, 1] }\n";
  r = rhr("perceive --scene " + kScenes + "moon.yaml --colours colours.yaml");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(has(r.err, "colours.yaml:3:") && has(r.err, "value: inverted range")) << r.err;
  // A scene object with no colour attribute is reported and never detected.
  std::ofstream(dir_ / "plain.yaml")
      << "rhr_scene: 1\nobjects:\n  - { id: ball, mass: 0.1, shape: sphere, size: [0.05], "
         "at: [1.5, 0, 0.05], colour: [220, 30, 30] }\n";
  r = rhr("perceive --scene plain.yaml --json");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(has(r.err, "object 'ball': colour: none given")) << r.err;
  EXPECT_FALSE(has(r.out, "\"object\": \"ball\"")) << r.out;
  EXPECT_TRUE(has(r.out, "\"object\": null, \"class\": \"red\""))
      << "seen, as no object: " << r.out;
}

}  // namespace
