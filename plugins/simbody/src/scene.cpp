#include "scene.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "rhr/sdk/input_limits.hpp"
#include "rhr/sdk/paths.hpp"
#include "rhr/sdk/types.hpp"

namespace rhr::plugins::simbody {
namespace {

using rhr::sdk::kPi;

const std::string kPositionRule = "positions are within ±10 km (10000 m)";
const std::string kAngleRule = "angles are within ±360 degrees";
const std::string kSizeRule = "sizes are 1 mm to 10 km";
const std::string kMassRule = "a mass is 0.1 g to 10 t (0.0001 to 10000 kg)";

// Reads one scene file, keeping the source name for every error.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& path,
                         const std::string& message) const {
    std::ostringstream os;
    os << source_;
    const YAML::Mark m = at.Mark();
    if (m.line >= 0) os << ':' << m.line + 1 << ':' << m.column + 1;
    os << ": " << path << ": " << message;
    throw SceneError(os.str());
  }

  void only_keys(const YAML::Node& map, const std::string& path,
                 const std::set<std::string>& allowed) const {
    if (!map.IsMap()) fail(map, path, "expected a mapping");
    for (const auto& kv : map) {
      const auto key = kv.first.as<std::string>();
      if (allowed.count(key) == 0) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(kv.first, path, "unknown key '" + key + "' (expected one of: " + list + ")");
      }
    }
  }

  double number(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) fail(n, path, "expected a number");
    double v = 0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, path, "'" + n.Scalar() + "' is not a number");
    }
    if (!std::isfinite(v)) fail(n, path, "must be finite");
    return v;
  }

  // A number within [lo, hi]; `rule` says the bound as users read it.
  double bounded(const YAML::Node& n, const std::string& path, double lo, double hi,
                 const std::string& rule) const {
    const double v = number(n, path);
    if (v < lo || v > hi) fail(n, path, n.Scalar() + " is out of range: " + rule);
    return v;
  }

  // Positions and angles: each element within ±limit.
  std::vector<double> bounded_numbers(const YAML::Node& n, const std::string& path, std::size_t len,
                                      double limit, const std::string& rule) const {
    auto v = numbers(n, path, len, len);
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (std::abs(v[i]) > limit) {
        fail(n[i], path + "[" + std::to_string(i) + "]",
             n[i].Scalar() + " is out of range: " + rule);
      }
    }
    return v;
  }

  std::vector<double> numbers(const YAML::Node& n, const std::string& path, std::size_t min_len,
                              std::size_t max_len) const {
    if (!n.IsSequence()) fail(n, path, "expected a list of numbers");
    if (n.size() < min_len || n.size() > max_len) {
      fail(n, path,
           "expected " +
               (min_len == max_len ? std::to_string(min_len)
                                   : std::to_string(min_len) + " to " + std::to_string(max_len)) +
               " numbers, found " + std::to_string(n.size()));
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < n.size(); ++i) {
      out.push_back(number(n[i], path + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

  std::string text(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) fail(n, path, "expected text");
    return n.Scalar();
  }

  Colour colour(const YAML::Node& n, const std::string& path) const {
    const auto v = numbers(n, path, 3, 3);
    for (std::size_t i = 0; i < 3; ++i) {
      if (v[i] < 0 || v[i] > 255) fail(n[i], path, "colour channels are 0..255 (red, green, blue)");
    }
    Colour c;
    c.r = static_cast<std::uint8_t>(std::lround(v[0]));
    c.g = static_cast<std::uint8_t>(std::lround(v[1]));
    c.b = static_cast<std::uint8_t>(std::lround(v[2]));
    return c;
  }

  Eigen::Isometry3d pose(const YAML::Node& owner, const std::string& path) const {
    Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
    if (owner["at"]) {
      const auto p = bounded_numbers(owner["at"], path + ".at", 3, kMaxCoordinate, kPositionRule);
      x.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    }
    if (owner["rpy_deg"]) {
      const auto r =
          bounded_numbers(owner["rpy_deg"], path + ".rpy_deg", 3, kMaxAngleDeg, kAngleRule);
      const double k = kPi / 180;
      x.linear() = (Eigen::AngleAxisd(r[2] * k, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(r[1] * k, Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(r[0] * k, Eigen::Vector3d::UnitX()))
                       .toRotationMatrix();
    }
    return x;
  }

  // A box, sphere or cylinder from its `shape` and `size` entries, at the owner's origin.
  Shape solid(const YAML::Node& owner, const std::string& path, const Colour& colour) const {
    if (!owner["shape"]) fail(owner, path, "missing 'shape' (box, sphere or cylinder)");
    const auto type = text(owner["shape"], path + ".shape");
    Shape s;
    s.colour = colour;
    if (!owner["size"]) fail(owner, path, "missing 'size'");
    const auto& size = owner["size"];
    std::vector<double> v;
    if (type == "box") {
      s.type = ShapeType::Box;
      v = numbers(size, path + ".size", 3, 3);  // full lengths x, y, z
      s.half = 0.5 * Eigen::Vector3d(v[0], v[1], v[2]);
    } else if (type == "sphere") {
      s.type = ShapeType::Sphere;
      v = numbers(size, path + ".size", 1, 1);  // radius
      s.half = Eigen::Vector3d(v[0], v[0], v[0]);
    } else if (type == "cylinder") {
      s.type = ShapeType::Cylinder;
      v = numbers(size, path + ".size", 2, 2);  // radius, length
      s.half = Eigen::Vector3d(v[0], v[0], 0.5 * v[1]);
    } else {
      fail(owner["shape"], path + ".shape",
           "unknown shape '" + type + "' (expected box, sphere, cylinder or composite)");
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!(v[i] > 0)) fail(size[i], path + ".size", "sizes must be positive");
      if (v[i] > kMaxSize) fail(size[i], path + ".size", "size over 10 km");
      if (v[i] < kMinSize) fail(size[i], path + ".size", "size under 1 mm");
    }
    return s;
  }

  Shape part(const YAML::Node& n, const std::string& path, const Colour& inherited) const {
    only_keys(n, path, {"shape", "size", "at", "rpy_deg", "colour"});
    Shape s = solid(n, path, n["colour"] ? colour(n["colour"], path + ".colour") : inherited);
    s.pose = pose(n, path);
    return s;
  }

  SceneObject object(const YAML::Node& n, const std::string& path, bool dynamic) const {
    std::set<std::string> keys{"id",      "name",   "shape", "size",     "at",
                               "rpy_deg", "colour", "parts", "friction", "attributes"};
    if (dynamic) keys.insert("mass");
    only_keys(n, path, keys);
    SceneObject o;
    if (!n["id"]) fail(n, path, "missing 'id'");
    o.id = text(n["id"], path + ".id");
    if (o.id.empty()) fail(n["id"], path + ".id", "ids are not empty");
    o.name = n["name"] ? text(n["name"], path + ".name") : o.id;
    o.pose = pose(n, path);
    const Colour c = n["colour"] ? colour(n["colour"], path + ".colour") : Colour{};
    if (n["friction"]) {
      o.friction = number(n["friction"], path + ".friction");
      if (o.friction < 0 || o.friction > 5) fail(n["friction"], path, "friction is 0..5");
    }
    if (!n["shape"]) fail(n, path, "missing 'shape' (box, sphere, cylinder or composite)");
    if (text(n["shape"], path + ".shape") == "composite") {
      if (!n["parts"] || !n["parts"].IsSequence() || n["parts"].size() == 0) {
        fail(n, path, "a composite needs a non-empty list 'parts'");
      }
      if (n["size"]) fail(n["size"], path + ".size", "a composite's size comes from its parts");
      if (n["parts"].size() > kMaxObjectParts) {
        fail(n["parts"][kMaxObjectParts], path + ".parts[" + std::to_string(kMaxObjectParts) + "]",
             "more than " + std::to_string(kMaxObjectParts) + " parts in one object (the limit)");
      }
      for (std::size_t i = 0; i < n["parts"].size(); ++i) {
        o.parts.push_back(part(n["parts"][i], path + ".parts[" + std::to_string(i) + "]", c));
      }
    } else {
      if (n["parts"]) fail(n["parts"], path + ".parts", "only a composite has parts");
      o.parts.push_back(solid(n, path, c));
    }
    if (dynamic) {
      if (!n["mass"]) fail(n, path, "a dynamic object needs 'mass' (kg)");
      o.mass = number(n["mass"], path + ".mass");
      if (!(o.mass > 0)) fail(n["mass"], path + ".mass", "mass must be positive");
      if (o.mass < kMinMass || o.mass > kMaxMass) {
        fail(n["mass"], path + ".mass", n["mass"].Scalar() + " is out of range: " + kMassRule);
      }
    }
    if (n["attributes"]) {
      const auto& a = n["attributes"];
      if (!a.IsMap()) fail(a, path + ".attributes", "expected a mapping of text");
      for (const auto& kv : a) {
        o.attributes[kv.first.as<std::string>()] =
            text(kv.second, path + ".attributes." + kv.first.as<std::string>());
      }
    }
    return o;
  }

  Scene scene(const YAML::Node& root) const {
    if (!root.IsMap()) fail(root, "scene", "a scene file is a mapping");
    only_keys(root, "scene",
              {"rhr_scene", "name", "gravity", "ground", "robot", "static", "objects"});
    if (!root["rhr_scene"]) fail(root, "scene", "missing 'rhr_scene: 1' (the format version)");
    const double version = number(root["rhr_scene"], "rhr_scene");
    if (version != 1) {
      fail(root["rhr_scene"], "rhr_scene",
           "format version " + root["rhr_scene"].Scalar() + " is not supported (this is 1)");
    }
    Scene s;
    s.source = source_;
    if (root["name"]) s.name = text(root["name"], "name");
    if (root["gravity"]) {
      const auto g = numbers(root["gravity"], "gravity", 3, 3);
      s.gravity = Eigen::Vector3d(g[0], g[1], g[2]);
      if (s.gravity.norm() > 1000) fail(root["gravity"], "gravity", "over 1000 m/s^2");
    }
    if (const auto& g = root["ground"]) {
      if (g.IsScalar() && g.Scalar() == "none") {
        s.ground.present = false;
      } else {
        only_keys(g, "ground", {"colour", "friction", "craters"});
        if (g["colour"]) s.ground.colour = colour(g["colour"], "ground.colour");
        if (g["friction"]) {
          s.ground.friction = number(g["friction"], "ground.friction");
          if (s.ground.friction < 0 || s.ground.friction > 5) {
            fail(g["friction"], "ground.friction", "friction is 0..5");
          }
        }
        if (const auto& cs = g["craters"]) {
          if (!cs.IsSequence()) fail(cs, "ground.craters", "expected a list");
          if (cs.size() > kMaxCraters) {
            fail(cs[kMaxCraters], "ground.craters[" + std::to_string(kMaxCraters) + "]",
                 "more than " + std::to_string(kMaxCraters) + " craters (the limit)");
          }
          for (std::size_t i = 0; i < cs.size(); ++i) {
            const std::string p = "ground.craters[" + std::to_string(i) + "]";
            only_keys(cs[i], p, {"at", "radius", "depth"});
            Crater c;
            if (!cs[i]["at"] || !cs[i]["radius"] || !cs[i]["depth"]) {
              fail(cs[i], p, "a crater needs 'at' [x, y], 'radius' and 'depth'");
            }
            const auto at =
                bounded_numbers(cs[i]["at"], p + ".at", 2, kMaxCoordinate, kPositionRule);
            c.centre = Eigen::Vector2d(at[0], at[1]);
            c.radius = number(cs[i]["radius"], p + ".radius");
            c.depth = number(cs[i]["depth"], p + ".depth");
            if (!(c.radius > 0)) fail(cs[i]["radius"], p + ".radius", "must be positive");
            if (!(c.depth > 0)) fail(cs[i]["depth"], p + ".depth", "must be positive");
            bounded(cs[i]["radius"], p + ".radius", kMinSize, kMaxSize, kSizeRule);
            bounded(cs[i]["depth"], p + ".depth", kMinSize, kMaxCraterDepth,
                    "a crater's depth is 1 mm to 1 km");
            s.ground.craters.push_back(c);
          }
        }
      }
    }
    if (const auto& r = root["robot"]) {
      only_keys(r, "robot", {"at", "yaw_deg"});
      if (r["at"]) {
        const auto at = bounded_numbers(r["at"], "robot.at", 2, kMaxCoordinate, kPositionRule);
        s.robot_xy = Eigen::Vector2d(at[0], at[1]);
      }
      if (r["yaw_deg"]) {
        s.robot_yaw =
            bounded(r["yaw_deg"], "robot.yaw_deg", -kMaxAngleDeg, kMaxAngleDeg, kAngleRule) * kPi /
            180;
      }
    }
    std::set<std::string> ids;
    auto list = [&](const char* key, bool dynamic, std::vector<SceneObject>& out) {
      const auto& l = root[key];
      if (!l) return;
      if (!l.IsSequence()) fail(l, key, "expected a list");
      const std::size_t limit = dynamic ? kMaxSceneObjects : kMaxSceneStatics;
      if (l.size() > limit) {
        fail(l[limit], std::string(key) + "[" + std::to_string(limit) + "]",
             "more than " + std::to_string(limit) + (dynamic ? " objects" : " static bodies") +
                 " (the limit of a scene; " + std::to_string(l.size()) + " given)");
      }
      for (std::size_t i = 0; i < l.size(); ++i) {
        const std::string p = std::string(key) + "[" + std::to_string(i) + "]";
        auto o = object(l[i], p, dynamic);
        if (!ids.insert(o.id).second) fail(l[i]["id"], p + ".id", "id '" + o.id + "' repeats");
        out.push_back(std::move(o));
      }
    };
    list("static", false, s.statics);
    list("objects", true, s.objects);
    return s;
  }

 private:
  std::string source_;
};

}  // namespace

double Shape::volume() const {
  switch (type) {
    case ShapeType::Box:
      return 8 * half.x() * half.y() * half.z();
    case ShapeType::Sphere:
      return 4.0 / 3.0 * kPi * half.x() * half.x() * half.x();
    case ShapeType::Cylinder:
      return kPi * half.x() * half.x() * 2 * half.z();
  }
  return 0;
}

double Shape::bounding_radius() const {
  const double local = type == ShapeType::Sphere     ? half.x()
                       : type == ShapeType::Cylinder ? std::hypot(half.x(), half.z())
                                                     : half.norm();
  return pose.translation().norm() + local;
}

Scene parse_scene(const std::string& yaml, const std::string& source) {
  if (yaml.size() > kMaxSceneBytes) {
    throw SceneError(source + ": scene is " + std::to_string(yaml.size()) + " bytes; the limit is " +
                     std::to_string(kMaxSceneBytes) + " (" + sdk::byte_size_text(kMaxSceneBytes) +
                     ")");
  }
  if (const auto problem = sdk::check_yaml_nesting(yaml)) throw SceneError(problem->str(source));
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << source;
    if (e.mark.line >= 0) os << ':' << e.mark.line + 1 << ':' << e.mark.column + 1;
    os << ": not valid YAML: " << e.msg;
    throw SceneError(os.str());
  }
  try {
    return Reader(source).scene(root);
  } catch (const YAML::Exception& e) {
    throw SceneError(source + ": " + e.what());
  }
}

Scene load_scene(const std::filesystem::path& path) {
  std::string text;
  try {
    text = sdk::read_data_file(path, kMaxSceneBytes);
  } catch (const sdk::DataFileError& e) {
    throw SceneError(std::string(e.what()) + " (a scene file)");
  }
  if (text.find('\0') != std::string::npos) {
    throw SceneError(path.string() + ": binary data; not a scene file");
  }
  return parse_scene(text, path.string());
}

}  // namespace rhr::plugins::simbody
