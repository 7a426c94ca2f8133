#pragma once
/// @file
/// The objects of a scene file (models/scenes/README.md) as a store lists them, for
/// perception's catalogue and for checking perception against a scene.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "rhr/sdk/store.hpp"

namespace rhr::sdk {

/// A scene file that cannot be read; the message names file:line:col and the field.
class SceneReadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One solid thing of a scene: a dynamic object or a piece of static geometry.
struct SceneObject {
  /// Its id and name, its scene `attributes`, and `size` added ("x y z", m, the extents
  /// below) unless the scene gives one.
  ObjectRecord record;
  bool dynamic = false;  ///< listed under `objects:` (else `static:`)
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< as the scene places it
  /// Extents of its solids' bounding box at that pose, along the world axes, m.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  /// That box's centre in the object's own frame, m.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
};

/// Reads the `static:` and `objects:` entries of a scene file (ids, names, attributes,
/// shapes and sizes, `parts` of composites, `at` and `rpy_deg`); other keys are left to
/// the plant. SceneReadError names the file, line and column.
std::vector<SceneObject> read_scene_objects(const std::filesystem::path& scene);

}  // namespace rhr::sdk
