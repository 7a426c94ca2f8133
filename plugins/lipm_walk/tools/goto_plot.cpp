// Draws one go-to of lipm_walk on the simbody plant as an SVG, from what the walker and the
// plant report while it walks: the keep-out circles of the map, the planned footsteps, the
// planned CoM, the planned and the measured ZMP, and the feet's middle in ground truth.
//
//   rhr_lipm_walk_plot OUT.svg
//
// The go-to is the first of the tests' trips in the Moon's corridor: from 2.4 m along the
// corridor to behind the first crater, around it.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "keepout_map.hpp"
#include "walk_harness.hpp"

namespace {

using namespace walk_harness;

struct Sample {
  Eigen::Vector2d com, zmp_planned, feet;
  std::optional<Eigen::Vector2d> zmp_measured;
};

std::string map_for_start(double x, double y) {
  const auto m = rhr::lipm::load_keepout_map(RHR_SOURCE_DIR "/models/scenes/moon-map.yaml");
  const auto file = scratch_dir() / "plot-map.yaml";
  std::ofstream out(file);
  out << "rhr_keepout_map: 1\ncircles:\n";
  for (const auto& c : m.circles) {
    out << "  - { name: " << c.name << ", at: [" << c.centre.x() - x << ", " << c.centre.y() - y
        << "], radius: " << c.radius << " }\n";
  }
  return file.string();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT.svg\n", argv[0]);
    return 2;
  }
  const double start_x = 2.4, start_y = 0.0, clearance = 0.15;
  const std::string map = map_for_start(start_x, start_y);
  Walk w(scene_with_robot_at("moon.yaml", start_x, start_y), {}, {{"map", map}});
  const Eigen::Vector3d target(3.9 - (start_x - 0.021), 0.35 - start_y, 0);
  w.walker().request(go_to(target.x(), target.y(), 0));
  std::vector<rhr::sdk::Footstep> plan;
  std::vector<Sample> samples;
  int tick = 0;
  const auto status = w.drive(200, [&] {
    const auto s = w.walker().state();
    if (plan.empty() && !s.footsteps.empty()) plan = s.footsteps;
    if (tick++ % 10 == 0) {
      const Eigen::Vector3d m = w.moved();
      samples.push_back({s.com.head<2>(), s.zmp_planned, m.head<2>(), s.zmp_measured});
    }
    return w.walker().status() != rhr::sdk::MotionStatus::Running;
  });
  const Eigen::Vector3d end = w.moved();
  std::fprintf(stderr, "%s: %zu footsteps, ended at (%.3f, %.3f, %.1f°) for (%.3f, %.3f, 0°)%s\n",
               rhr::sdk::to_string(status), plan.size(), end.x(), end.y(), end.z() * 180 / kPi,
               target.x(), target.y(), w.fell() ? ", fell" : "");

  // The drawing: 1 m = 500 px, x to the right, y up.
  const auto circles = rhr::lipm::load_keepout_map(map).circles;
  double x0 = -0.2, x1 = target.x() + 0.3, y0 = -0.35, y1 = 1.0;
  const double scale = 500;
  const auto px = [&](double x) { return (x - x0) * scale; };
  const auto py = [&](double y) { return (y1 - y) * scale; };
  std::ostringstream svg;
  svg << std::fixed << std::setprecision(1);
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << (x1 - x0) * scale << "\" height=\""
      << (y1 - y0) * scale + 80 << "\" font-family=\"sans-serif\" "
      << "font-size=\"13\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  // A grid every 0.1 m.
  for (double x = std::ceil(x0 * 10) / 10; x <= x1; x += 0.1) {
    svg << "<line x1=\"" << px(x) << "\" y1=\"0\" x2=\"" << px(x) << "\" y2=\"" << py(y0)
        << "\" stroke=\"#eee\"/>\n";
  }
  for (double y = std::ceil(y0 * 10) / 10; y <= y1; y += 0.1) {
    svg << "<line x1=\"0\" y1=\"" << py(y) << "\" x2=\"" << px(x1) << "\" y2=\"" << py(y)
        << "\" stroke=\"#eee\"/>\n";
  }
  for (const auto& c : circles) {
    svg << "<circle cx=\"" << px(c.centre.x()) << "\" cy=\"" << py(c.centre.y()) << "\" r=\""
        << (c.radius + clearance) * scale
        << "\" fill=\"none\" stroke=\"#999\" stroke-dasharray=\"6 4\"/>\n"
        << "<circle cx=\"" << px(c.centre.x()) << "\" cy=\"" << py(c.centre.y()) << "\" r=\""
        << c.radius * scale << "\" fill=\"#ccc\"/>\n"
        << "<text x=\"" << px(c.centre.x()) - 40 << "\" y=\"" << py(c.centre.y()) << "\">" << c.name
        << "</text>\n";
  }
  // Footsteps: the sole (0.108 × 0.073 m, its centre 0.014 m ahead of the ankle) where each lands.
  for (const auto& f : plan) {
    svg << "<rect x=\"" << -0.054 * scale << "\" y=\"" << -0.0365 * scale << "\" width=\""
        << 0.108 * scale << "\" height=\"" << 0.073 * scale << "\" fill=\"none\" stroke=\""
        << (f.side == rhr::sdk::Footstep::Left ? "#2060d0" : "#d03020")
        << "\" stroke-width=\"1.2\" transform=\"translate(" << px(f.x) << "," << py(f.y)
        << ") rotate(" << -f.theta * 180 / kPi << ")\"/>\n";
  }
  const auto polyline = [&](auto get, const char* colour, const char* extra) {
    svg << "<polyline fill=\"none\" stroke=\"" << colour << "\" " << extra << " points=\"";
    for (const auto& s : samples) {
      const auto p = get(s);
      if (p) svg << px(p->x()) << "," << py(p->y()) << " ";
    }
    svg << "\"/>\n";
  };
  polyline([](const Sample& s) { return std::optional<Eigen::Vector2d>(s.zmp_planned); }, "#e08000",
           "stroke-width=\"1.5\"");
  polyline([](const Sample& s) { return s.zmp_measured; }, "#30a030",
           "stroke-width=\"0.8\" stroke-opacity=\"0.8\"");
  polyline([](const Sample& s) { return std::optional<Eigen::Vector2d>(s.com); }, "black",
           "stroke-width=\"2\"");
  polyline([](const Sample& s) { return std::optional<Eigen::Vector2d>(s.feet); }, "#8040c0",
           "stroke-width=\"1.5\" stroke-dasharray=\"4 3\"");
  svg << "<circle cx=\"" << px(target.x()) << "\" cy=\"" << py(target.y())
      << "\" r=\"6\" fill=\"none\" stroke=\"black\"/>\n";
  // The legend.
  const double ly = py(y0) + 20;
  const char* names[] = {"planned footsteps (left blue, right red)", "planned ZMP", "measured ZMP",
                         "planned CoM", "feet's middle (ground truth)"};
  const char* colours[] = {"#2060d0", "#e08000", "#30a030", "black", "#8040c0"};
  for (int i = 0; i < 5; ++i) {  // two rows
    const double x = 10 + (i % 3) * 300, y = ly + (i / 3) * 20;
    svg << "<line x1=\"" << x << "\" y1=\"" << y << "\" x2=\"" << x + 25 << "\" y2=\"" << y
        << "\" stroke=\"" << colours[i] << "\" stroke-width=\"3\"/>"
        << "<text x=\"" << x + 30 << "\" y=\"" << y + 4 << "\">" << names[i] << "</text>\n";
  }
  char caption[256];
  std::snprintf(caption, sizeof caption,
                "GOTO %.3f %.3f heading 0 on the Moon (odometry frame, m; grid 0.1 m): ended at "
                "(%.3f, %.3f, %.1f°) in ground truth, %.1f s",
                target.x(), target.y(), end.x(), end.y(), end.z() * 180 / kPi, w.sim_s());
  svg << "<text x=\"10\" y=\"" << ly + 48 << "\">" << caption << "</text>\n</svg>\n";
  std::ofstream(argv[1]) << svg.str();
  return status == rhr::sdk::MotionStatus::Completed && !w.fell() ? 0 : 1;
}
