#include "perceive_command.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "png_image.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/perception.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/scene_objects.hpp"
#include "rhr/sdk/stereo_capture.hpp"

namespace rhr::apps {

namespace {

const char* const kHelp =
    R"(usage: rhr perceive --scene FILE [--model URDF] [--head PAN_DEG,TILT_DEG]
                    [--plugin NAME] [--colours FILE] [--save-frames DIR] [--json]
                    [--path DIRS]

Builds the default plant (simbody) on the scene, lets the robot settle standing for 0.5 s,
turns the head, renders both head cameras, runs perception with the scene's objects as the
catalogue (their `colour:` attribute is the colour class) and prints the detections.

  --scene FILE        the scene (models/scenes/README.md)
  --model URDF        the robot (default: the plant's, hoap3/hoap3.urdf)
  --head PAN,TILT     head pan and tilt, degrees (default 0,0; left and up positive)
  --plugin NAME       the perception plugin (default colour_blobs)
  --colours FILE      the plugin's colour file (its `colours` parameter)
  --save-frames DIR   write left.png, right.png and overlay.png (boxes) there
  --json              one JSON object per line per detection
  --path DIRS         extra plugin directories (colon-separated), searched first

position_world is the detection carried into the world by the plant's ground-truth base
pose: for checking, never used by the robot.
)";

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Options {
  std::map<std::string, std::string> values;
  bool json = false;
  std::string get(const std::string& k, const std::string& def = "") const {
    const auto it = values.find(k);
    return it == values.end() ? def : it->second;
  }
  bool has(const std::string& k) const { return values.count(k) != 0; }
};

Options parse(const std::vector<std::string>& args) {
  static const std::vector<std::string> with_value = {
      "--scene", "--model", "--head", "--plugin", "--colours", "--save-frames", "--path"};
  Options o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--json") {
      o.json = true;
      continue;
    }
    if (std::find(with_value.begin(), with_value.end(), a) == with_value.end()) {
      throw UsageError(a.rfind("--", 0) == 0 ? "unknown option " + a : "unexpected '" + a + "'");
    }
    if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
    o.values[a] = args[++i];
  }
  if (!o.has("--scene")) throw UsageError("--scene FILE is required");
  return o;
}

// "PAN,TILT" in degrees.
std::pair<double, double> head_angles(const std::string& text) {
  const auto comma = text.find(',');
  char* end = nullptr;
  const std::string pan_text = text.substr(0, comma);
  const double pan = std::strtod(pan_text.c_str(), &end);
  const bool pan_ok = !pan_text.empty() && *end == '\0';
  double tilt = 0;
  bool tilt_ok = false;
  if (comma != std::string::npos) {
    const std::string tilt_text = text.substr(comma + 1);
    tilt = std::strtod(tilt_text.c_str(), &end);
    tilt_ok = !tilt_text.empty() && *end == '\0';
  }
  if (!pan_ok || !tilt_ok || !std::isfinite(pan) || !std::isfinite(tilt)) {
    throw UsageError("--head needs PAN_DEG,TILT_DEG (two numbers), got '" + text + "'");
  }
  return {pan, tilt};
}

std::string json_text(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string json_vector(const Eigen::Vector3d& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "[%.4f, %.4f, %.4f]", v.x(), v.y(), v.z());
  return buf;
}

std::string json_box(const cv::Rect& r) {
  return "[" + std::to_string(r.x) + ", " + std::to_string(r.y) + ", " + std::to_string(r.width) +
         ", " + std::to_string(r.height) + "]";
}

// A two-pixel frame around `box`, clipped to the image.
void draw_box(cv::Mat& image, const cv::Rect& box, const cv::Vec3b& colour) {
  const cv::Rect inside = box & cv::Rect(0, 0, image.cols, image.rows);
  for (int v = inside.y; v < inside.y + inside.height; ++v) {
    for (int u = inside.x; u < inside.x + inside.width; ++u) {
      const bool edge = u - inside.x < 2 || inside.x + inside.width - 1 - u < 2 ||
                        v - inside.y < 2 || inside.y + inside.height - 1 - v < 2;
      if (edge) image.at<cv::Vec3b>(v, u) = colour;
    }
  }
}

// Loads a component by name and configures it with its defaults overridden by `p`.
core::ComponentHandle make(const core::PluginLoader& loader, const std::string& name,
                           sdk::Kind kind, sdk::Params p, const std::filesystem::path& base_dir) {
  core::ComponentHandle h = loader.create(name, kind);
  for (const auto& spec : h.info().parameters) {
    if (!p.has(spec.name)) continue;
    const std::string problem = spec.check(p.value(spec.name));
    if (!problem.empty()) throw UsageError(name + "." + spec.name + ": " + problem);
  }
  p.apply_defaults(h.info().parameters);
  sdk::ComponentContext ctx;
  ctx.role = "perceive";
  ctx.name = name;
  ctx.base_dir = base_dir;
  h.get()->configure(ctx, p);
  return h;
}

// `loader` is the caller's, so that an exception thrown by a plugin can still be read
// after the components are gone: its code lives in the plugin's library.
int perceive(const Options& o, std::optional<core::PluginLoader>& loader_slot) {
  const std::filesystem::path scene = std::filesystem::absolute(o.get("--scene"));
  const auto [pan_deg, tilt_deg] = head_angles(o.get("--head", "0,0"));
  core::SearchPath path;
  path.add_list(o.get("--path"), "--path");
  const auto standard = core::SearchPath::standard({});
  path.dirs.insert(path.dirs.end(), standard.dirs.begin(), standard.dirs.end());
  const core::PluginLoader& loader = loader_slot.emplace(core::PluginCatalog::discover(path));

  // Read first: a bad scene is reported as the scene's, before the plant reads it.
  const auto objects = sdk::read_scene_objects(scene);
  sdk::Params plant_params;
  plant_params.set("scene", scene.string());
  if (o.has("--model")) {
    plant_params.set("model", std::filesystem::absolute(o.get("--model")).string());
  }
  core::ComponentHandle plant_handle =
      make(loader, "simbody", sdk::Kind::Plant, plant_params, std::filesystem::current_path());
  auto* plant = plant_handle.as<sdk::Plant>();

  // Stand for 0.5 s holding the initial posture, then turn the head and let it get there.
  const auto names = plant->joint_names();
  const Eigen::VectorXd q0 = plant->joint_state().position;
  const auto hold = [&](double pan, double tilt) {
    sdk::JointCommand c;
    for (std::size_t i = 0; i < names.size(); ++i) {
      double target = q0[static_cast<Eigen::Index>(i)];
      if (names[i] == "head_pan") target = pan * sdk::kPi / 180;
      if (names[i] == "head_tilt") target = tilt * sdk::kPi / 180;
      c.add(i, sdk::JointMode::Position, target);
    }
    const auto report = plant->command(c);
    for (std::size_t j : report.clamped) {
      std::fprintf(stderr, "rhr perceive: %s clamped to its limits\n", names[j].c_str());
    }
  };
  hold(0, 0);
  for (int i = 0; i < 250; ++i) plant->step(0.002);
  if (pan_deg != 0 || tilt_deg != 0) {
    hold(pan_deg, tilt_deg);
    for (int i = 0; i < 250; ++i) plant->step(0.002);
  }

  const auto model = sdk::RobotModel::from_urdf_string(plant->robot_description(), "the robot");
  const auto pair = sdk::find_stereo_pair(plant->cameras(), model, plant->joint_names(),
                                          plant->sensors().encoders);
  const sdk::StereoFrame frame = sdk::capture_stereo_frame(*plant, model, pair);

  sdk::Params vision_params;
  if (o.has("--colours")) {
    vision_params.set("colours", std::filesystem::absolute(o.get("--colours")).string());
  }
  const std::string plugin = o.get("--plugin", "colour_blobs");
  core::ComponentHandle vision_handle =
      make(loader, plugin, sdk::Kind::Perception, vision_params, std::filesystem::current_path());
  auto* vision = vision_handle.as<sdk::Perception>();
  std::vector<sdk::CatalogueObject> catalogue;
  for (const auto& obj : objects) {
    if (!obj.dynamic) continue;
    try {
      catalogue.push_back(sdk::CatalogueObject::from_record(obj.record));
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "rhr perceive: catalogue: %s\n", e.what());
    }
  }
  for (const auto& problem : vision->set_catalogue(catalogue)) {
    std::fprintf(stderr, "rhr perceive: catalogue: %s\n", problem.c_str());
  }
  const auto detections = vision->detect(frame);
  const Eigen::Isometry3d base = plant->ground_truth().base;

  if (!o.json) {
    std::printf("%zu detection(s) at t = %.3f s, head pan %.1f, tilt %.1f degrees:\n",
                detections.size(), frame.time_s, pan_deg, tilt_deg);
  }
  for (const auto& d : detections) {
    const Eigen::Vector3d world = base * d.position_base;
    const double bearing_deg = d.bearing_rad * 180 / sdk::kPi;
    if (o.json) {
      std::printf(
          "{\"object\": %s, \"class\": %s, \"position_base\": %s, \"position_world\": %s, "
          "\"distance_m\": %.4f, \"bearing_deg\": %.3f, \"box_left\": %s, \"box_right\": %s, "
          "\"confidence\": %.3f, \"sigma_m\": %.4f, \"time_s\": %.3f}\n",
          d.object_id.empty() ? "null" : json_text(d.object_id).c_str(),
          json_text(d.colour).c_str(), json_vector(d.position_base).c_str(),
          json_vector(world).c_str(), d.distance_m, bearing_deg, json_box(d.box_left).c_str(),
          json_box(d.box_right).c_str(), d.confidence, std::sqrt(d.covariance.trace()), d.time_s);
    } else {
      std::printf(
          "  %-12s %-7s distance %.3f m, bearing %+.1f deg, base (%.3f, %.3f, %.3f) m, "
          "world (%.3f, %.3f, %.3f) m, sigma %.3f m, confidence %.2f\n",
          d.object_id.empty() ? "(no object)" : d.object_id.c_str(), d.colour.c_str(), d.distance_m,
          bearing_deg, d.position_base.x(), d.position_base.y(), d.position_base.z(), world.x(),
          world.y(), world.z(), std::sqrt(d.covariance.trace()), d.confidence);
    }
  }

  if (o.has("--save-frames")) {
    const std::filesystem::path dir = o.get("--save-frames");
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec)
      throw std::runtime_error("--save-frames: cannot create " + dir.string() + ": " +
                               ec.message());
    write_png(dir / "left.png", frame.left);
    write_png(dir / "right.png", frame.right);
    cv::Mat overlay(frame.left.rows, frame.left.cols + frame.right.cols, CV_8UC3);
    frame.left.copyTo(overlay(cv::Rect(0, 0, frame.left.cols, frame.left.rows)));
    frame.right.copyTo(overlay(cv::Rect(frame.left.cols, 0, frame.right.cols, frame.right.rows)));
    for (const auto& d : detections) {
      // Catalogued objects in yellow, regions that match none in magenta.
      const cv::Vec3b colour =
          d.object_id.empty() ? cv::Vec3b(255, 0, 255) : cv::Vec3b(0, 255, 255);
      draw_box(overlay, d.box_left, colour);
      draw_box(overlay, d.box_right + cv::Point(frame.left.cols, 0), colour);
    }
    write_png(dir / "overlay.png", overlay);
    if (!o.json) std::printf("frames written to %s\n", dir.string().c_str());
  }
  return 0;
}

}  // namespace

int perceive_main(const std::vector<std::string>& args);

int perceive_main(const std::vector<std::string>& args) {
  if (std::find(args.begin(), args.end(), "--help") != args.end() ||
      std::find(args.begin(), args.end(), "-h") != args.end()) {
    std::printf("%s", kHelp);
    return 0;
  }
  std::optional<core::PluginLoader> loader;
  try {
    return perceive(parse(args), loader);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "rhr perceive: %s\n%s", e.what(), kHelp);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rhr perceive: %s\n", e.what());
    return 1;
  }
}

}  // namespace rhr::apps

extern "C" __attribute__((visibility("default"))) int rhr_perceive_main(int argc,
                                                                        const char* const* argv) {
  return rhr::apps::perceive_main(std::vector<std::string>(argv, argv + argc));
}
