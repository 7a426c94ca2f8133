#pragma once
// Keep-out areas for go-to: circles in the odometry frame, read from a YAML file, and the
// shortest way around them.
//
//   rhr_keepout_map: 1
//   frame: odometry
//   circles:
//     - { name: first crater, at: [3.2, 0.45], radius: 0.30 }

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace rhr::lipm {

/// A map file that cannot be used: the message names the file, line and column and why.
class MapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct KeepOut {
  std::string name;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0;
};

struct KeepOutMap {
  std::string source;
  std::vector<KeepOut> circles;
};

constexpr std::size_t kMaxKeepOuts = 100;

/// Parses a map's text; `source` names it in errors.
KeepOutMap parse_keepout_map(const std::string& yaml, const std::string& source);
/// Reads and parses a map file (a regular file of at most 1 MiB).
KeepOutMap load_keepout_map(const std::filesystem::path& path);

/// The keep-out area `p` is inside, with the robot's `clearance` added to each radius.
const KeepOut* keepout_at(const KeepOutMap& map, const Eigen::Vector2d& p, double clearance);

/// The shortest way from `from` to `to` that keeps `clearance` from every circle: its
/// corners after `from`, ending with `to`; nullopt when no way exists. Circles that
/// already hold `from` (the robot stands within the clearance) shrink to leave it out.
std::optional<std::vector<Eigen::Vector2d>> plan_path(const KeepOutMap& map,
                                                      const Eigen::Vector2d& from,
                                                      const Eigen::Vector2d& to, double clearance);

}  // namespace rhr::lipm
