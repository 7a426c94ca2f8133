// Physics the simbody plant must get right: standing, passive joints, resting objects,
// gravity, grasping, sensors, determinism, and clear errors for bad robot models.
#include <gtest/gtest.h>

#include <cmath>

#include "rhr/sdk/kinematics.hpp"
#include "sim_fixture.hpp"
#include "stepping.hpp"

namespace {

using rhr::plugins::simbody::ModelError;
using rhr::plugins::simbody::parse_scene;
using rhr::plugins::simbody::Scene;
using rhr::plugins::simbody::World;
using rhr::sdk::JointCommand;
using rhr::sdk::JointMode;
using rhr_sim_test::hoap3_options;
using rhr_sim_test::hoap3_urdf;
using rhr_sim_test::PlantFixture;
using rhr_sim_test::standing;

World make_world(const std::string& scene_yaml, const Eigen::VectorXd& q = {}) {
  const auto urdf = hoap3_urdf();
  const auto model = rhr::sdk::RobotModel::from_urdf_string(urdf);
  const Eigen::VectorXd q0 = q.size() ? q : standing(model.joint_names());
  return World(urdf, "hoap3.urdf", parse_scene(scene_yaml, "test-scene"), hoap3_options(), q0);
}

void run(World& w, double seconds, double h = 1e-3) {
  const long n = std::lround(seconds / h);
  for (long i = 0; i < n; ++i) w.step(h);
}

std::size_t joint(const World& w, const std::string& name) {
  const auto& names = w.joint_names();
  return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
}

TEST(SimbodyPhysics, Hoap3StandsTenSecondsInItsHomePosture) {
  World w = make_world("rhr_scene: 1\n");
  run(w, 0.3);  // settle onto the soles
  const Eigen::Vector3d com0 = w.robot_com();
  double worst_pen = 0, worst_limit = 0;
  for (int i = 0; i < 97; ++i) {
    run(w, 0.1);
    worst_pen = std::max(worst_pen, w.max_penetration());
    const auto q = w.joint_state().position;
    for (Eigen::Index j = 0; j < q.size(); ++j) {
      const auto& l = w.joint_limits()[static_cast<std::size_t>(j)];
      worst_limit = std::max({worst_limit, q[j] - l.upper, l.lower - q[j]});
    }
  }
  const Eigen::Vector3d drift = w.robot_com() - com0;
  EXPECT_LT(drift.norm(), 0.01) << "centre of mass drifted " << drift.transpose();
  EXPECT_LT(worst_pen, 0.002) << "soles sank into the floor";
  EXPECT_LT(worst_limit, 1e-3) << "a joint went beyond its limits";
  const auto s = w.sensors();
  double total = 0;
  for (const auto& c : s.contacts) {
    EXPECT_TRUE(c.in_contact) << c.name << " lost contact while standing";
    total += c.normal_force_n;
  }
  EXPECT_NEAR(total, 8.952 * 9.81, 0.03 * 8.952 * 9.81) << "the soles carry the robot's weight";
  ASSERT_TRUE(s.imu);
  EXPECT_NEAR(s.imu->linear_acceleration.z(), 9.81, 0.3) << "a robot at rest reads +g upwards";
  EXPECT_LT(s.imu->angular_velocity.norm(), 0.02);
  EXPECT_GT(w.ground_truth().base.translation().z(), 0.25) << "the robot fell";
}

TEST(SimbodyPhysics, PassiveArmFallsUnderGravity) {
  World w = make_world("rhr_scene: 1\n");
  const std::size_t pitch = joint(w, "r_shoulder_pitch");
  const auto limits = w.joint_limits()[pitch];
  // Raise the arm forward (the positive or negative side, whichever the model allows).
  const double raised = std::abs(limits.upper) > std::abs(limits.lower) ? 1.3 : -1.3;
  JointCommand c;
  c.add(pitch, JointMode::Position, raised);
  w.command(c);
  run(w, 1.5);
  const double held = w.joint_state().position[static_cast<Eigen::Index>(pitch)];
  EXPECT_NEAR(held, raised, 0.05) << "the servo holds the arm up";
  JointCommand passive;
  for (const char* j : {"r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow",
                        "r_wrist", "r_gripper"}) {
    passive.add(joint(w, j), JointMode::Passive, 0);
  }
  w.command(passive);
  run(w, 0.1);
  const double after_100ms = w.joint_state().position[static_cast<Eigen::Index>(pitch)];
  // Free fall of a pendulum: it starts moving at once and swings well down within 0.1 s.
  EXPECT_LT(std::abs(after_100ms), std::abs(held) - 0.05);
  run(w, 2.5);
  EXPECT_LT(std::abs(w.joint_state().position[static_cast<Eigen::Index>(pitch)]), 0.5)
      << "the passive arm hangs down";
}

const char* kDropScene = R"(rhr_scene: 1
objects:
  - { id: block, mass: 0.2, shape: box, size: [0.05, 0.05, 0.05], at: [0.6, 0.4, 0.30], rpy_deg: [10, 20, 5] }
  - { id: ball, mass: 0.1, shape: sphere, size: [0.03], at: [0.6, -0.4, 0.4] }
  - { id: can, mass: 0.15, shape: cylinder, size: [0.03, 0.08], at: [0.9, 0.0, 0.25] }
)";

TEST(SimbodyPhysics, DroppedObjectsComeToRestOnTheFloorWithoutSinkingOrJitter) {
  World w = make_world(kDropScene);
  run(w, 2.0);
  double worst_pen = 0;
  const auto before = w.ground_truth().objects;
  for (int i = 0; i < 10; ++i) {
    run(w, 0.05);
    worst_pen = std::max(worst_pen, w.max_penetration());
  }
  const auto after = w.ground_truth().objects;
  EXPECT_LT(worst_pen, 0.002);
  for (const char* id : {"block", "ball", "can"}) {
    const auto moved = (after.at(id).translation() - before.at(id).translation()).norm();
    EXPECT_LT(moved, 2e-4) << id << " still moves (jitter) after 2 s";
  }
  EXPECT_NEAR(after.at("block").translation().z(), 0.025, 0.002);
  EXPECT_NEAR(after.at("ball").translation().z(), 0.03, 0.002);
  EXPECT_NEAR(after.at("can").translation().z(), 0.04, 0.002) << "the can lands upright";
}

// Time for a sphere dropped at height h to touch the ground, from the shipped scene's gravity.
double fall_time(const std::string& scene_file) {
  Scene scene = rhr::plugins::simbody::load_scene(scene_file);
  rhr::plugins::simbody::SceneObject ball;
  ball.id = "probe";
  ball.mass = 0.1;
  rhr::plugins::simbody::Shape s;
  s.type = rhr::plugins::simbody::ShapeType::Sphere;
  s.half.setConstant(0.02);
  ball.parts.push_back(s);
  ball.pose.translation() = Eigen::Vector3d(-0.6, 0.6, 0.52);
  scene.objects.push_back(ball);
  const auto urdf = hoap3_urdf();
  World w(urdf, "hoap3.urdf", scene, hoap3_options(),
          standing(rhr::sdk::RobotModel::from_urdf_string(urdf).joint_names()));
  const double h = 2e-4;
  double prev_z = 0.5, t = 0;
  for (int i = 0; i < 20000; ++i) {
    w.step(h);
    const double z = w.ground_truth().objects.at("probe").translation().z() - 0.02;
    if (z <= 0) return t + h * prev_z / (prev_z - z);  // interpolate the crossing
    prev_z = z;
    t += h;
  }
  return -1;
}

TEST(SimbodyPhysics, FallTimeOnTheMoonAndInTheLabScalesWithGravity) {
  const double moon = fall_time(RHR_TEST_MODELS_DIR "/scenes/moon.yaml");
  const double lab = fall_time(RHR_TEST_MODELS_DIR "/scenes/lab.yaml");
  ASSERT_GT(moon, 0);
  ASSERT_GT(lab, 0);
  EXPECT_NEAR(lab, std::sqrt(2 * 0.5 / 9.81), 0.01 * lab);
  EXPECT_NEAR(moon / lab, std::sqrt(9.81 / 1.62), 0.01 * std::sqrt(9.81 / 1.62));
}

TEST(SimbodyPhysics, GraspedSpoonStaysInTheHandWhileTheArmSwingsAtTopSpeed) {
  const auto urdf = hoap3_urdf();
  const auto model = rhr::sdk::RobotModel::from_urdf_string(urdf);
  Eigen::VectorXd q = standing(model.joint_names());
  const auto gripper = *model.joint_index("r_gripper");
  q[static_cast<Eigen::Index>(gripper)] = 0.6;  // open
  // Find where the hand is, then build the scene with the spoon resting on two posts there.
  Eigen::Isometry3d tip;
  {
    World probe(urdf, "hoap3.urdf", parse_scene("rhr_scene: 1\n", "empty"), hoap3_options(), q);
    tip = probe.frame_pose("r_hand_tip");
  }
  const Eigen::Vector3d p = tip.translation();
  const double bottom = p.z() - 0.003;
  std::ostringstream yaml;
  yaml << "rhr_scene: 1\nstatic:\n"
       << "  - { id: rear_post, shape: box, size: [0.025, 0.03, " << bottom << "], at: ["
       << p.x() - 0.0475 << ", " << p.y() << ", " << bottom / 2 << "] }\n"
       << "  - { id: front_post, shape: box, size: [0.05, 0.03, " << bottom << "], at: ["
       << p.x() + 0.065 << ", " << p.y() << ", " << bottom / 2 << "] }\n"
       << "objects:\n  - id: spoon\n    mass: 0.03\n    shape: composite\n    parts:\n"
       << "      - { shape: box, size: [0.10, 0.012, 0.006], at: [0, 0, 0.003] }\n"
       << "      - { shape: box, size: [0.035, 0.026, 0.008], at: [0.065, 0, 0.004] }\n"
       << "    at: [" << p.x() << ", " << p.y() << ", " << bottom << "]\n";
  World w(urdf, "hoap3.urdf", parse_scene(yaml.str(), "grasp-scene"), hoap3_options(), q);
  run(w, 0.3);
  JointCommand close;
  close.add(gripper, JointMode::Position, 0.0);
  w.command(close);
  run(w, 0.3);
  ASSERT_EQ(w.held_object(0), "spoon") << "closing the hand on the spoon grasps it";
  EXPECT_TRUE(w.sensors().grips[0].holding);
  const auto rel = [&] {
    return w.frame_pose("r_hand_tip").inverse() * w.ground_truth().objects.at("spoon");
  };
  const Eigen::Isometry3d grip = rel();
  // Swing the shoulder back and forth at the servo's top speed.
  const std::size_t pitch = joint(w, "r_shoulder_pitch");
  const auto& l = w.joint_limits()[pitch];
  double worst = 0, fastest = 0;
  for (int swing = 0; swing < 4; ++swing) {
    JointCommand c;
    c.add(pitch, JointMode::Position, swing % 2 == 0 ? 0.8 * (l.upper > 0 ? 1.5 : -1.5) : 0.0);
    w.command(c);
    for (int i = 0; i < 500; ++i) {
      w.step(1e-3);
      worst = std::max(worst, (rel().translation() - grip.translation()).norm());
      fastest =
          std::max(fastest, std::abs(w.joint_state().velocity[static_cast<Eigen::Index>(pitch)]));
    }
  }
  EXPECT_EQ(w.held_object(0), "spoon");
  EXPECT_LT(worst, 1e-3) << "the spoon slipped in the hand";
  EXPECT_GT(fastest, 0.8 * l.velocity) << "the arm did not swing at top speed";
  // Opening releases it onto the posts; the hand then moves away without it.
  JointCommand open;
  open.add(gripper, JointMode::Position, 0.8);
  w.command(open);
  run(w, 0.5);
  EXPECT_EQ(w.held_object(0), "");
  // Swing the arm sideways, clear of the posts.
  const std::size_t roll = joint(w, "r_shoulder_roll");
  const auto& lr = w.joint_limits()[roll];
  const Eigen::Vector3d hand0 = w.frame_pose("r_hand_tip").translation();
  const Eigen::Vector3d spoon0 = w.ground_truth().objects.at("spoon").translation();
  JointCommand sideways;
  sideways.add(roll, JointMode::Position,
               0.5 * (std::abs(lr.lower) > lr.upper ? lr.lower : lr.upper));
  w.command(sideways);
  run(w, 1.0);
  EXPECT_GT((w.frame_pose("r_hand_tip").translation() - hand0).norm(), 0.05);
  EXPECT_LT((w.ground_truth().objects.at("spoon").translation() - spoon0).norm(), 0.005)
      << "the released spoon stays on its posts";
  EXPECT_NEAR(spoon0.z(), bottom, 0.01);
}

TEST(SimbodyPhysics, AnExternalWrenchMovesAPassiveArm) {
  World w = make_world("rhr_scene: 1\n");
  run(w, 0.2);
  JointCommand passive;
  for (const char* j : {"r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow"}) {
    passive.add(joint(w, j), JointMode::Passive, 0);
  }
  w.command(passive);
  const double before = w.frame_pose("r_hand_tip").translation().x();
  rhr::sdk::ExternalWrench guide;
  guide.link = "r_hand";
  guide.wrench.force = Eigen::Vector3d(1.5, 0, 0.5);  // the teacher pulls the hand forward
  guide.duration_s = 0.5;
  w.apply_wrench(guide);
  run(w, 0.5);
  EXPECT_GT(w.frame_pose("r_hand_tip").translation().x() - before, 0.03);
  EXPECT_THROW(w.apply_wrench({"no_such_link", {}, {}, 0}), std::out_of_range);
  rhr::sdk::ExternalWrench bad = guide;
  bad.wrench.force.x() = std::nan("");
  EXPECT_THROW(w.apply_wrench(bad), std::invalid_argument);
}

TEST(SimbodyPhysics, SameGraphSameTrajectoryBitForBit) {
  auto trajectory = [] {
    World w = make_world(kDropScene);
    JointCommand c;
    c.add(joint(w, "r_shoulder_pitch"), JointMode::Position, 0.7);
    c.add(joint(w, "l_elbow"), JointMode::Velocity, 0.5);
    w.command(c);
    std::vector<double> out;
    for (int i = 0; i < 600; ++i) {
      w.step(1e-3);
      if (i % 50 == 0) {
        const auto q = w.joint_state().position;
        out.insert(out.end(), q.data(), q.data() + q.size());
        const Eigen::Vector3d b = w.ground_truth().objects.at("block").translation();
        out.insert(out.end(), b.data(), b.data() + 3);
      }
    }
    return out;
  };
  const auto a = trajectory();
  const auto b = trajectory();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "sample " << i;
}

TEST(SimbodyPhysics, NonFiniteCommandsNeverEnterTheSimulation) {
  World w = make_world("rhr_scene: 1\n");
  const auto q0 = w.joint_state().position;
  JointCommand c;
  c.add(0, JointMode::Position, 0.1);
  c.add(1, JointMode::Torque, std::numeric_limits<double>::infinity());
  EXPECT_THROW(w.command(c), std::invalid_argument);
  JointCommand out_of_range;
  out_of_range.add(99, JointMode::Position, 0);
  EXPECT_THROW(w.command(out_of_range), std::out_of_range);
  run(w, 0.1);
  EXPECT_TRUE(w.joint_state().position.allFinite());
  EXPECT_NEAR(w.joint_state().position[0], q0[0], 0.01) << "the rejected command was applied";
}

TEST(SimbodyPhysics, BadRobotModelsAreClearErrors) {
  const auto urdf = hoap3_urdf();
  const Scene empty = parse_scene("rhr_scene: 1\n", "empty");
  const auto expect_error = [&](const std::string& text, const std::string& fragment) {
    try {
      World w(text, "broken.urdf", empty, hoap3_options(), Eigen::VectorXd());
      ADD_FAILURE() << "no error; expected one mentioning '" << fragment << "'";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("broken.urdf"), std::string::npos) << e.what();
    }
  };
  expect_error("<robot name='x'><link name='a'>", "broken.urdf");
  // The finger without an inertia, then with zero mass.
  const auto start = urdf.find("<link name=\"r_finger\">");
  ASSERT_NE(start, std::string::npos);
  const auto in0 = urdf.find("<inertial>", start);
  const auto in1 = urdf.find("</inertial>", start) + std::string("</inertial>").size();
  std::string no_inertia = urdf;
  no_inertia.erase(in0, in1 - in0);
  expect_error(no_inertia, "r_gripper");
  std::string massless = urdf;
  const auto mass_at = massless.find("<mass value=\"0.03\"/>", start);
  ASSERT_NE(mass_at, std::string::npos);
  massless.replace(mass_at, std::string("<mass value=\"0.03\"/>").size(), "<mass value=\"0\"/>");
  expect_error(massless, "massless");
}

TEST(SimbodyPlant, PlantApiReportsSensorsCamerasAndGroundTruth) {
  rhr::sdk::Params p;
  p.set("scene", std::string("scenes/lab.yaml"));
  PlantFixture f(p);
  auto& plant = *f.plant;
  EXPECT_EQ(plant.joint_names().size(), 28u);
  f.run(0.5);
  const auto s = plant.sensors();
  EXPECT_EQ(s.contacts.size(), 8u);
  EXPECT_EQ(s.grips.size(), 2u);
  EXPECT_NEAR(s.time_s, 0.5, 1e-12);
  const auto truth = plant.ground_truth();
  EXPECT_EQ(truth.objects.count("spoon"), 1u);
  EXPECT_EQ(truth.objects.count("table"), 1u);
  EXPECT_NEAR(truth.objects.at("cup").translation().z(), 0.22 + 0.0375, 0.002)
      << "the cup rests on the table";
  EXPECT_THROW(plant.ground_truth_link_pose("nope"), std::out_of_range);
  EXPECT_EQ(plant.cameras().size(), 2u);
  // Errors name the file.
  rhr::sdk::Params bad;
  bad.set("scene", std::string("scenes/none.yaml"));
  EXPECT_ANY_THROW(PlantFixture{bad});
}

}  // namespace

namespace {

TEST(SimbodyPhysics, Hoap3MarchesInPlaceWithoutFallingOrSinking) {
  World w = make_world("rhr_scene: 1\n");
  const rhr_sim_test::SteppingInPlace march(w.joint_names(), w.joint_state().position);
  double worst_pen = 0, min_height = 1, min_up = 1;
  int lifted_steps = 0;
  for (int i = 0; i < 9000; ++i) {  // three cycles
    w.command(JointCommand::positions(march.targets(i * 1e-3)));
    w.step(1e-3);
    worst_pen = std::max(worst_pen, w.max_penetration());
    const auto base = w.ground_truth().base;
    min_height = std::min(min_height, base.translation().z());
    min_up = std::min(min_up, base.linear()(2, 2));
    const auto s = w.sensors();
    double right = 0, left = 0;
    for (std::size_t c = 0; c < 4; ++c) right += s.contacts[c].normal_force_n;
    for (std::size_t c = 4; c < 8; ++c) left += s.contacts[c].normal_force_n;
    if (right < 0.5 || left < 0.5) ++lifted_steps;
  }
  EXPECT_LT(worst_pen, 0.002);
  EXPECT_GT(min_height, 0.25) << "the robot fell";
  EXPECT_GT(min_up, 0.95) << "the pelvis tipped";
  EXPECT_GT(lifted_steps, 500) << "no foot left the ground: it did not step";
}

}  // namespace

namespace {

// The right hand open in posture `q`, and the spoon resting on two posts with its handle
// under the hand's grasp point (the tip at the posture `at` gives), its top `gap` below it.
struct SpoonUnderHand {
  Eigen::Isometry3d tip;
  double handle_top = 0;
  std::string yaml;
};

SpoonUnderHand spoon_under_hand(const Eigen::VectorXd& at, double gap) {
  const auto urdf = hoap3_urdf();
  World probe(urdf, "hoap3.urdf", parse_scene("rhr_scene: 1\n", "empty"), hoap3_options(), at);
  SpoonUnderHand s;
  s.tip = probe.frame_pose("r_hand_tip");
  const Eigen::Vector3d p = s.tip.translation();
  s.handle_top = p.z() - gap;
  const double bottom = s.handle_top - 0.006;
  std::ostringstream yaml;
  yaml << "rhr_scene: 1\nstatic:\n"
       << "  - { id: rear_post, shape: box, size: [0.025, 0.03, " << bottom << "], at: ["
       << p.x() - 0.0475 << ", " << p.y() << ", " << bottom / 2 << "] }\n"
       << "  - { id: front_post, shape: box, size: [0.05, 0.03, " << bottom << "], at: ["
       << p.x() + 0.065 << ", " << p.y() << ", " << bottom / 2 << "] }\n"
       << "objects:\n  - id: spoon\n    mass: 0.03\n    shape: composite\n    parts:\n"
       << "      - { shape: box, size: [0.10, 0.012, 0.006], at: [0, 0, 0.003] }\n"
       << "      - { shape: box, size: [0.035, 0.026, 0.008], at: [0.065, 0, 0.004] }\n"
       << "    at: [" << p.x() << ", " << p.y() << ", " << bottom << "]\n";
  s.yaml = yaml.str();
  return s;
}

// Raises the right arm forward for 0.5 s and returns how far the spoon rose (m).
double lift_arm(World& w) {
  const Eigen::Vector3d spoon0 = w.ground_truth().objects.at("spoon").translation();
  JointCommand raise;
  raise.add(joint(w, "r_shoulder_pitch"), JointMode::Position, 0.5);
  w.command(raise);
  run(w, 0.5);
  return w.ground_truth().objects.at("spoon").translation().z() - spoon0.z();
}

}  // namespace

TEST(SimbodyGrasp, ClosingOverTheSpoonsHandleWithinTheMarginHoldsAndLiftsIt) {
  const auto urdf = hoap3_urdf();
  const auto model = rhr::sdk::RobotModel::from_urdf_string(urdf);
  Eigen::VectorXd q = standing(model.joint_names());
  const auto gripper = *model.joint_index("r_gripper");
  q[static_cast<Eigen::Index>(gripper)] = 0.6;
  // The README's margin is 12 mm: the grasp point above the handle's top by 2, 6 and 10 mm
  // holds, 14 mm does not.
  for (const double gap : {0.002, 0.006, 0.010, 0.014}) {
    SCOPED_TRACE("grasp point " + std::to_string(gap * 1000) + " mm above the handle");
    const auto s = spoon_under_hand(q, gap);
    World w(urdf, "hoap3.urdf", parse_scene(s.yaml, "grasp-scene"), hoap3_options(), q);
    run(w, 0.3);
    JointCommand close;
    close.add(gripper, JointMode::Position, 0.0);
    w.command(close);
    run(w, 0.3);
    const bool inside = gap < 0.012;
    EXPECT_EQ(w.held_object(0), inside ? "spoon" : "");
    EXPECT_EQ(w.sensors().grips[0].holding, inside);
    const double rise = lift_arm(w);
    if (inside) {
      EXPECT_GT(rise, 0.02) << "the spoon rose " << rise << " m with the hand";
      EXPECT_TRUE(w.sensors().grips[0].holding);
    } else {
      EXPECT_LT(std::abs(rise), 0.002) << "the spoon left its posts";
      EXPECT_FALSE(w.sensors().grips[0].holding);
    }
  }
}

TEST(SimbodyGrasp, AHandThatSettlesOntoTheSpoonWhileItsFingersCloseHoldsIt) {
  // The fingers close slowly; the hand, swung out sideways, is still far from the handle when
  // they pass grasp_close_rad, and comes down to 4 mm above it before they stop.
  const auto urdf = hoap3_urdf();
  const auto model = rhr::sdk::RobotModel::from_urdf_string(urdf);
  Eigen::VectorXd q = standing(model.joint_names());
  const auto gripper = *model.joint_index("r_gripper");
  const auto roll = *model.joint_index("r_shoulder_roll");
  q[static_cast<Eigen::Index>(gripper)] = 0.6;
  const auto s = spoon_under_hand(q, 0.004);
  Eigen::VectorXd out = q;
  out[static_cast<Eigen::Index>(roll)] = -0.4;
  World w(urdf, "hoap3.urdf", parse_scene(s.yaml, "grasp-scene"), hoap3_options(), out);
  run(w, 0.2);
  const auto gap = [&] { return w.frame_pose("r_hand_tip").translation().z() - s.handle_top; };
  const auto offset_y = [&] {
    return w.frame_pose("r_hand_tip").translation().y() - s.tip.translation().y();
  };
  bool lowered = false;
  double gap_at_close = -1, off_at_close = 0;
  for (int i = 0; i < 1500; ++i) {
    JointCommand c;
    c.add(gripper, JointMode::Position, std::max(0.0, 0.6 - 0.5 * i * 1e-3));
    const double g = w.joint_state().position[static_cast<Eigen::Index>(gripper)];
    if (g < 0.2 && gap_at_close < 0) {
      gap_at_close = gap();
      off_at_close = offset_y();
    }
    if (g < 0.19 && !lowered) {
      c.add(roll, JointMode::Position, 0.0);
      lowered = true;
    }
    w.command(c);
    w.step(1e-3);
    if (!lowered) {
      EXPECT_EQ(w.held_object(0), "");
    }
  }
  EXPECT_GT(std::hypot(gap_at_close, off_at_close), 0.03)
      << "the hand was not yet near the handle when the fingers passed 0.2 rad";
  EXPECT_LT(gap(), 0.006);
  EXPECT_LT(std::abs(offset_y()), 0.003);
  EXPECT_EQ(w.held_object(0), "spoon");
  EXPECT_TRUE(w.sensors().grips[0].holding);
  EXPECT_GT(lift_arm(w), 0.02);
  EXPECT_EQ(w.held_object(0), "spoon");
}

TEST(SimbodyGrasp, AHandClosedOnNothingDoesNotPickUpTheSpoonItIsThenMovedOnto) {
  const auto urdf = hoap3_urdf();
  const auto model = rhr::sdk::RobotModel::from_urdf_string(urdf);
  Eigen::VectorXd q = standing(model.joint_names());
  const auto gripper = *model.joint_index("r_gripper");
  const auto roll = *model.joint_index("r_shoulder_roll");
  q[static_cast<Eigen::Index>(gripper)] = 0.6;
  const auto s = spoon_under_hand(q, 0.004);
  Eigen::VectorXd out = q;
  out[static_cast<Eigen::Index>(roll)] = -0.4;
  World w(urdf, "hoap3.urdf", parse_scene(s.yaml, "grasp-scene"), hoap3_options(), out);
  run(w, 0.2);
  JointCommand close;
  close.add(gripper, JointMode::Position, 0.0);
  w.command(close);
  run(w, 0.4);  // the fingers have stopped, with nothing between them
  JointCommand onto;
  onto.add(roll, JointMode::Position, 0.0);
  w.command(onto);
  run(w, 0.6);
  EXPECT_LT(w.frame_pose("r_hand_tip").translation().z() - s.handle_top, 0.006);
  EXPECT_EQ(w.held_object(0), "");
  EXPECT_FALSE(w.sensors().grips[0].holding);
}
