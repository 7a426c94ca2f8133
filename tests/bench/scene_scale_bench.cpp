// How the simbody plant's step time grows with the number of scene objects: HOAP-3
// standing among N objects resting on the floor (boxes, spheres and cylinders on a grid,
// none touching another), 1 ms steps, one core; then the largest count again stacked in
// towers of 10, every object touching others. The peer of every figure is the 10-object
// time measured in the same run, so the ratio shows the growth (linear: about N / 10).
//
//   rhr_bench_scene_scale [--objects 10,100,300,1000] [--steps 200]
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bench_report.hpp"
#include "hoap3_world.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "stepping.hpp"
#include "world.hpp"

namespace {

using rhr::plugins::simbody::World;

using rhr_sim_test::hoap3_options;
using rhr_sim_test::read_file;

// N objects on a square grid 0.3 m apart, starting 1 m in front of the robot, each resting
// on the floor.
std::string scene_of(int n) {
  std::ostringstream os;
  os << "rhr_scene: 1\nobjects:\n";
  const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  for (int i = 0; i < n; ++i) {
    const double x = 1.0 + 0.3 * (i / side), y = 0.3 * (i % side - side / 2);
    os << "  - { id: o" << i << ", mass: 0.1, ";
    switch (i % 3) {
      case 0:
        os << "shape: box, size: [0.06, 0.06, 0.06], at: [" << x << ", " << y << ", 0.03] }\n";
        break;
      case 1:
        os << "shape: sphere, size: [0.03], at: [" << x << ", " << y << ", 0.03] }\n";
        break;
      default:
        os << "shape: cylinder, size: [0.03, 0.08], at: [" << x << ", " << y << ", 0.04] }\n";
        break;
    }
  }
  return os.str();
}

// N boxes in towers of 10 on a grid, each box resting on the one below (wide and narrow in
// turn): every object touches others, and each tower is one island of 60 mobilities.
std::string towers_of(int n) {
  std::ostringstream os;
  os << "rhr_scene: 1\nobjects:\n";
  const int towers = (n + 9) / 10;
  const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(towers))));
  for (int i = 0; i < n; ++i) {
    const int t = i / 10, k = i % 10;
    const double x = 1.0 + 0.2 * (t / side), y = 0.2 * (t % side - side / 2);
    os << "  - { id: o" << i << ", mass: 0.1, shape: box, size: [" << (k % 2 ? 0.04 : 0.06) << ", "
       << (k % 2 ? 0.04 : 0.06) << ", 0.05], at: [" << x << ", " << y << ", " << 0.025 + 0.0502 * k
       << "] }\n";
  }
  return os.str();
}

std::vector<int> parse_list(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::atoi(item.c_str()));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> counts = {10, 100, 300, 1000};
  int steps = 200;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--objects") counts = parse_list(argv[i + 1]);
    if (a == "--steps") steps = std::atoi(argv[i + 1]);
  }
  const std::string urdf = read_file(std::string(RHR_BENCH_MODELS_DIR) + "/hoap3/hoap3.urdf");
  const auto model = rhr::sdk::RobotModel::from_urdf_string(urdf);
  const Eigen::VectorXd stand = rhr_sim_test::standing(model.joint_names());
  const double h = 1e-3;
  double peer = 0;
  // Every count on the grid; the largest again as towers, where objects touch.
  std::vector<std::pair<int, bool>> runs;
  for (const int n : counts) runs.emplace_back(n, false);
  if (!counts.empty()) runs.emplace_back(counts.back(), true);
  for (const auto& [n, stacked] : runs) {
    const auto scene =
        rhr::plugins::simbody::parse_scene(stacked ? towers_of(n) : scene_of(n), "grid");
    const auto b0 = std::chrono::steady_clock::now();
    World w(urdf, "hoap3.urdf", scene, hoap3_options(), stand);
    const double build_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - b0).count();
    w.step(h);  // the first step touches every scratch buffer
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < steps; ++i) w.step(h);
    const double step_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / steps;
    if (peer == 0) peer = step_s;
    const std::string what = std::to_string(n) + (stacked ? "_objects_in_towers" : "_objects");
    rhr::bench::emit("scene_scale", "step_time_" + what, step_s * 1e3, "ms",
                     "step time with " + std::to_string(counts.front()) + " objects", peer * 1e3);
    rhr::bench::emit("scene_scale", "build_time_" + what, build_s * 1e3, "ms", "none", 0);
  }
  return 0;
}
