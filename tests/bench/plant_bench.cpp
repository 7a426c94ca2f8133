// The simbody plant: real-time factor of HOAP-3 standing and marching in place (one core),
// beside Simbody's own per-step dynamics on the same tree; head-camera stereo pairs per
// second on the Moon scene beside clearing the same two images; memory per plant.
#include <malloc.h>
#include <fstream>
#include <sstream>
#include <string>

#include "bench_report.hpp"
#include "hoap3_world.hpp"
#include "renderer.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "stepping.hpp"
#include "world.hpp"

namespace {

using rhr::plugins::simbody::World;

using rhr_sim_test::hoap3_options;
using rhr_sim_test::read_file;

std::size_t heap_bytes() { return mallinfo2().uordblks; }

}  // namespace

int main() {
  const std::string models = RHR_BENCH_MODELS_DIR;
  const std::string urdf = read_file(models + "/hoap3/hoap3.urdf");
  const auto model = rhr::sdk::RobotModel::from_urdf_string(urdf);
  const Eigen::VectorXd stand = rhr_sim_test::standing(model.joint_names());
  const double h = 1e-3;

  for (const bool march : {false, true}) {
    World w(urdf, "hoap3.urdf", rhr::plugins::simbody::parse_scene("rhr_scene: 1\n", "flat"),
            hoap3_options(), stand);
    const rhr_sim_test::SteppingInPlace script(w.joint_names(), w.joint_state().position);
    const double sim_s = 6.0;
    const int steps = static_cast<int>(sim_s / h);
    double worst = 0, min_up = 1;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < steps; ++i) {
      if (march) w.command(rhr::sdk::JointCommand::positions(script.targets(i * h)));
      w.step(h);
      worst = std::max(worst, w.max_penetration());
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    min_up = w.ground_truth().base.linear()(2, 2);
    const double floor = w.dynamics_floor_seconds(2000);
    const std::string name = march ? "hoap3_marching" : "hoap3_standing";
    const double step_us = wall / steps * 1e6;
    rhr::bench::emit("plant_simbody", name + ".real_time_factor", sim_s / wall, "x",
                     "real time (target 10x)", 10.0);
    rhr::bench::emit("plant_simbody", name + ".step_time", step_us, "us",
                     "simbody bias+mass matrix+solve of the same tree", floor * 1e6);
    rhr::bench::emit("plant_simbody", name + ".max_penetration", worst * 1e3, "mm", "limit 2 mm",
                     2.0);
    rhr::bench::emit("plant_simbody", name + ".final_uprightness", min_up, "cos", "upright", 1.0);
  }

  {  // Cameras on the Moon scene.
    const auto scene = rhr::plugins::simbody::load_scene(models + "/scenes/moon.yaml");
    World w(urdf, "hoap3.urdf", scene, hoap3_options(), stand);
    rhr::plugins::simbody::Renderer renderer(w.scene());
    rhr::sdk::CameraInfo cam;
    cam.fx = cam.fy = 0.5 * 320 / std::tan(0.5 * 60 * 3.14159265358979 / 180);
    cam.cx = 159.5;
    cam.cy = 119.5;
    std::vector<rhr::plugins::simbody::Renderer::Item> items;
    const int head = w.frame_body("r_camera");
    for (const auto& d : w.drawables()) {
      if (d.body == head && d.body >= 0) continue;
      items.push_back({&d.shape, w.body_pose(d.body) * d.shape.pose});
    }
    cv::Mat left, right;
    const auto xr = w.frame_pose("r_camera"), xl = w.frame_pose("l_camera");
    const int pairs = 1000;
    const double ours = rhr::bench::median_seconds(
        [&] {
          for (int i = 0; i < pairs / 10; ++i) {
            renderer.render(items, cam, xr, right);
            renderer.render(items, cam, xl, left);
          }
        },
        10);
    cv::Mat a(240, 320, CV_8UC3), b(240, 320, CV_8UC3);
    const double clear = rhr::bench::median_seconds(
        [&] {
          for (int i = 0; i < pairs / 10; ++i) {
            a.setTo(cv::Scalar(i % 255, 1, 2));
            b.setTo(cv::Scalar(3, i % 255, 4));
          }
        },
        10);
    const double per_s = (pairs / 10) / ours;
    rhr::bench::emit("plant_simbody", "moon_stereo_pairs_per_s", per_s, "1/s",
                     "clearing two 320x240 images", (pairs / 10) / clear);
  }

  {  // Memory per plant instance.
    const auto scene = rhr::plugins::simbody::load_scene(models + "/scenes/moon.yaml");
    const std::size_t before = heap_bytes();
    std::vector<std::unique_ptr<World>> worlds;
    for (int i = 0; i < 8; ++i) {
      worlds.push_back(std::make_unique<World>(urdf, "hoap3.urdf", scene, hoap3_options(), stand));
      worlds.back()->step(h);
    }
    const double per = static_cast<double>(heap_bytes() - before) / 8 / 1024;
    rhr::bench::emit(
        "plant_simbody", "memory_per_plant", per, "KiB", "urdf + scene text",
        static_cast<double>(urdf.size() + read_file(models + "/scenes/moon.yaml").size()) / 1024);
  }
  return 0;
}
