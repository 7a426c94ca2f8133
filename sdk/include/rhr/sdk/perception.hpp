#pragma once
/// @file
/// Perception: a stereo pair from the head cameras -> the catalogued objects seen in it,
/// located in 3-D with their uncertainty.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"
#include "rhr/sdk/types.hpp"

namespace rhr::sdk {

struct ObjectRecord;

/// Where the ground is, seen from the robot's base frame: the points p with
/// up·p = −base_height_m. Unknown (known == false) when the robot cannot tell, e.g. no
/// sole touches the floor.
struct GroundPlane {
  bool known = false;
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  ///< unit, against gravity
  double base_height_m = 0;                       ///< the base origin's height above it
};

/// Both head images taken at one instant, with everything needed to turn pixels into
/// positions in the robot's base frame. The runtime builds it from Plant::render of the two
/// head cameras (capture_stereo_frame in stereo_capture.hpp).
///
/// Camera frames follow CameraInfo: optical axis +x, image right −y, image down −z. In a
/// rectified pair the right camera sits at −baseline along the left camera's y (to the
/// image right), with the same orientation and intrinsics; a pair that is not rectified is
/// still valid, and a perception component rectifies it from the extrinsics.
struct StereoFrame {
  double time_s = 0;    ///< capture time (the plant's clock)
  cv::Mat left, right;  ///< CV_8UC3, BGR, same size, as CameraInfo says
  CameraInfo left_info, right_info;
  /// The right camera's pose in the left camera's frame (the left→right extrinsics).
  Eigen::Isometry3d right_in_left = Eigen::Isometry3d::Identity();
  /// The left camera's pose in the robot's base frame at capture time (head pan and tilt
  /// change it).
  Eigen::Isometry3d left_in_base = Eigen::Isometry3d::Identity();
  GroundPlane ground;

  /// Distance between the optical centres, m.
  double baseline_m() const { return right_in_left.translation().norm(); }
};

/// One object perception can recognise: the store's object record, as perception reads it.
struct CatalogueObject {
  std::string id;      ///< the store's object id ("antenna")
  std::string name;    ///< for people
  std::string colour;  ///< its colour class, a name of the perception's colour file
  /// Colour classes its other parts show (the antenna's white ball): blobs of these next
  /// to it are merged into it.
  std::vector<std::string> part_colours;
  /// Extents of its bounding box, m: x and y horizontal, z up. Zero: unknown (then only
  /// colour, aspect-free checks apply).
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  std::string shape;  ///< free text ("antenna", "cup", "box")
  std::string tag;    ///< free text ("AR:7")

  /// Reads a record's attributes `colour`, `part_colours` (names separated by blanks or
  /// commas), `shape`, `tag` and `size` ("x y z" in metres, or one number for a cube). A
  /// malformed size throws std::invalid_argument naming the object and the attribute; a
  /// missing colour is left empty (set_catalogue reports it).
  static CatalogueObject from_record(const ObjectRecord& record);
};

/// An object seen in a stereo frame.
struct Detection {
  /// The catalogued object it is, or empty for a blob of a colour class that matches no
  /// catalogued object.
  std::string object_id;
  std::string colour;            ///< its colour class
  cv::Rect box_left, box_right;  ///< px, inside each image
  /// Position in the robot's base frame (the centre of what the cameras see of it), m.
  Eigen::Vector3d position_base = Eigen::Vector3d::Zero();
  /// Covariance of position_base, m², symmetric positive semi-definite.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double distance_m = 0;   ///< horizontal distance from the base origin: hypot(x, y)
  double bearing_rad = 0;  ///< atan2(y, x) in the base frame: 0 ahead, positive to the left
  double confidence = 0;   ///< [0, 1]
  double time_s = 0;       ///< the frame's capture time
};

/// Contract (checked by the perception contract suite):
/// - detect() refuses with std::invalid_argument, naming the field: an empty image,
///   images of different sizes or types or not CV_8UC3, image sizes that disagree with
///   CameraInfo, a focal length that is not positive and finite, a baseline that is zero
///   or not finite, non-finite extrinsics;
/// - a uniform image (also saturated white or black) gives no detection;
/// - every number of a detection is finite, its boxes lie inside the images, its
///   confidence in [0, 1], its covariance symmetric with a non-negative diagonal, and its
///   time the frame's;
/// - the same frame and catalogue give the same detections, and detect() leaves the frame
///   unchanged.
///
/// Interface 2.0 replaced 1.0's StereoFrame (baseline only, positions in the camera frame)
/// and label-only detections; a 1.x perception plugin is refused by the loader.
class Perception : public Component {
 public:
  static constexpr Kind kind = Kind::Perception;
  static constexpr Version interface_version{2, 0};
  static constexpr const char* interface_name = "rhr.perception";
  ~Perception() override;

  /// The objects to recognise, replacing any earlier catalogue. Returns one message per
  /// object that cannot be recognised (no colour, a colour class it does not know, a
  /// repeated id), naming the object and the field; those are never reported, the others
  /// are. Never throws for a bad entry.
  virtual std::vector<std::string> set_catalogue(const std::vector<CatalogueObject>& objects) = 0;

  virtual std::vector<Detection> detect(const StereoFrame& frame) = 0;

  /// A robot role runs detect() on frames of its plant at this rate of graph time (10 Hz)
  /// unless the graph sets the component's `rate:`; tick() itself has nothing to do.
  double default_rate_hz() const override { return 10; }
};

}  // namespace rhr::sdk
