#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "rhr/sdk/kinematics.hpp"
#include "rhr_test/temp_dir.hpp"

using rhr::sdk::KinematicsError;
using rhr::sdk::RobotModel;

namespace {

// A planar two-link arm: shoulder at the origin rotating about z, links of 0.3 and 0.2 m
// along x, and a tool frame at the tip.
const char* const kArm = R"(<robot name="arm">
  <link name="base"/>
  <link name="upper"><inertial><mass value="2"/><origin xyz="0.15 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="fore"><inertial><mass value="1"/><origin xyz="0.1 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool"/>
  <link name="slider_link"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" velocity="2" effort="3"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="0.5" velocity="2" effort="3"/></joint>
  <joint name="tip" type="fixed"><parent link="fore"/><child link="tool"/><origin xyz="0.2 0 0"/></joint>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="slider_link"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.1" velocity="0.5" effort="10"/></joint>
</robot>)";

Eigen::VectorXd q3(double a, double b, double c) {
  Eigen::VectorXd q(3);
  q << a, b, c;
  return q;
}

}  // namespace

TEST(RobotModel, JointsInDepthFirstOrderWithLimits) {
  auto m = RobotModel::from_urdf_string(kArm, "arm");
  ASSERT_EQ(m.dof(), 3u);
  EXPECT_EQ(m.joint_names(), (std::vector<std::string>{"shoulder", "elbow", "slide"}));
  EXPECT_EQ(m.root_link(), "base");
  EXPECT_DOUBLE_EQ(m.joint_limits()[1].lower, -2);
  EXPECT_DOUBLE_EQ(m.joint_limits()[2].velocity, 0.5);
  EXPECT_EQ(m.chain("tool"), (std::vector<std::size_t>{0, 1}));
  EXPECT_TRUE(m.has_link("tool"));
  EXPECT_FALSE(m.has_link("hand"));
}

TEST(RobotModel, ForwardKinematicsMatchesGeometry) {
  auto m = RobotModel::from_urdf_string(kArm, "arm");
  const double a = 0.4, b = -0.7;
  auto tool = m.link_pose(q3(a, b, 0.05), "tool");
  EXPECT_NEAR(tool.translation().x(), 0.3 * std::cos(a) + 0.2 * std::cos(a + b), 1e-12);
  EXPECT_NEAR(tool.translation().y(), 0.3 * std::sin(a) + 0.2 * std::sin(a + b), 1e-12);
  EXPECT_NEAR(tool.translation().z(), 0, 1e-12);
  auto slider = m.link_pose(q3(a, b, 0.05), "slider_link");
  EXPECT_NEAR(slider.translation().y(), 0.05, 1e-12);
  auto all = m.forward_kinematics(q3(a, b, 0.05));
  auto idx = *m.link_index("tool");
  EXPECT_TRUE(all[idx].isApprox(tool, 1e-12));
}

TEST(RobotModel, JacobianMatchesFiniteDifferences) {
  auto m = RobotModel::from_urdf_string(kArm, "arm");
  const Eigen::VectorXd q = q3(0.3, -0.4, 0.02);
  const Eigen::Vector3d point(0.01, 0.02, 0.03);
  auto jac = m.jacobian(q, "tool", point);
  const double h = 1e-7;
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    Eigen::VectorXd qp = q, qm = q;
    qp[j] += h;
    qm[j] -= h;
    Eigen::Vector3d dp =
        (m.link_pose(qp, "tool") * point - m.link_pose(qm, "tool") * point) / (2 * h);
    EXPECT_NEAR((jac.block<3, 1>(0, j) - dp).norm(), 0, 1e-6) << "joint " << j;
  }
  // The slide is off the tool's chain.
  EXPECT_EQ(jac.col(2).norm(), 0);
  EXPECT_NEAR(jac(5, 0), 1, 1e-12);
}

TEST(RobotModel, ClampAndLimitsAndMass) {
  auto m = RobotModel::from_urdf_string(kArm, "arm");
  auto c = m.clamp(q3(3, -3, 1));
  EXPECT_DOUBLE_EQ(c[0], 1.5);
  EXPECT_DOUBLE_EQ(c[1], -2);
  EXPECT_DOUBLE_EQ(c[2], 0.1);
  EXPECT_FALSE(m.within_limits(q3(3, 0, 0)));
  EXPECT_TRUE(m.within_limits(q3(1.5, 0, 0)));
  EXPECT_DOUBLE_EQ(m.total_mass(), 3);
  auto com = m.center_of_mass(q3(0, 0, 0));
  EXPECT_NEAR(com.x(), (2 * 0.15 + 1 * 0.4) / 3, 1e-12);
}

TEST(RobotModel, ErrorsNameTheSource) {
  try {
    RobotModel::from_urdf_string("<robot", "broken.urdf");
    FAIL();
  } catch (const KinematicsError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.urdf: not a valid URDF"), std::string::npos)
        << e.what();
  }
  const std::string floating =
      R"(<robot name="f"><link name="w"/><link name="b"/><joint name="free" type="floating">
         <parent link="w"/><child link="b"/></joint></robot>)";
  try {
    RobotModel::from_urdf_string(floating, "floating.urdf");
    FAIL();
  } catch (const KinematicsError& e) {
    EXPECT_NE(std::string(e.what()).find("'free' is floating or planar"), std::string::npos);
  }
  EXPECT_THROW(RobotModel::from_urdf_file("/no/such/robot.urdf"), KinematicsError);
  auto m = RobotModel::from_urdf_string(kArm, "arm");
  EXPECT_THROW(m.link_pose(q3(0, 0, 0), "nope"), std::out_of_range);
  EXPECT_THROW(m.link_pose(Eigen::VectorXd::Zero(2), "tool"), std::invalid_argument);
}

// tinyxml, URDF's parser, recursed once per element without a limit: 200,000 nested
// elements (600 KB) overflowed the stack of whatever read the model.
TEST(RobotModel, DeepElementsAreAnErrorNotACrash) {
  std::string deep = "<robot name=\"r\">\n  <link name=\"a\">";
  for (int i = 0; i < 200000; ++i) deep += "<visual>";
  try {
    RobotModel::from_urdf_string(deep, "deep.urdf");
    FAIL() << "read";
  } catch (const KinematicsError& e) {
    EXPECT_EQ(std::string(e.what()), "deep.urdf:2:" + std::to_string(18 + 62 * 8) +
                                         ": nesting is too deep: more than 64 levels of elements");
  }
}

TEST(RobotModel, OversizedDescriptionsAreRefusedUnread) {
  const std::string big(rhr::sdk::kMaxUrdfBytes + 1, ' ');
  try {
    RobotModel::from_urdf_string(big, "big.urdf");
    FAIL() << "read";
  } catch (const KinematicsError& e) {
    EXPECT_EQ(std::string(e.what()),
              "big.urdf: robot description is 16777217 bytes; the limit is 16777216 (16 MiB)");
  }
  rhr_test::TempDir dir;
  const auto file = dir.path() / "big.urdf";
  std::ofstream(file).close();
  std::filesystem::resize_file(file, std::uintmax_t{1} << 32);  // sparse: nothing is written
  try {
    RobotModel::from_urdf_file(file);
    FAIL() << "read";
  } catch (const KinematicsError& e) {
    EXPECT_EQ(std::string(e.what()),
              "robot description " + file.string() +
                  ": file is 4294967296 bytes; the limit is 16777216 (16 MiB)");
  }
}

// A chain of links is walked without recursion: 20,000 links one below the other once
// overflowed the stack.
TEST(RobotModel, LongChainsAreWalkedWithoutRecursion) {
  std::string chain = "<robot name=\"snake\"><link name=\"l0\"/>";
  const int n = 20000;
  for (int i = 1; i <= n; ++i) {
    const std::string link = "l" + std::to_string(i);
    chain += "<link name=\"" + link + "\"/><joint name=\"j" + std::to_string(i) +
             "\" type=\"continuous\"><parent link=\"l" + std::to_string(i - 1) +
             "\"/><child link=\"" + link + "\"/><axis xyz=\"0 0 1\"/></joint>";
  }
  chain += "</robot>";
  const RobotModel m = RobotModel::from_urdf_string(chain, "snake.urdf");
  ASSERT_EQ(m.dof(), static_cast<std::size_t>(n));
  EXPECT_EQ(m.joint_names().front(), "j1");
  EXPECT_EQ(m.joint_names().back(), "j" + std::to_string(n));
  EXPECT_EQ(m.link_names().back(), "l" + std::to_string(n));
}

// Found by the fuzz target: urdfdom hangs each child under its parent as it reads, so a
// loop of joints kept itself alive (a leak) when a later joint was refused, and the walk
// from the root never ended (a stack overflow, then with an explicit stack bad_alloc).
TEST(RobotModel, JointLoopsAndSecondParentsAreRefused) {
  const auto joint = [](const std::string& name, const std::string& parent,
                        const std::string& child) {
    return "<joint name=\"" + name + "\" type=\"continuous\"><parent link=\"" + parent +
           "\"/><child link=\"" + child + "\"/><axis xyz=\"0 0 1\"/></joint>";
  };
  const std::string links = "<link name=\"l0\"/><link name=\"l1\"/><link name=\"l2\"/>";
  struct Case {
    std::string joints;
    std::string message;
  };
  const std::vector<Case> cases = {
      {joint("j1", "l0", "l1") + joint("j2", "l1", "l2") + joint("j3", "l2", "l1"),
       "loop.urdf: link 'l1' is the child of two joints, 'j1' and 'j3'; a kinematic tree gives "
       "each link one parent"},
      {joint("j1", "l1", "l2") + joint("j2", "l2", "l1"),
       "loop.urdf: joint 'j2' closes a loop through link 'l1'; a kinematic tree has none"},
      {joint("j1", "l0", "l0"),
       "loop.urdf: joint 'j1' closes a loop through link 'l0'; a kinematic tree has none"},
      // The loop, then a joint urdfdom refuses: the case that leaked.
      {joint("j1", "l1", "l2") + joint("j2", "l2", "l1") + "<joint name=\"j9\" type=\"fixed\"/>",
       "loop.urdf: joint 'j2' closes a loop through link 'l1'; a kinematic tree has none"},
  };
  for (const auto& c : cases) {
    try {
      RobotModel::from_urdf_string("<robot name=\"r\">" + links + c.joints + "</robot>",
                                   "loop.urdf");
      ADD_FAILURE() << "read " << c.joints;
    } catch (const KinematicsError& e) {
      EXPECT_EQ(std::string(e.what()), c.message);
    }
  }
}

TEST(Hoap3, ModelHas28JointsAndPublishedMass) {
  auto m = RobotModel::from_urdf_file(RHR_TEST_MODELS_DIR "/hoap3/hoap3.urdf");
  EXPECT_EQ(m.dof(), 28u);
  EXPECT_NEAR(m.total_mass(), 8.8, 0.3);
  for (const char* frame : {"r_camera", "l_camera", "imu_link", "r_sole_fl", "l_sole_rr",
                            "r_grip_sensor", "l_hand_tip"}) {
    EXPECT_TRUE(m.has_link(frame)) << frame;
  }
  // The cameras are 6 cm apart (seed §2.1 stereo pair).
  Eigen::VectorXd q = Eigen::VectorXd::Zero(28);
  const double baseline =
      (m.link_pose(q, "r_camera").translation() - m.link_pose(q, "l_camera").translation()).norm();
  EXPECT_NEAR(baseline, 0.06, 1e-9);
  for (const auto& lim : m.joint_limits()) {
    EXPECT_LT(lim.lower, lim.upper);
    EXPECT_GT(lim.velocity, 0);
    EXPECT_GT(lim.effort, 0);
  }
}
