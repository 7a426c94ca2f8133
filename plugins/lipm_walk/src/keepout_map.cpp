#include "keepout_map.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <set>
#include <sstream>

#include "rhr/sdk/input_limits.hpp"
#include "rhr/sdk/paths.hpp"
#include "rhr/sdk/types.hpp"

namespace rhr::lipm {

namespace {

constexpr std::uintmax_t kMaxMapBytes = 1 << 20;
constexpr double kMaxCoordinateM = 10000;  // 10 km
constexpr double kMaxRadiusM = 1000;
using rhr::sdk::kPi;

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
    throw MapError(os.str());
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

  KeepOutMap map(const YAML::Node& root) const {
    if (!root.IsDefined() || root.IsNull()) {
      throw MapError(source_ + ": empty; a keep-out map has rhr_keepout_map: 1 and circles");
    }
    only_keys(root, "map", {"rhr_keepout_map", "frame", "circles"});
    const YAML::Node version = root["rhr_keepout_map"];
    if (!version) fail(root, "rhr_keepout_map", "missing (this reader reads version 1)");
    if (number(version, "rhr_keepout_map") != 1) {
      fail(version, "rhr_keepout_map", "version " + version.Scalar() + " is not 1");
    }
    if (const YAML::Node frame = root["frame"]) {
      if (!frame.IsScalar() || frame.Scalar() != "odometry") {
        fail(frame, "frame", "the only frame is 'odometry'");
      }
    }
    KeepOutMap out;
    out.source = source_;
    const YAML::Node circles = root["circles"];
    if (!circles) fail(root, "circles", "missing");
    if (!circles.IsSequence()) fail(circles, "circles", "expected a list of circles");
    if (circles.size() > kMaxKeepOuts) {
      fail(circles, "circles",
           std::to_string(circles.size()) + " circles; the limit is " +
               std::to_string(kMaxKeepOuts));
    }
    for (std::size_t i = 0; i < circles.size(); ++i) {
      const YAML::Node c = circles[i];
      const std::string path = "circles[" + std::to_string(i) + "]";
      only_keys(c, path, {"name", "at", "radius"});
      KeepOut k;
      k.name = path;
      if (const YAML::Node name = c["name"]) {
        if (!name.IsScalar()) fail(name, path + ".name", "expected text");
        k.name = name.Scalar();
      }
      const YAML::Node at = c["at"];
      if (!at) fail(c, path + ".at", "missing");
      if (!at.IsSequence() || at.size() != 2) fail(at, path + ".at", "expected [x, y] in metres");
      for (std::size_t j = 0; j < 2; ++j) {
        const double v = number(at[j], path + ".at");
        if (std::abs(v) > kMaxCoordinateM) {
          fail(at[j], path + ".at", at[j].Scalar() + " is out of range: within ±10 km");
        }
        k.centre[static_cast<Eigen::Index>(j)] = v;
      }
      const YAML::Node radius = c["radius"];
      if (!radius) fail(c, path + ".radius", "missing");
      k.radius = number(radius, path + ".radius");
      if (!(k.radius > 0)) fail(radius, path + ".radius", radius.Scalar() + " must be positive");
      if (k.radius > kMaxRadiusM) {
        fail(radius, path + ".radius", radius.Scalar() + " is out of range: at most 1 km");
      }
      out.circles.push_back(k);
    }
    return out;
  }

 private:
  std::string source_;
};

// Distance from `c` to the segment a–b.
double segment_distance(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                        const Eigen::Vector2d& c) {
  const Eigen::Vector2d d = b - a;
  const double l2 = d.squaredNorm();
  const double s = l2 > 0 ? std::clamp((c - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (a + s * d - c).norm();
}

}  // namespace

KeepOutMap parse_keepout_map(const std::string& yaml, const std::string& source) {
  if (yaml.size() > kMaxMapBytes) {
    throw MapError(source + ": map is " + std::to_string(yaml.size()) + " bytes; the limit is " +
                   sdk::byte_size_text(kMaxMapBytes));
  }
  if (const auto problem = sdk::check_yaml_nesting(yaml)) throw MapError(problem->str(source));
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << source;
    if (e.mark.line >= 0) os << ':' << e.mark.line + 1 << ':' << e.mark.column + 1;
    os << ": not valid YAML: " << e.msg;
    throw MapError(os.str());
  }
  try {
    return Reader(source).map(root);
  } catch (const YAML::Exception& e) {
    throw MapError(source + ": " + e.what());
  }
}

KeepOutMap load_keepout_map(const std::filesystem::path& path) {
  std::string text;
  try {
    text = sdk::read_data_file(path, kMaxMapBytes);
  } catch (const sdk::DataFileError& e) {
    throw MapError(std::string(e.what()) + " (a keep-out map)");
  }
  if (text.find('\0') != std::string::npos) {
    throw MapError(path.string() + ": binary data; not a keep-out map");
  }
  return parse_keepout_map(text, path.string());
}

const KeepOut* keepout_at(const KeepOutMap& map, const Eigen::Vector2d& p, double clearance) {
  for (const auto& c : map.circles) {
    if ((p - c.centre).norm() < c.radius + clearance) return &c;
  }
  return nullptr;
}

std::optional<std::vector<Eigen::Vector2d>> plan_path(const KeepOutMap& map,
                                                      const Eigen::Vector2d& from,
                                                      const Eigen::Vector2d& to, double clearance) {
  // Each circle grown by the clearance; one that holds `from` shrinks to leave it outside.
  std::vector<std::pair<Eigen::Vector2d, double>> obstacles;
  for (const auto& c : map.circles) {
    double r = c.radius + clearance;
    const double d = (from - c.centre).norm();
    if (d < r) r = std::max(c.radius, d - 1e-6);
    obstacles.emplace_back(c.centre, r);
  }
  const auto clear = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    for (const auto& [centre, r] : obstacles) {
      if (segment_distance(a, b, centre) < r - 1e-9) return false;
    }
    return true;
  };
  if (clear(from, to)) return std::vector<Eigen::Vector2d>{to};
  // The visibility graph of polygons circumscribing the grown circles (12 corners each,
  // 2 % further out, so that the polygon's sides stay outside the circle).
  constexpr int kCorners = 12;
  std::vector<Eigen::Vector2d> nodes{from, to};
  for (const auto& [centre, r] : obstacles) {
    const double out = 1.02 * r / std::cos(kPi / kCorners);
    for (int k = 0; k < kCorners; ++k) {
      const double a = 2 * kPi * k / kCorners;
      const Eigen::Vector2d p = centre + out * Eigen::Vector2d(std::cos(a), std::sin(a));
      bool inside = false;
      for (const auto& [c2, r2] : obstacles) inside = inside || (p - c2).norm() < r2;
      if (!inside) nodes.push_back(p);
    }
  }
  // Dijkstra from node 0 to node 1, edges tested when reached.
  const std::size_t n = nodes.size();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<std::size_t> prev(n, n);
  std::vector<bool> done(n, false);
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  dist[0] = 0;
  open.push({0, 0});
  while (!open.empty()) {
    const auto [d, u] = open.top();
    open.pop();
    if (done[u]) continue;
    done[u] = true;
    if (u == 1) break;
    for (std::size_t v = 1; v < n; ++v) {
      if (done[v]) continue;
      const double nd = d + (nodes[v] - nodes[u]).norm();
      if (nd < dist[v] && clear(nodes[u], nodes[v])) {
        dist[v] = nd;
        prev[v] = u;
        open.push({nd, v});
      }
    }
  }
  if (!done[1]) return std::nullopt;
  std::vector<Eigen::Vector2d> path;
  for (std::size_t v = 1; v != 0; v = prev[v]) path.push_back(nodes[v]);
  std::reverse(path.begin(), path.end());
  return path;
}

}  // namespace rhr::lipm
