#include "footsteps.hpp"

#include <algorithm>
#include <cmath>

#include "rhr/sdk/types.hpp"

namespace rhr::lipm {

namespace {
using rhr::sdk::kPi;
}

double wrap_angle(double a) { return std::remainder(a, 2 * kPi); }

FootPose middle(const FootPose& left, const FootPose& right) {
  const double d = wrap_angle(left.theta - right.theta);
  return {(left.x + right.x) / 2, (left.y + right.y) / 2, wrap_angle(right.theta + d / 2)};
}

FootPose offset(const FootPose& p, double dx, double dy) {
  const double c = std::cos(p.theta), s = std::sin(p.theta);
  return {p.x + c * dx - s * dy, p.y + s * dx + c * dy, p.theta};
}

FootPose foot_at(const FootPose& centre, Side side, double separation_m) {
  return offset(centre, 0, side == Side::Left ? separation_m / 2 : -separation_m / 2);
}

namespace {

// Both feet step to `centre` one after the other, `first` leading.
void pair(std::vector<Placement>& out, const FootPose& centre, Side first, double separation) {
  out.push_back({first, foot_at(centre, first, separation)});
  out.push_back({other(first), foot_at(centre, other(first), separation)});
}

// Turns from `centre` by `angle` in pairs of placements, each within the turn limit; the
// foot on the side of the turn leads, so the feet open rather than cross.
FootPose turn(std::vector<Placement>& out, FootPose centre, double angle, const StepLimits& l) {
  const int n = static_cast<int>(std::ceil(std::abs(angle) / l.turn_rad - 1e-9));
  for (int k = 0; k < n; ++k) {
    centre.theta = wrap_angle(centre.theta + angle / n);
    pair(out, centre, angle > 0 ? Side::Left : Side::Right, l.separation_m);
  }
  return centre;
}

// Walks from `centre` by `distance` along its heading in alternating steps of at most
// `length`, then closes the feet; returns the final centre.
FootPose straight(std::vector<Placement>& out, const FootPose& centre, double distance,
                  double length, const StepLimits& l) {
  const int n = static_cast<int>(std::ceil(std::abs(distance) / length - 1e-9));
  if (n == 0) return centre;
  const double each = distance / n;
  Side side = Side::Left;
  for (int k = 1; k <= n; ++k) {
    out.push_back({side, foot_at(offset(centre, each * k, 0), side, l.separation_m)});
    side = other(side);
  }
  const FootPose end = offset(centre, distance, 0);
  out.push_back({side, foot_at(end, side, l.separation_m)});
  return end;
}

}  // namespace

std::vector<Placement> plan_walk(const FootPose& left, const FootPose& right, int steps,
                                 double length_m, const StepLimits& limits) {
  std::vector<Placement> out;
  const FootPose c = middle(left, right);
  const double each = std::min(length_m, 2 * limits.length_m);
  Side side = Side::Left;
  const double sign = steps > 0 ? 1 : -1;
  for (int k = 1; k <= std::abs(steps); ++k) {
    out.push_back({side, foot_at(offset(c, sign * each * k, 0), side, limits.separation_m)});
    side = other(side);
  }
  out.push_back(
      {side, foot_at(offset(c, sign * each * std::abs(steps), 0), side, limits.separation_m)});
  return out;
}

std::vector<Placement> plan_sidestep(const FootPose& left, const FootPose& right, int steps,
                                     double length_m, const StepLimits& limits) {
  std::vector<Placement> out;
  FootPose c = middle(left, right);
  const double each = std::min(length_m, limits.side_m);
  for (int k = 0; k < std::abs(steps); ++k) {
    c = offset(c, 0, steps > 0 ? each : -each);
    pair(out, c, steps > 0 ? Side::Left : Side::Right, limits.separation_m);
  }
  return out;
}

std::vector<Placement> plan_turn(const FootPose& left, const FootPose& right, double angle,
                                 const StepLimits& limits) {
  std::vector<Placement> out;
  turn(out, middle(left, right), angle, limits);
  return out;
}

std::vector<Placement> plan_go_to(const FootPose& left, const FootPose& right, double x, double y,
                                  bool has_heading, double heading, const StepLimits& limits) {
  std::vector<Placement> out;
  FootPose c = middle(left, right);
  const double dx = x - c.x, dy = y - c.y;
  const double distance = std::hypot(dx, dy);
  if (distance > 1e-3) {
    // Backwards when the target is behind and near: no turn about for a short way back.
    double bearing = std::atan2(dy, dx);
    double along = distance;
    if (std::abs(wrap_angle(bearing - c.theta)) > kPi / 2 && distance < 0.3) {
      bearing = wrap_angle(bearing + kPi);
      along = -distance;
    }
    c = turn(out, c, wrap_angle(bearing - c.theta), limits);
    c = straight(out, c, along, limits.length_m, limits);
    c.x = x;
    c.y = y;
  }
  if (has_heading) turn(out, c, wrap_angle(heading - c.theta), limits);
  return out;
}

}  // namespace rhr::lipm
