// The footstep planner and the preview controller on their own.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "footsteps.hpp"
#include "preview_control.hpp"

namespace {

using rhr::lipm::PreviewControl;

// The cart-table CoM settles on a constant reference far from the origin, on Earth and on
// the Moon, although 1.6 s of preview holds only part of the gains' weight on the Moon.
TEST(PreviewControl, TheCentreOfMassSettlesOnTheReferenceAnywhere) {
  for (const double g : {9.81, 1.62}) {
    const PreviewControl pc(0.01, 0.27, g, 1.6);
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    const std::vector<double> future(pc.horizon(), 3.0);  // 3 m from the origin
    for (int k = 0; k < 1000; ++k) x = PreviewControl::advance(x, pc.jerk(x, future.data()), 0.01);
    EXPECT_NEAR(x[0], 3.0, 1e-4) << "g " << g;
    EXPECT_NEAR(pc.zmp(x), 3.0, 1e-4) << "g " << g;
    if (g < 2) {
      EXPECT_LT(pc.captured(), 0.99) << "the Moon's preview is short of weight";
    } else {
      EXPECT_GT(pc.captured(), 0.999);
    }
    std::printf("g %.2f: the 1.6 s preview holds %.2f %% of the gains' weight\n", g,
                100 * pc.captured());
  }
}

// A stepping reference: the ZMP of the model stays within a few mm of it.
TEST(PreviewControl, TheModelZmpFollowsASteppingReference) {
  const PreviewControl pc(0.01, 0.27, 1.62, 1.6);
  const auto ref = [](int k) { return k < 100 ? 0.0 : 0.05 * ((k - 100) / 80 + 1); };
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  std::vector<double> future(pc.horizon());
  double worst = 0;
  for (int k = 0; k < 1200; ++k) {
    for (std::size_t j = 0; j < future.size(); ++j) future[j] = ref(k + 1 + static_cast<int>(j));
    x = PreviewControl::advance(x, pc.jerk(x, future.data()), 0.01);
    if (k > 150) worst = std::max(worst, std::abs(pc.zmp(x) - ref(k + 1)));
  }
  EXPECT_LT(worst, 0.02) << "within 2 cm of a reference that steps 5 cm every 0.8 s";
}

TEST(Footsteps, TurningOpensTheFeetAndNeverCrossesThem) {
  using namespace rhr::lipm;
  const StepLimits limits;
  const FootPose left = foot_at({0, 0, 0}, Side::Left, limits.separation_m);
  const FootPose right = foot_at({0, 0, 0}, Side::Right, limits.separation_m);
  for (const double angle : {1.57, -1.57, 3.14}) {
    FootPose l = left, r = right;
    for (const auto& p : plan_turn(left, right, angle, limits)) {
      (p.side == Side::Left ? l : r) = p.to;
      // The left foot stays on the left of the right one, in the right foot's frame.
      const double c = std::cos(r.theta), s = std::sin(r.theta);
      EXPECT_GT(-s * (l.x - r.x) + c * (l.y - r.y), 0.05) << "angle " << angle;
      EXPECT_LE(std::abs(wrap_angle(l.theta - r.theta)), limits.turn_rad + 1e-9);
    }
    EXPECT_NEAR(wrap_angle(middle(l, r).theta - angle), 0, 1e-9);
  }
}

}  // namespace
