#include "rhr/sdk/scene_objects.hpp"

#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <fstream>
#include <sstream>

#include "rhr/sdk/types.hpp"

namespace rhr::sdk {
namespace {

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& field,
                         const std::string& why) const {
    std::ostringstream os;
    os << source_;
    const YAML::Mark m = at.Mark();
    if (m.line >= 0) os << ':' << m.line + 1 << ':' << m.column + 1;
    os << ": " << field << ": " << why;
    throw SceneReadError(os.str());
  }

  std::vector<double> numbers(const YAML::Node& n, const std::string& field, std::size_t min_len,
                              std::size_t max_len) const {
    if (!n.IsSequence() || n.size() < min_len || n.size() > max_len) {
      fail(n, field,
           "expected " + std::to_string(min_len) +
               (min_len == max_len ? "" : " to " + std::to_string(max_len)) + " numbers");
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < n.size(); ++i) {
      double v = 0;
      try {
        v = n[i].as<double>();
      } catch (const YAML::Exception&) {
        fail(n[i], field, "expected a number");
      }
      if (!std::isfinite(v)) fail(n[i], field, "must be finite");
      out.push_back(v);
    }
    return out;
  }

  Eigen::Isometry3d pose(const YAML::Node& owner, const std::string& field) const {
    Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
    if (owner["at"]) {
      const auto p = numbers(owner["at"], field + ".at", 3, 3);
      x.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    }
    if (owner["rpy_deg"]) {
      const auto r = numbers(owner["rpy_deg"], field + ".rpy_deg", 3, 3);
      const double k = kPi / 180;
      x.linear() = (Eigen::AngleAxisd(r[2] * k, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(r[1] * k, Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(r[0] * k, Eigen::Vector3d::UnitX()))
                       .toRotationMatrix();
    }
    return x;
  }

  // Adds the corners of one solid (in the owner's frame, at `x`) to `corners`.
  void solid(const YAML::Node& n, const std::string& field, const Eigen::Isometry3d& x,
             std::vector<Eigen::Vector3d>& corners) const {
    if (!n["shape"] || !n["size"]) fail(n, field, "needs a shape and a size");
    const std::string shape = n["shape"].as<std::string>();
    Eigen::Vector3d half;
    if (shape == "box") {
      const auto v = numbers(n["size"], field + ".size", 3, 3);
      half = 0.5 * Eigen::Vector3d(v[0], v[1], v[2]);
    } else if (shape == "sphere") {
      const auto v = numbers(n["size"], field + ".size", 1, 1);
      half = Eigen::Vector3d::Constant(v[0]);
    } else if (shape == "cylinder") {
      const auto v = numbers(n["size"], field + ".size", 2, 2);
      half = Eigen::Vector3d(v[0], v[0], 0.5 * v[1]);
    } else {
      fail(n["shape"], field + ".shape", "unknown shape '" + shape + "'");
    }
    if ((half.array() <= 0).any()) fail(n["size"], field + ".size", "sizes must be positive");
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d s(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1);
      corners.push_back(x * half.cwiseProduct(s));
    }
  }

  SceneObject object(const YAML::Node& n, const std::string& field, bool dynamic) const {
    if (!n.IsMap()) fail(n, field, "expected a mapping");
    if (!n["id"]) fail(n, field, "missing 'id'");
    SceneObject o;
    o.dynamic = dynamic;
    o.record.id = n["id"].as<std::string>();
    o.record.name = n["name"] ? n["name"].as<std::string>() : o.record.id;
    if (const YAML::Node a = n["attributes"]) {
      if (!a.IsMap()) fail(a, field + ".attributes", "expected a mapping");
      for (const auto& kv : a) {
        o.record.attributes[kv.first.as<std::string>()] = kv.second.as<std::string>();
      }
    }
    o.pose = pose(n, field);
    std::vector<Eigen::Vector3d> corners;  // in the object's frame
    if (n["shape"] && n["shape"].as<std::string>() == "composite") {
      const YAML::Node parts = n["parts"];
      if (!parts || !parts.IsSequence() || parts.size() == 0) {
        fail(n, field + ".parts", "a composite needs a list of parts");
      }
      for (std::size_t i = 0; i < parts.size(); ++i) {
        const std::string pf = field + ".parts[" + std::to_string(i) + "]";
        solid(parts[i], pf, pose(parts[i], pf), corners);
      }
    } else {
      solid(n, field, Eigen::Isometry3d::Identity(), corners);
    }
    Eigen::Vector3d lo = corners.front(), hi = corners.front();
    Eigen::Vector3d wlo = o.pose.linear() * lo, whi = wlo;
    for (const auto& c : corners) {
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
      const Eigen::Vector3d w = o.pose.linear() * c;
      wlo = wlo.cwiseMin(w);
      whi = whi.cwiseMax(w);
    }
    o.centre = 0.5 * (lo + hi);
    o.size = whi - wlo;
    if (o.record.attributes.count("size") == 0) {
      std::ostringstream s;
      s.precision(6);
      s << o.size.x() << ' ' << o.size.y() << ' ' << o.size.z();
      o.record.attributes["size"] = s.str();
    }
    return o;
  }

  std::vector<SceneObject> read(const YAML::Node& root) const {
    if (!root.IsMap()) fail(root, "(file)", "expected a scene mapping");
    std::vector<SceneObject> out;
    for (const auto& [key, dynamic] : {std::pair<const char*, bool>{"static", false},
                                       std::pair<const char*, bool>{"objects", true}}) {
      const YAML::Node list = root[key];
      if (!list) continue;
      if (!list.IsSequence()) fail(list, key, "expected a list");
      for (std::size_t i = 0; i < list.size(); ++i) {
        out.push_back(object(list[i], std::string(key) + "[" + std::to_string(i) + "]", dynamic));
      }
    }
    return out;
  }

 private:
  std::string source_;
};

}  // namespace

std::vector<SceneObject> read_scene_objects(const std::filesystem::path& scene) {
  std::ifstream in(scene, std::ios::binary);
  if (!in) throw SceneReadError(scene.string() + ": cannot open the scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(ss.str());
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << scene.string();
    if (e.mark.line >= 0) os << ':' << e.mark.line + 1 << ':' << e.mark.column + 1;
    os << ": not valid YAML: " << e.msg;
    throw SceneReadError(os.str());
  }
  try {
    return Reader(scene.string()).read(root);
  } catch (const YAML::Exception& e) {
    throw SceneReadError(scene.string() + ": " + e.msg);
  }
}

}  // namespace rhr::sdk
