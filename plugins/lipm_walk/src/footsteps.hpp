#pragma once
// Footstep planning on flat ground: where each foot lands, in the odometry frame.

#include <vector>

namespace rhr::lipm {

/// A foot on the ground: the centre of its sole and its heading.
struct FootPose {
  double x = 0, y = 0, theta = 0;
};

enum class Side { Left, Right };

inline Side other(Side s) { return s == Side::Left ? Side::Right : Side::Left; }

/// One foot placement: `side` swings and lands at `to`.
struct Placement {
  Side side;
  FootPose to;
};

/// The gait limits a plan keeps to.
struct StepLimits {
  double length_m = 0.05;      ///< forward or backward step of one foot past the other
  double side_m = 0.03;        ///< sideways step
  double turn_rad = 0.3;       ///< largest change of heading between the two feet
  double separation_m = 0.09;  ///< distance between the soles' centres, sideways
};

/// The midpoint between the feet, and their mean heading.
FootPose middle(const FootPose& left, const FootPose& right);
/// `pose` moved by (dx, dy) in its own frame.
FootPose offset(const FootPose& pose, double dx, double dy);
/// Where the `side` foot stands when the robot's middle is at `centre`.
FootPose foot_at(const FootPose& centre, Side side, double separation_m);
double wrap_angle(double a);

/// Placements that walk `steps` (> 0 forward, < 0 backward) of `length_m` along the
/// current heading, then close the feet side by side.
std::vector<Placement> plan_walk(const FootPose& left, const FootPose& right, int steps,
                                 double length_m, const StepLimits& limits);
/// Placements that step `steps` (> 0 left, < 0 right) sideways by `length_m`.
std::vector<Placement> plan_sidestep(const FootPose& left, const FootPose& right, int steps,
                                     double length_m, const StepLimits& limits);
/// Placements that turn in place by `angle` (> 0 counter-clockwise).
std::vector<Placement> plan_turn(const FootPose& left, const FootPose& right, double angle,
                                 const StepLimits& limits);
/// Placements that go to (x, y) — turn towards it, walk, then turn to `heading` when given
/// (`has_heading`) — ending with the feet side by side around the target.
std::vector<Placement> plan_go_to(const FootPose& left, const FootPose& right, double x, double y,
                                  bool has_heading, double heading, const StepLimits& limits);

}  // namespace rhr::lipm
