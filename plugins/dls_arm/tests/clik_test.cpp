// The CLIK solver alone, on the HOAP-3 model: the quaternion error, damping that grows at a
// singularity, the velocity limits, the limits and the offline inverse kinematics.
#include <gtest/gtest.h>

#include <cmath>

#include "clik.hpp"
#include "rhr/sdk/kinematics.hpp"

namespace {

using rhr::dls::ArmClik;
using rhr::dls::ClikOptions;
using rhr::dls::Vector6d;

class Clik : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = std::make_unique<rhr::sdk::RobotModel>(
        rhr::sdk::RobotModel::from_urdf_file(RHR_SOURCE_DIR "/models/hoap3/hoap3.urdf"));
    std::vector<std::size_t> joints;
    for (const char* j :
         {"r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow", "r_wrist"}) {
      joints.push_back(*model_->joint_index(j));
    }
    clik_ = std::make_unique<ArmClik>(*model_, joints, "r_hand_tip", ClikOptions{});
    q_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model_->dof()));
  }
  std::size_t joint(const char* name) const { return *model_->joint_index(name); }
  bool arm_within_limits(const Eigen::VectorXd& q) const {
    for (std::size_t j : clik_->joints()) {
      const auto& l = model_->joint_limits()[j];
      const double v = q[static_cast<Eigen::Index>(j)];
      if (v < l.lower || v > l.upper) return false;
    }
    return true;
  }

  std::unique_ptr<rhr::sdk::RobotModel> model_;
  std::unique_ptr<ArmClik> clik_;
  Eigen::VectorXd q_;
};

TEST(OrientationError, IsTheRotationVectorForSmallErrorsAndTakesTheShortWay) {
  const Eigen::Quaterniond a(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond b(Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d e = rhr::dls::orientation_error(a, b);
  EXPECT_NEAR(e.z(), 2 * std::sin(0.025), 1e-12);
  EXPECT_NEAR(e.head<2>().norm(), 0, 1e-12);
  // The same rotation with the quaternion's other sign gives the same error.
  Eigen::Quaterniond minus = a;
  minus.coeffs() = -minus.coeffs();
  EXPECT_LT((rhr::dls::orientation_error(minus, b) - e).norm(), 1e-12);
  EXPECT_LT(rhr::dls::orientation_error(a, a).norm(), 1e-15);
}

TEST_F(Clik, FollowsATwistWithTheArmBent) {
  q_[static_cast<Eigen::Index>(joint("r_shoulder_pitch"))] = 0.6;
  q_[static_cast<Eigen::Index>(joint("r_elbow"))] = -1.0;
  Vector6d twist = Vector6d::Zero();
  twist.head<3>() = Eigen::Vector3d(0.02, 0.0, 0.01);
  const auto step = clik_->solve(q_, twist, true);
  EXPECT_FALSE(step.speed_limited);
  // The Jacobian maps the answer back to the twist (no damping far from a singularity).
  const rhr::sdk::Jacobian j = model_->jacobian(q_, "r_hand_tip");
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < clik_->joints().size(); ++k) {
    v += j.col(static_cast<Eigen::Index>(clik_->joints()[k])).head<3>() *
         step.qdot[static_cast<Eigen::Index>(k)];
  }
  EXPECT_LT((v - twist.head<3>()).norm(), 1e-6);
  EXPECT_LT(step.damping, 1e-4);
}

TEST_F(Clik, DampingGrowsAtTheStretchedArmsSingularity) {
  // Hanging straight down, the arm cannot move its hand along itself: a singularity.
  Vector6d twist = Vector6d::Zero();
  twist.head<3>() = Eigen::Vector3d(0, 0, 0.5);  // straight up along the arm
  const auto stretched = clik_->solve(q_, twist, true);
  EXPECT_LT(stretched.min_singular, 1e-6);
  EXPECT_NEAR(stretched.damping, ClikOptions{}.max_damping, 1e-6);
  EXPECT_TRUE(stretched.qdot.allFinite());
  EXPECT_LE(stretched.qdot.cwiseAbs().maxCoeff(), ClikOptions{}.max_joint_speed_rad_s + 1e-12);
  q_[static_cast<Eigen::Index>(joint("r_elbow"))] = -1.2;
  const auto bent = clik_->solve(q_, twist, true);
  EXPECT_GT(bent.min_singular, stretched.min_singular);
  EXPECT_LT(bent.damping, stretched.damping);
}

TEST_F(Clik, ScalesToTheJointSpeedLimit) {
  q_[static_cast<Eigen::Index>(joint("r_elbow"))] = -1.0;
  Vector6d fast = Vector6d::Zero();
  fast.head<3>() = Eigen::Vector3d(5, 0, 0);  // 5 m/s
  const auto step = clik_->solve(q_, fast, true);
  EXPECT_TRUE(step.speed_limited);
  EXPECT_NEAR(step.qdot.cwiseAbs().maxCoeff(), ClikOptions{}.max_joint_speed_rad_s, 1e-9);
}

TEST_F(Clik, InverseKinematicsReachesAPoseAndStaysInTheLimits) {
  Eigen::VectorXd goal_q = q_;
  goal_q[static_cast<Eigen::Index>(joint("r_shoulder_pitch"))] = 0.9;
  goal_q[static_cast<Eigen::Index>(joint("r_shoulder_yaw"))] = 0.3;
  goal_q[static_cast<Eigen::Index>(joint("r_elbow"))] = -0.8;
  goal_q[static_cast<Eigen::Index>(joint("r_wrist"))] = 0.4;
  const Eigen::Isometry3d target = clik_->tip_pose(goal_q);
  const Eigen::VectorXd q = clik_->inverse(q_, target, false);
  const Eigen::Isometry3d got = clik_->tip_pose(q);
  EXPECT_LT((got.translation() - target.translation()).norm(), 1e-3);
  EXPECT_LT(Eigen::AngleAxisd(got.linear().transpose() * target.linear()).angle(), 0.02);
  EXPECT_TRUE(arm_within_limits(q));
  // Out of reach: the nearest pose, limits kept.
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(1.0, -0.1, 0.1);
  const Eigen::VectorXd qf = clik_->inverse(q_, far, true);
  EXPECT_TRUE(arm_within_limits(qf));
  EXPECT_GT((clik_->tip_pose(qf).translation() - far.translation()).norm(), 0.5);
}

}  // namespace
