#pragma once
// The scene file: ground, static geometry and dynamic objects of one plant's world.
// The format is documented in models/scenes/README.md.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace rhr::plugins::simbody {

/// What a scene may hold (models/scenes/README.md states them). Beyond them a scene is
/// refused at the offending entry: the contact search and the solve are sized for these
/// (plugins/simbody/README.md has the step times they give).
inline constexpr std::size_t kMaxSceneObjects = 1000;  ///< dynamic objects
inline constexpr std::size_t kMaxSceneStatics = 1000;  ///< static bodies
inline constexpr std::size_t kMaxObjectParts = 64;     ///< solids of one composite
inline constexpr std::size_t kMaxCraters = 256;
inline constexpr double kMaxCoordinate = 1e4;   ///< m: every position (at) component, ±
inline constexpr double kMinSize = 1e-3;        ///< m: every size (length, radius)
inline constexpr double kMaxSize = 1e4;         ///< m
inline constexpr double kMinMass = 1e-4;        ///< kg: 0.1 g
inline constexpr double kMaxMass = 1e4;         ///< kg: 10 t
inline constexpr double kMaxCraterDepth = 1e3;  ///< m
inline constexpr double kMaxAngleDeg = 360;     ///< every angle (rpy_deg, yaw_deg), ±
inline constexpr std::size_t kMaxSceneBytes = 8u << 20;

/// A scene file that cannot be used; the message starts with `file:line:col:`.
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// 8-bit colour, stored in OpenCV's BGR order.
struct Colour {
  std::uint8_t b = 160, g = 160, r = 160;
};

enum class ShapeType : std::uint8_t { Box, Sphere, Cylinder };

/// A primitive solid. Boxes: `half` = half extents. Spheres: `half.x()` = radius.
/// Cylinders: axis along the shape's z, `half.x()` = radius, `half.z()` = half length.
struct Shape {
  ShapeType type = ShapeType::Box;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< in the owner's frame
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  Colour colour;

  double volume() const;
  /// Radius of a sphere around the shape's origin that contains it.
  double bounding_radius() const;
};

/// A crater: the ground is absent inside the circle and lies `depth` lower.
struct Crater {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0;
  double depth = 0;
};

struct Ground {
  bool present = true;
  Colour colour{128, 128, 128};
  double friction = 0.8;
  std::vector<Crater> craters;
};

/// A static body or a dynamic object of the scene.
struct SceneObject {
  std::string id;
  std::string name;
  double mass = 0;  ///< kg; 0 for static geometry
  std::vector<Shape> parts;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< in the world
  double friction = 0.8;
  std::map<std::string, std::string> attributes;
};

struct Scene {
  std::string name = "empty";
  std::string source = "<default>";
  Eigen::Vector3d gravity{0, 0, -9.81};
  Ground ground;
  std::vector<SceneObject> statics;
  std::vector<SceneObject> objects;
  /// Where the robot's base stands: x, y on the ground and a heading.
  Eigen::Vector2d robot_xy = Eigen::Vector2d::Zero();
  double robot_yaw = 0;
};

/// Reads a scene file. SceneError names the file, line, column and the problem.
Scene load_scene(const std::filesystem::path& path);
/// Parses scene YAML; `source` names it in errors.
Scene parse_scene(const std::string& yaml, const std::string& source);

}  // namespace rhr::plugins::simbody
