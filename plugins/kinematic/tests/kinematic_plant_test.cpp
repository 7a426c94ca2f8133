// The kinematic plant beyond its contract: the HOAP-3 model, rate limits, velocity mode.
// The plugin's own source is linked in statically (RHR_STATIC_COMPONENTS).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/plant.hpp"

namespace {

struct Fixture {
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  rhr::core::ComponentHandle handle;
  rhr::sdk::Plant* plant = nullptr;

  explicit Fixture(rhr::sdk::Params overrides = {}) {
    handle = loader.create("kinematic", rhr::sdk::Kind::Plant);
    plant = handle.as<rhr::sdk::Plant>();
    rhr::sdk::ComponentContext ctx;
    ctx.role = "test";
    ctx.name = "plant";
    ctx.base_dir = RHR_TEST_MODELS_DIR;
    overrides.apply_defaults(handle.info().parameters);
    plant->configure(ctx, overrides);
  }
};

}  // namespace

TEST(KinematicPlant, LoadsTheHoap3AndStartsWithinLimits) {
  Fixture f;
  ASSERT_EQ(f.plant->joint_names().size(), 28u);
  const auto model = rhr::sdk::RobotModel::from_urdf_string(f.plant->robot_description());
  EXPECT_TRUE(model.within_limits(f.plant->joint_state().position));
  // The knee's lower limit is above zero, so the zero pose is clamped into it.
  const std::size_t knee = f.plant->joint_index("r_knee");
  EXPECT_NEAR(f.plant->joint_state().position[static_cast<Eigen::Index>(knee)],
              f.plant->joint_limits()[knee].lower, 1e-12);
  EXPECT_EQ(f.plant->capabilities(), 0u);
}

TEST(KinematicPlant, PositionTargetsAreReachedAtTheVelocityLimit) {
  rhr::sdk::Params p;
  p.set("speed_scale", 0.5);
  Fixture f(p);
  const std::size_t pan = f.plant->joint_index("head_pan");
  const double vmax = f.plant->joint_limits()[pan].velocity * 0.5;
  rhr::sdk::JointCommand c;
  c.add(pan, rhr::sdk::JointMode::Position, 0.5);
  EXPECT_TRUE(f.plant->command(c).clamped.empty());
  f.plant->step(0.01);
  EXPECT_NEAR(f.plant->joint_state().position[static_cast<Eigen::Index>(pan)], vmax * 0.01, 1e-12);
  EXPECT_NEAR(f.plant->joint_state().velocity[static_cast<Eigen::Index>(pan)], vmax, 1e-9);
  for (int i = 0; i < 100; ++i) f.plant->step(0.01);
  EXPECT_NEAR(f.plant->joint_state().position[static_cast<Eigen::Index>(pan)], 0.5, 1e-12);
  EXPECT_NEAR(f.plant->time_s(), 1.01, 1e-9);
}

TEST(KinematicPlant, VelocityModeStopsAtTheLimit) {
  Fixture f;
  const std::size_t pan = f.plant->joint_index("head_pan");
  const auto lim = f.plant->joint_limits()[pan];
  rhr::sdk::JointCommand c;
  c.add(pan, rhr::sdk::JointMode::Velocity, 100.0);  // clamped to the velocity limit
  auto report = f.plant->command(c);
  ASSERT_EQ(report.clamped.size(), 1u);
  for (int i = 0; i < 1000; ++i) f.plant->step(0.001);
  EXPECT_DOUBLE_EQ(f.plant->joint_state().position[static_cast<Eigen::Index>(pan)], lim.upper);
  EXPECT_DOUBLE_EQ(f.plant->joint_state().velocity[static_cast<Eigen::Index>(pan)], 0);
}

TEST(KinematicPlant, GroundTruthLinkPosesFollowForwardKinematics) {
  Fixture f;
  const auto model = rhr::sdk::RobotModel::from_urdf_string(f.plant->robot_description());
  const auto q = f.plant->joint_state().position;
  EXPECT_TRUE(f.plant->ground_truth_link_pose("r_hand_tip")
                  .isApprox(model.link_pose(q, "r_hand_tip"), 1e-12));
  EXPECT_THROW(f.plant->ground_truth_link_pose("tail"), std::out_of_range);
}

TEST(KinematicPlant, BadParametersAreClearErrors) {
  rhr::sdk::Params p;
  p.set("initial", std::vector<double>{0.1, 0.2});
  EXPECT_THROW(
      {
        try {
          Fixture f(p);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("'initial' has 2 angles; the model has 28"),
                    std::string::npos);
          throw;
        }
      },
      std::invalid_argument);
  rhr::sdk::Params m;
  m.set("model", std::string("no/such/robot.urdf"));
  EXPECT_THROW(Fixture f(m), std::runtime_error);
}

// The model file was read whole, whatever its size, before the URDF reader's own limit.
TEST(KinematicPlant, AnOversizedModelIsRefusedUnread) {
  const auto big = std::filesystem::temp_directory_path() /
                   ("rhr_kinematic_big_" + std::to_string(::getpid()) + ".urdf");
  std::ofstream(big).close();
  std::filesystem::resize_file(big, std::uintmax_t{1} << 32);  // sparse: nothing is written
  rhr::sdk::Params p;
  p.set("model", big.string());
  try {
    Fixture f(p);
    ADD_FAILURE() << "configured";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              big.string() +
                  ": file is 4294967296 bytes; the limit is 16777216 (16 MiB) (the robot model)");
  }
  std::filesystem::remove(big);
}
