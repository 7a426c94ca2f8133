// Task-space states: continuous axis-angle through pi and through the identity, round
// trips back to poses, the HOAP-3 hand in a target frame, the decoupled policy.
#include <gtest/gtest.h>

#include <cmath>

#include "rhr/sdk/task_space.hpp"
#include "rhr/sdk/types.hpp"

using rhr::sdk::AxisAngle;
using rhr::sdk::continuous_axis_angle;

namespace {
using rhr::sdk::kPi;
}

TEST(AxisAngle, PrincipalValues) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 2).normalized();
  const auto a = continuous_axis_angle(Eigen::AngleAxisd(0.7, axis).toRotationMatrix());
  EXPECT_NEAR(a.angle, 0.7, 1e-12);
  EXPECT_NEAR((a.axis - axis).norm(), 0, 1e-12);
  const auto id = continuous_axis_angle(Eigen::Matrix3d::Identity());
  EXPECT_EQ(id.angle, 0);
  EXPECT_EQ(id.axis, Eigen::Vector3d::UnitZ());
  const auto half = continuous_axis_angle(Eigen::AngleAxisd(kPi, axis).toRotationMatrix());
  EXPECT_NEAR(half.angle, kPi, 1e-9);
  EXPECT_NEAR(std::abs(half.axis.dot(axis)), 1, 1e-9);
}

TEST(AxisAngle, ContinuousThroughPiAndThroughTheIdentity) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  // A rotation about one axis sweeping from 0.2 rad through pi to 5 rad, then back down
  // through the identity to -1 rad: a naive conversion jumps twice.
  std::vector<double> angles;
  for (double t = 0.2; t < 5.0; t += 0.01) angles.push_back(t);
  for (double t = 5.0; t > -1.0; t -= 0.01) angles.push_back(t);
  AxisAngle prev;
  bool have = false;
  for (double t : angles) {
    const auto a = continuous_axis_angle(Eigen::AngleAxisd(t, axis).toRotationMatrix(),
                                         have ? &prev : nullptr);
    if (have) {
      EXPECT_LT((a.axis - prev.axis).norm(), 1e-6) << "axis jumped at " << t;
      EXPECT_LT(std::abs(a.angle - prev.angle), 0.011) << "angle jumped at " << t;
    }
    // Same rotation as asked for.
    EXPECT_TRUE(Eigen::AngleAxisd(a.angle, a.axis)
                    .toRotationMatrix()
                    .isApprox(Eigen::AngleAxisd(t, axis).toRotationMatrix(), 1e-9))
        << t;
    prev = a;
    have = true;
  }
  EXPECT_NEAR(prev.angle, -1.0, 0.011);
}

TEST(TaskSpace, Hoap3HandInTheTargetFrameRoundTrips) {
  const auto model = rhr::sdk::RobotModel::from_urdf_file(RHR_TEST_MODELS_DIR "/hoap3/hoap3.urdf");
  rhr::sdk::JointTrajectory tr;
  tr.id = 3;
  const int n = 50;
  tr.time_s = Eigen::VectorXd::LinSpaced(n, 0, 1);
  tr.q = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(model.dof()), n);
  const auto sp = static_cast<Eigen::Index>(*model.joint_index("r_shoulder_pitch"));
  const auto el = static_cast<Eigen::Index>(*model.joint_index("r_elbow"));
  for (int i = 0; i < n; ++i) {
    tr.q(sp, i) = 1.2 * i / (n - 1);
    tr.q(el, i) = -0.8 * i / (n - 1);
  }
  tr.q =
      tr.q.colwise() + model.clamp(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.dof())));
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translate(Eigen::Vector3d(0.15, -0.1, 0.05));
  target.rotate(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
  for (auto coords : {rhr::sdk::OrientationCoordinates::AxisAngle,
                      rhr::sdk::OrientationCoordinates::RotationVector}) {
    const auto set = rhr::sdk::to_task_space(model, "r_hand_tip", {tr}, target,
                                             rhr::sdk::TaskSpaceParts::Both, coords);
    ASSERT_EQ(set.demos.size(), 1u);
    EXPECT_EQ(set.demos[0].id, 3);
    EXPECT_EQ(set.state_names.size(),
              coords == rhr::sdk::OrientationCoordinates::AxisAngle ? 7u : 6u);
    for (int i = 0; i < n; i += 7) {
      const Eigen::Isometry3d back = rhr::sdk::task_space_pose(
          set.demos[0].position.col(i), target, rhr::sdk::TaskSpaceParts::Both, coords);
      EXPECT_TRUE(back.isApprox(model.link_pose(tr.q.col(i), "r_hand_tip"), 1e-9)) << i;
    }
  }
  EXPECT_THROW(rhr::sdk::to_task_space(model, "tail", {tr}, target, rhr::sdk::TaskSpaceParts::Both,
                                       rhr::sdk::OrientationCoordinates::AxisAngle),
               std::out_of_range);
  tr.q.conservativeResize(3, n);
  EXPECT_THROW(
      rhr::sdk::to_task_space(model, "r_hand_tip", {tr}, target, rhr::sdk::TaskSpaceParts::Position,
                              rhr::sdk::OrientationCoordinates::AxisAngle),
      std::invalid_argument);
}

namespace {
class Linear : public rhr::sdk::Policy {
 public:
  Linear(std::size_t d, double rate) : d_(d), rate_(rate) {}
  std::size_t dimension() const override { return d_; }
  Eigen::VectorXd velocity(const Eigen::VectorXd& x) const override { return -rate_ * x; }

 private:
  std::size_t d_;
  double rate_;
};
}  // namespace

TEST(DecoupledPolicy, RunsBothPartsSideBySide) {
  rhr::sdk::DecoupledPolicy p(std::make_shared<Linear>(3, 1.0), std::make_shared<Linear>(4, 2.0));
  EXPECT_EQ(p.dimension(), 7u);
  Eigen::VectorXd x = Eigen::VectorXd::Ones(7);
  const auto v = p.velocity(x);
  EXPECT_DOUBLE_EQ(v[0], -1);
  EXPECT_DOUBLE_EQ(v[6], -2);
  EXPECT_THROW(p.velocity(Eigen::VectorXd::Ones(6)), std::invalid_argument);
}
