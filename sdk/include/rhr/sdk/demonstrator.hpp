#pragma once
/// @file
/// Demonstrators: sources of kinaesthetic demonstrations on a robot whose arm is passive.

#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"
#include "rhr/sdk/plant.hpp"

namespace rhr::sdk {

/// What a demonstrator does to the robot at one instant.
struct Guidance {
  std::vector<ExternalWrench> wrenches;  ///< the teacher's hand on the arm
  bool finished = false;                 ///< this demonstration is over
};

/// Contract (checked by the demonstrator contract suite): demonstration_count() > 0;
/// begin() with an index outside [0, count) throws std::out_of_range; guide() ends
/// each demonstration (finished) within its declared duration.
class Demonstrator : public Component {
 public:
  static constexpr Kind kind = Kind::Demonstrator;
  static constexpr Version interface_version{1, 0};
  static constexpr const char* interface_name = "rhr.demonstrator";
  ~Demonstrator() override;

  virtual int demonstration_count() const = 0;
  /// Upper bound on one demonstration's length, s.
  virtual double duration_s() const = 0;
  /// Starts demonstration `index` with the arm in `state`.
  virtual void begin(int index, const JointState& state) = 0;
  /// The guidance at time `t_s` since begin(), given the hand's current position.
  virtual Guidance guide(double t_s, const JointState& state,
                         const Eigen::Vector3d& hand_position) = 0;
};

}  // namespace rhr::sdk
