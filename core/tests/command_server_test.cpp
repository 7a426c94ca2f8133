// The RCP command server driven line by line against a small in-test plant: ids,
// connection and control, head moves through QUEUED / STARTED / COMPLETED, STOP,
// queries, and the refusals with their codes.
#include "rhr/core/roles/command_server.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/types.hpp"
#include "rhr_test/temp_dir.hpp"

namespace {

using rhr::sdk::kPi;
constexpr double kDeg = kPi / 180.0;

// Three joints; position targets are approached at each joint's velocity limit, or
// reached at once when `instant`.
class TestPlant : public rhr::sdk::Plant {
 public:
  explicit TestPlant(bool instant = false) : instant_(instant) {
    q_ = Eigen::VectorXd::Zero(3);
    qd_ = Eigen::VectorXd::Zero(3);
    target_ = q_;
  }

  std::uint32_t capabilities() const override { return 0; }
  std::string robot_description() const override { return description_; }
  const std::vector<std::string>& joint_names() const override { return names_; }
  std::vector<rhr::sdk::JointLimits> joint_limits() const override {
    return {{-90 * kDeg, 90 * kDeg, 1.0, 5.0},
            {-45 * kDeg, 45 * kDeg, 1.0, 5.0},
            {-2.0, 0.0, 2.0, 10.0}};
  }
  rhr::sdk::JointState joint_state() const override {
    rhr::sdk::JointState s;
    s.time_s = time_;
    s.position = q_;
    s.velocity = qd_;
    s.effort = Eigen::VectorXd::Zero(3);
    return s;
  }
  rhr::sdk::CommandReport command(const rhr::sdk::JointCommand& cmd) override {
    const auto limits = joint_limits();
    for (std::size_t k = 0; k < cmd.joints.size(); ++k) {
      if (cmd.joints[k] >= 3) throw std::out_of_range("joint index out of range");
      if (cmd.modes[k] != rhr::sdk::JointMode::Position)
        throw rhr::sdk::Unsupported("position only");
      if (!std::isfinite(cmd.values[static_cast<Eigen::Index>(k)])) {
        throw std::invalid_argument("not finite");
      }
    }
    rhr::sdk::CommandReport report;
    for (std::size_t k = 0; k < cmd.joints.size(); ++k) {
      const std::size_t j = cmd.joints[k];
      const double v = cmd.values[static_cast<Eigen::Index>(k)];
      const double c = std::clamp(v, limits[j].lower, limits[j].upper);
      if (c != v) report.clamped.push_back(j);
      target_[static_cast<Eigen::Index>(j)] = c;
    }
    ++commands;
    return report;
  }
  void step(double dt) override {
    if (!std::isfinite(dt) || dt < 0) throw std::invalid_argument("bad dt");
    const auto limits = joint_limits();
    for (Eigen::Index i = 0; i < 3; ++i) {
      const double max_step = instant_ ? 1e9 : limits[static_cast<std::size_t>(i)].velocity * dt;
      const double delta = std::clamp(target_[i] - q_[i], -max_step, max_step);
      q_[i] += delta;
      qd_[i] = dt > 0 ? delta / dt : 0;
    }
    time_ += dt;
  }
  double time_s() const override { return time_; }
  rhr::sdk::SensorReadings sensors() const override {
    rhr::sdk::SensorReadings r;
    r.time_s = time_;
    r.encoders = q_;
    r.contacts = {{"left_sole", true, 12.5}};
    r.grips = {{"r_thumb", false, 0.25}};
    return r;
  }
  rhr::sdk::GroundTruth ground_truth() const override {
    rhr::sdk::GroundTruth g;
    g.time_s = time_;
    return g;
  }
  Eigen::Isometry3d ground_truth_link_pose(const std::string& link) const override {
    if (link != "base") throw std::out_of_range("no link '" + link + "'");
    return Eigen::Isometry3d::Identity();
  }

  // Another model: joint names in the plant's order and the URDF that describes them.
  void describe(std::vector<std::string> names, std::string urdf) {
    names_ = std::move(names);
    description_ = std::move(urdf);
  }
  double position(std::size_t j) const { return q_[static_cast<Eigen::Index>(j)]; }
  double target(std::size_t j) const { return target_[static_cast<Eigen::Index>(j)]; }
  int commands = 0;

 private:
  bool instant_;
  std::vector<std::string> names_ = {"head_pan", "head_tilt", "r_elbow"};
  std::string description_ = "<robot name='test'/>";
  Eigen::VectorXd q_, qd_, target_;
  double time_ = 0;
};

// A server with its plant, the replies it sent, and a 1 kHz control loop.
class CommandServerTest : public ::testing::Test {
 protected:
  explicit CommandServerTest(bool instant = false)
      : plant_(instant),
        server_(plant_, nullptr),
        session_(server_.open([this](const std::string& l) { replies_.push_back(l); })) {}

  // Sends one line; returns the replies it produced at once.
  std::vector<std::string> send(const std::string& line) {
    const std::size_t before = replies_.size();
    server_.on_line(session_, line, t_);
    return {replies_.begin() + static_cast<std::ptrdiff_t>(before), replies_.end()};
  }
  // One control tick: the server, then the plant.
  void tick() {
    server_.tick(t_);
    plant_.step(kDt);
    t_ += kDt;
  }
  // Ticks until a reply containing `needle` appears (or `max_ticks` pass); returns the
  // number of ticks taken, -1 when it never appeared.
  int tick_until(const std::string& needle, int max_ticks = 10000) {
    for (int i = 1; i <= max_ticks; ++i) {
      tick();
      for (const auto& r : replies_) {
        if (r.find(needle) != std::string::npos) return i;
      }
    }
    return -1;
  }
  bool replied(const std::string& line) const {
    return std::find(replies_.begin(), replies_.end(), line) != replies_.end();
  }
  std::ptrdiff_t index_of(const std::string& line) const {
    auto it = std::find(replies_.begin(), replies_.end(), line);
    return it == replies_.end() ? -1 : it - replies_.begin();
  }
  void connect_and_control() {
    ASSERT_EQ(send("CONNECT operator"), (std::vector<std::string>{"OK COMMAND 1 COMPLETED"}));
    ASSERT_EQ(send("CONTROL BEGIN"), (std::vector<std::string>{"OK COMMAND 2 COMPLETED"}));
  }

  static constexpr double kDt = 0.001;
  TestPlant plant_;
  std::vector<std::string> replies_;
  rhr::core::CommandServer server_;
  rhr::core::CommandServer::SessionId session_;
  double t_ = 0;
};

using Lines = std::vector<std::string>;

TEST_F(CommandServerTest, IdsIncreaseFromOneForEveryLine) {
  EXPECT_EQ(send("QUERY POSITION"),
            (Lines{"KO COMMAND 1 530 not connected; send CONNECT <profile> first"}));
  EXPECT_EQ(send("xyzzy"), (Lines{"KO COMMAND 2 500 unknown command 'xyzzy'"}));
  EXPECT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 3 COMPLETED"}));
  EXPECT_EQ(send(""), (Lines{"KO COMMAND 4 500 empty command"}));
  EXPECT_EQ(send("CONTROL BEGIN"), (Lines{"OK COMMAND 5 COMPLETED"}));
  EXPECT_EQ(server_.commands_received(session_), 5u);
}

TEST_F(CommandServerTest, EverythingButConnectNeedsAConnection) {
  for (const char* line : {"CONTROL BEGIN", "MOVE HEAD LEFT 10 DEGREES", "STOP", "QUERY POSITION",
                           "QUERY SENSOR", "DISCONNECT", "GRAB"}) {
    SCOPED_TRACE(line);
    const auto r = send(line);
    ASSERT_EQ(r.size(), 1u);
    EXPECT_EQ(r[0].rfind("KO COMMAND ", 0), 0u) << r[0];
    EXPECT_NE(r[0].find(" 530 "), std::string::npos) << r[0];
  }
  EXPECT_EQ(plant_.commands, 0) << "nothing reached the plant";
}

TEST_F(CommandServerTest, ConnectCompletes) {
  EXPECT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("CONNECT"),
            (Lines{"KO COMMAND 2 500 usage: CONNECT <profile> [<user> <password>]"}));
  EXPECT_FALSE(server_.finished(session_));
}

TEST_F(CommandServerTest, MoveNeedsControl) {
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("MOVE HEAD LEFT 30 DEGREES"),
            (Lines{"KO COMMAND 2 531 send CONTROL BEGIN before MOVE"}));
  EXPECT_EQ(send("CONTROL END"), (Lines{"KO COMMAND 3 531 control is not held"}));
  EXPECT_EQ(send("CONTROL BEGIN"), (Lines{"OK COMMAND 4 COMPLETED"}));
  EXPECT_EQ(send("CONTROL END"), (Lines{"OK COMMAND 5 COMPLETED"}));
  EXPECT_EQ(send("MOVE HEAD LEFT 30 DEGREES"),
            (Lines{"KO COMMAND 6 531 send CONTROL BEGIN before MOVE"}));
  EXPECT_EQ(send("CONTROL SOMETIMES"),
            (Lines{"KO COMMAND 7 500 usage: CONTROL BEGIN | CONTROL END"}));
  for (int i = 0; i < 10; ++i) tick();
  EXPECT_EQ(plant_.commands, 0);
  EXPECT_DOUBLE_EQ(plant_.position(0), 0);
}

// A neck whose joints are named nothing like head_pan and head_tilt, whose pitch axis is
// +y (positive looks down) and whose plant lists the joints in another order than the
// model: the server finds pan and tilt on the camera's chain, by their axes.
TEST(CommandServerHead, PanAndTiltComeFromTheModelsCameraChain) {
  const std::string urdf = R"(<robot name="neck">
  <link name="base"/><link name="neck"/><link name="head"/><link name="eye_camera"/>
  <link name="forearm"/>
  <joint name="neck_yaw" type="revolute"><parent link="base"/><child link="neck"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="neck_pitch" type="revolute"><parent link="neck"/><child link="head"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="eye_mount" type="fixed"><parent link="head"/><child link="eye_camera"/>
    <origin xyz="0.05 0 0"/></joint>
  <joint name="r_elbow" type="revolute"><parent link="base"/><child link="forearm"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="0" effort="1" velocity="1"/></joint>
</robot>)";
  TestPlant plant(true);
  plant.describe({"neck_pitch", "neck_yaw", "r_elbow"}, urdf);
  std::vector<std::string> replies;
  rhr::core::CommandServer server(plant, nullptr);
  const auto session = server.open([&](const std::string& l) { replies.push_back(l); });
  double t = 0;
  auto run = [&](const std::string& line, const std::string& done) {
    server.on_line(session, line, t);
    for (int i = 0; i < 2000 && std::find(replies.begin(), replies.end(), done) == replies.end();
         ++i) {
      server.tick(t);
      plant.step(0.001);
      t += 0.001;
    }
    return std::find(replies.begin(), replies.end(), done) != replies.end();
  };
  ASSERT_TRUE(run("CONNECT operator", "OK COMMAND 1 COMPLETED"));
  ASSERT_TRUE(run("CONTROL BEGIN", "OK COMMAND 2 COMPLETED"));
  ASSERT_TRUE(run("MOVE HEAD UP 10 DEGREES", "OK COMMAND 3 COMPLETED"));
  EXPECT_NEAR(plant.position(0), -10 * kDeg, 1e-9) << "about +y, up is the negative sense";
  EXPECT_NEAR(plant.position(1), 0, 1e-12);
  ASSERT_TRUE(run("MOVE HEAD LEFT 20 DEGREES", "OK COMMAND 4 COMPLETED"));
  EXPECT_NEAR(plant.position(1), 20 * kDeg, 1e-9) << "the yaw joint pans";
  EXPECT_NEAR(plant.position(2), 0, 1e-12) << "the elbow is off the camera's chain";
}

// The HOAP-3's waist pitches about the same axis as its head tilts: MOVE HEAD moves the
// joint nearest the cameras, not the first on the way (which once bent the waist).
TEST(CommandServerHead, TheJointNearestTheCamerasTiltsNotAWaistOnTheWay) {
  const std::string urdf = R"(<robot name="waist_and_neck">
  <link name="base"/><link name="chest"/><link name="head"/><link name="eye_camera"/>
  <joint name="waist" type="revolute"><parent link="base"/><child link="chest"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.6" effort="1" velocity="1"/></joint>
  <joint name="head_tilt" type="revolute"><parent link="chest"/><child link="head"/>
    <axis xyz="0 -1 0"/><limit lower="-0.8" upper="0.3" effort="1" velocity="1"/></joint>
  <joint name="eye_mount" type="fixed"><parent link="head"/><child link="eye_camera"/>
    <origin xyz="0.05 0 0"/></joint>
</robot>)";
  TestPlant plant(true);
  plant.describe({"waist", "head_tilt", "spare"}, urdf);
  std::vector<std::string> replies;
  rhr::core::CommandServer server(plant, nullptr);
  const auto session = server.open([&](const std::string& l) { replies.push_back(l); });
  double t = 0;
  for (const char* line : {"CONNECT operator", "CONTROL BEGIN", "MOVE HEAD DOWN 20 DEGREES"}) {
    server.on_line(session, line, t);
  }
  for (int i = 0; i < 2000 && std::find(replies.begin(), replies.end(), "OK COMMAND 3 COMPLETED") ==
                                  replies.end();
       ++i) {
    server.tick(t);
    plant.step(0.001);
    t += 0.001;
  }
  ASSERT_NE(std::find(replies.begin(), replies.end(), "OK COMMAND 3 COMPLETED"), replies.end());
  EXPECT_NEAR(plant.position(1), -20 * kDeg, 1e-9) << "about -y, down is the negative sense";
  EXPECT_NEAR(plant.position(0), 0, 1e-12) << "the waist stays";
}

// A model without a head: MOVE HEAD is refused, naming what is missing.
TEST(CommandServerHead, AModelWithoutAHeadRefusesMoveHead) {
  TestPlant plant(true);
  plant.describe({"a", "b", "c"}, "<robot name='test'/>");
  std::vector<std::string> replies;
  rhr::core::CommandServer server(plant, nullptr);
  const auto session = server.open([&](const std::string& l) { replies.push_back(l); });
  server.on_line(session, "CONNECT operator", 0);
  server.on_line(session, "CONTROL BEGIN", 0);
  server.on_line(session, "MOVE HEAD DOWN 5 DEGREES", 0);
  ASSERT_EQ(replies.size(), 3u);
  EXPECT_EQ(replies[2], "KO COMMAND 3 502 this robot's model has no head joint that tilts");
}

TEST_F(CommandServerTest, MoveHeadLeftGoesThroughItsStates) {
  connect_and_control();
  EXPECT_EQ(send("MOVE HEAD LEFT 30 DEGREES"), (Lines{"OK COMMAND 3 QUEUED"}));
  EXPECT_FALSE(replied("OK COMMAND 3 STARTED")) << "nothing starts before a tick";
  tick();
  EXPECT_TRUE(replied("OK COMMAND 3 STARTED"));
  EXPECT_FALSE(replied("OK COMMAND 3 COMPLETED")) << "the head needs time to turn";
  EXPECT_NEAR(plant_.target(0), 30 * kDeg, 1e-12);

  // At 1 rad/s, 30 degrees take about 0.52 s.
  const int ticks = tick_until("OK COMMAND 3 COMPLETED");
  ASSERT_GT(ticks, 0) << "never completed";
  EXPECT_NEAR(ticks * kDt, 30 * kDeg - 0.5 * kDeg, 0.01);
  EXPECT_NEAR(plant_.position(0), 30 * kDeg, 0.5 * kDeg);
  EXPECT_NEAR(plant_.position(1), 0, 1e-12) << "the tilt did not move";
  EXPECT_LT(index_of("OK COMMAND 3 STARTED"), index_of("OK COMMAND 3 COMPLETED"));

  // And the plant goes on to the exact target.
  for (int i = 0; i < 50; ++i) tick();
  EXPECT_NEAR(plant_.position(0), 30 * kDeg, 1e-9);
  EXPECT_EQ(replies_.size(), 5u) << "no further replies";
}

TEST_F(CommandServerTest, HeadDirectionsAndJoints) {
  connect_and_control();
  send("MOVE HEAD RIGHT 20 DEGREES");
  send("MOVE HEAD UP 10 DEGREES");
  send("MOVE HEAD DOWN 4 DEGREES");
  ASSERT_GT(tick_until("OK COMMAND 5 COMPLETED"), 0);
  for (int i = 0; i < 50; ++i) tick();
  EXPECT_NEAR(plant_.position(0), -20 * kDeg, 1e-9);
  EXPECT_NEAR(plant_.position(1), 6 * kDeg, 1e-9) << "DOWN is relative to where UP ended";
  EXPECT_NEAR(plant_.position(2), 0, 1e-12);
}

TEST_F(CommandServerTest, PipelinedMovesCompleteInOrder) {
  connect_and_control();
  EXPECT_EQ(send("MOVE HEAD LEFT 30 DEGREES"), (Lines{"OK COMMAND 3 QUEUED"}));
  EXPECT_EQ(send("MOVE HEAD RIGHT 10 DEGREES"), (Lines{"OK COMMAND 4 QUEUED"}));
  EXPECT_EQ(send("MOVE HEAD UP 10 DEGREES"), (Lines{"OK COMMAND 5 QUEUED"}));
  ASSERT_GT(tick_until("OK COMMAND 5 COMPLETED"), 0);

  const Lines expected_order = {
      "OK COMMAND 3 STARTED",   "OK COMMAND 3 COMPLETED", "OK COMMAND 4 STARTED",
      "OK COMMAND 4 COMPLETED", "OK COMMAND 5 STARTED",   "OK COMMAND 5 COMPLETED",
  };
  const Lines tail(replies_.end() - static_cast<std::ptrdiff_t>(expected_order.size()),
                   replies_.end());
  EXPECT_EQ(tail, expected_order);
  // Each target is relative to where the previous queued move ends: 30 - 10 = 20 degrees.
  for (int i = 0; i < 50; ++i) tick();
  EXPECT_NEAR(plant_.position(0), 20 * kDeg, 1e-9);
  EXPECT_NEAR(plant_.position(1), 10 * kDeg, 1e-9);
}

TEST_F(CommandServerTest, MovesAreClampedToTheLimits) {
  connect_and_control();
  send("MOVE HEAD UP 90 DEGREES");  // tilt limit is 45
  ASSERT_GT(tick_until("OK COMMAND 3 COMPLETED"), 0);
  for (int i = 0; i < 50; ++i) tick();
  EXPECT_NEAR(plant_.position(1), 45 * kDeg, 1e-9);
}

TEST_F(CommandServerTest, BadMoveArguments) {
  connect_and_control();
  EXPECT_EQ(send("MOVE HEAD LEFT 30"),
            (Lines{"KO COMMAND 3 500 usage: MOVE HEAD UP|DOWN|LEFT|RIGHT <count> DEGREES"}));
  EXPECT_EQ(send("MOVE HEAD SIDEWAYS 30 DEGREES"),
            (Lines{"KO COMMAND 4 500 direction must be UP, DOWN, LEFT or RIGHT"}));
  EXPECT_EQ(send("MOVE HEAD LEFT -5 DEGREES"),
            (Lines{"KO COMMAND 5 501 count must be a number of degrees in [0, 360]"}));
  EXPECT_EQ(send("MOVE HEAD LEFT 361 DEGREES"),
            (Lines{"KO COMMAND 6 501 count must be a number of degrees in [0, 360]"}));
  EXPECT_EQ(send("MOVE HEAD LEFT lots DEGREES"),
            (Lines{"KO COMMAND 7 501 count must be a number of degrees in [0, 360]"}));
  EXPECT_EQ(send("MOVE HEAD LEFT inf DEGREES"),
            (Lines{"KO COMMAND 8 501 count must be a number of degrees in [0, 360]"}));
  for (int i = 0; i < 10; ++i) tick();
  EXPECT_EQ(plant_.commands, 0) << "no refused move reached the plant";
}

TEST_F(CommandServerTest, StopPreemptsQueuedMoves) {
  connect_and_control();
  send("MOVE HEAD LEFT 60 DEGREES");     // 3
  send("MOVE HEAD RIGHT 30 DEGREES");    // 4
  send("MOVE HEAD UP 20 DEGREES");       // 5
  for (int i = 0; i < 200; ++i) tick();  // the first move is under way
  ASSERT_TRUE(replied("OK COMMAND 3 STARTED"));
  ASSERT_FALSE(replied("OK COMMAND 3 COMPLETED"));
  const double pan_at_stop = plant_.position(0);
  EXPECT_GT(pan_at_stop, 5 * kDeg);

  const auto r = send("STOP");
  EXPECT_EQ(r, (Lines{
                   "KO COMMAND 3 450 stopped by command 6",
                   "KO COMMAND 4 450 stopped by command 6",
                   "KO COMMAND 5 450 stopped by command 6",
                   "OK COMMAND 6 COMPLETED",
               }));
  const std::size_t after_stop = replies_.size();
  for (int i = 0; i < 1000; ++i) tick();
  EXPECT_EQ(replies_.size(), after_stop) << "stopped moves say nothing more";
  EXPECT_NEAR(plant_.position(0), pan_at_stop, 1e-9) << "the head holds where it was";
  EXPECT_NEAR(plant_.position(1), 0, 1e-12) << "the queued tilt never ran";

  // The server takes new moves after a STOP.
  EXPECT_EQ(send("MOVE HEAD UP 5 DEGREES"), (Lines{"OK COMMAND 7 QUEUED"}));
  ASSERT_GT(tick_until("OK COMMAND 7 COMPLETED"), 0);
}

TEST_F(CommandServerTest, StopWithNothingRunningCompletes) {
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("STOP"), (Lines{"OK COMMAND 2 COMPLETED"}));
  EXPECT_EQ(plant_.commands, 0) << "nothing to hold";
}

TEST_F(CommandServerTest, QueryPosition) {
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("QUERY POSITION"), (Lines{"POSITION 0.000 0.000 1.00", "OK COMMAND 2 COMPLETED"}));
  EXPECT_EQ(send("QUERY POSITION NOW"),
            (Lines{"KO COMMAND 3 500 usage: QUERY POSITION | QUERY SENSOR [labels] | QUERY PARAM "
                   "<name>"}));
  EXPECT_EQ(send("QUERY"),
            (Lines{"KO COMMAND 4 500 usage: QUERY POSITION | QUERY SENSOR [labels] | QUERY PARAM "
                   "<name>"}));
  const auto param = send("QUERY PARAM speed");
  ASSERT_EQ(param.size(), 1u);
  EXPECT_EQ(param[0].rfind("KO COMMAND 5 550 no parameter 'speed'", 0), 0u) << param[0];
}

TEST_F(CommandServerTest, QuerySensorEncoders) {
  connect_and_control();
  EXPECT_EQ(send("QUERY SENSOR [encoders]"),
            (Lines{"SENSOR encoders 0.000000 0.000000 0.000000", "OK COMMAND 3 COMPLETED"}));
  send("MOVE HEAD LEFT 30 DEGREES");
  ASSERT_GT(tick_until("OK COMMAND 4 COMPLETED"), 0);
  for (int i = 0; i < 50; ++i) tick();
  EXPECT_EQ(send("QUERY SENSOR [encoders]"),
            (Lines{"SENSOR encoders 0.523599 0.000000 0.000000", "OK COMMAND 5 COMPLETED"}));
}

TEST_F(CommandServerTest, QuerySensorSeveralAndAll) {
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("QUERY SENSOR [contacts, grips]"),
            (Lines{"SENSOR contacts left_sole=12.500000", "SENSOR grips r_thumb=0.250000",
                   "OK COMMAND 2 COMPLETED"}));
  EXPECT_EQ(
      send("QUERY SENSOR"),
      (Lines{"SENSOR encoders 0.000000 0.000000 0.000000", "SENSOR contacts left_sole=12.500000",
             "SENSOR grips r_thumb=0.250000", "SENSOR imu", "OK COMMAND 3 COMPLETED"}));
}

TEST_F(CommandServerTest, UnknownSensorLabel) {
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(
      send("QUERY SENSOR [encoders, sonar]"),
      (Lines{"KO COMMAND 2 501 unknown sensor label 'sonar' (encoders, contacts, grips, imu)"}))
      << "no partial answer before the refusal";
}

TEST_F(CommandServerTest, GarbageLine) {
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("!!garbage!! 42"), (Lines{"KO COMMAND 2 500 unknown command '!!garbage!!'"}));
  EXPECT_EQ(send("   \t  "), (Lines{"KO COMMAND 3 500 empty command"}));
  std::string binary("\x01\x02\xff", 3);
  const auto r = send(binary);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].rfind("KO COMMAND 4 500 ", 0), 0u) << r[0];
}

TEST_F(CommandServerTest, OverlongLine) {
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  const std::string line = "QUERY SENSOR [" + std::string(2000 - 15, 'x') + "]";
  ASSERT_EQ(line.size(), 2000u);
  EXPECT_EQ(send(line), (Lines{"KO COMMAND 2 503 line is 2000 bytes; the limit is 1024"}));
  // The limit itself is accepted (and the trailing CR is not counted).
  const std::string at_limit = "QUERY POSITION" + std::string(1024 - 14, ' ') + "\r";
  EXPECT_EQ(send(at_limit), (Lines{"POSITION 0.000 0.000 1.00", "OK COMMAND 3 COMPLETED"}));
}

TEST_F(CommandServerTest, OverlongLineBeforeConnect) {
  EXPECT_EQ(send(std::string(2000, 'A')),
            (Lines{"KO COMMAND 1 503 line is 2000 bytes; the limit is 1024"}));
}

TEST_F(CommandServerTest, WalkingWithoutLocomotion) {
  connect_and_control();
  EXPECT_EQ(send("MOVE WALKING FORWARD 3 STEPS"),
            (Lines{"KO COMMAND 3 502 MOVE WALKING needs a locomotion component, which this graph "
                   "does not have"}));
}

TEST_F(CommandServerTest, UnavailableCommands) {
  connect_and_control();
  // The missing component is named before the arguments are read.
  EXPECT_EQ(send("GRAB OBJECT cup"),
            (Lines{"KO COMMAND 3 502 GRAB needs a manipulation component, which this graph does "
                   "not have"}));
  EXPECT_EQ(send("goto 1 2"), (Lines{"KO COMMAND 4 502 GOTO needs a locomotion component, which "
                                     "this graph does not have"}));
}

TEST_F(CommandServerTest, LowercaseCommandsAreAccepted) {
  EXPECT_EQ(send("connect operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("Control Begin"), (Lines{"OK COMMAND 2 COMPLETED"}));
  EXPECT_EQ(send("move head left 30 degrees"), (Lines{"OK COMMAND 3 QUEUED"}));
  ASSERT_GT(tick_until("OK COMMAND 3 COMPLETED"), 0);
  EXPECT_NEAR(plant_.position(0), 30 * kDeg, 0.5 * kDeg);
  EXPECT_EQ(send("query position"), (Lines{"POSITION 0.000 0.000 1.00", "OK COMMAND 4 COMPLETED"}));
  EXPECT_EQ(send("stop"), (Lines{"OK COMMAND 5 COMPLETED"}));
}

TEST_F(CommandServerTest, CarriageReturnIsStripped) {
  EXPECT_EQ(send("CONNECT operator\r"), (Lines{"OK COMMAND 1 COMPLETED"}));
}

TEST_F(CommandServerTest, Disconnect) {
  connect_and_control();
  EXPECT_EQ(send("DISCONNECT"), (Lines{"OK COMMAND 3 COMPLETED"}));
  EXPECT_TRUE(server_.finished(session_));
  EXPECT_EQ(send("QUERY POSITION"),
            (Lines{"KO COMMAND 4 530 not connected; send CONNECT <profile> first"}));
}

TEST_F(CommandServerTest, EveryCommandItCannotDoIsRefusedWith502) {
  connect_and_control();
  const std::vector<std::pair<std::string, std::string>> lines = {
      {"MOVE TURNING LEFT 90 DEGREES",
       "MOVE TURNING needs a locomotion component, which this graph does not have"},
      {"MOVE BOWING DOWN 20 DEGREES", "MOVE BOWING: no component of this graph moves so"},
      {"GOTO OBJECT(cup)", "GOTO needs a locomotion component, which this graph does not have"},
      {"GOTO 1 2", "GOTO needs a locomotion component, which this graph does not have"},
      {"GRAB OBJECT(cup)", "GRAB needs a manipulation component, which this graph does not have"},
      {"DROP OBJECT(cup)", "DROP needs a manipulation component, which this graph does not have"},
      {"POSITION 1 2 0.5", "POSITION is a line the robot sends, not one it takes"},
      {"SELECT STRATEGY FOR 3 [a, b]", "SELECT is a line the robot sends, not one it takes"},
      {"OK COMMAND 3 COMPLETED", "OK is a line the robot sends, not one it takes"},
      {"NOTIFY MESSAGE hello", "NOTIFY is a line the robot sends, not one it takes"},
  };
  std::uint64_t id = 3;
  for (const auto& [line, reason] : lines) {
    SCOPED_TRACE(line);
    EXPECT_EQ(send(line), (Lines{"KO COMMAND " + std::to_string(id++) + " 502 " + reason}));
  }
  EXPECT_EQ(plant_.commands, 0);
}

TEST_F(CommandServerTest, MalformedLinesGetTheCodecsCode) {
  connect_and_control();
  EXPECT_EQ(send("MOVE HEAD LEFT 30 DEGREES NOW"),
            (Lines{"KO COMMAND 3 500 usage: MOVE HEAD UP|DOWN|LEFT|RIGHT <count> DEGREES"}));
  EXPECT_EQ(send("QUERY SENSOR [encoders"), (Lines{"KO COMMAND 4 500 expected ',' or ']'"}));
  EXPECT_EQ(send(std::string("STOP\0", 5)),
            (Lines{"KO COMMAND 5 500 control byte 0x00 at column 5 is not allowed in a line"}));
  EXPECT_EQ(send("CONNECT \xff"),
            (Lines{"KO COMMAND 6 500 byte 0xFF at column 9 is not valid UTF-8"}));
  EXPECT_EQ(send("MOVE WALKING FORWARD 2.5 STEPS"),
            (Lines{"KO COMMAND 7 501 count must be a whole number of steps in [0, 1000]"}));
  EXPECT_EQ(send(std::string(1 << 20, 'x')),
            (Lines{"KO COMMAND 8 503 line is 1048576 bytes; the limit is 1024"}));
  EXPECT_EQ(send("query position"), (Lines{"POSITION 0.000 0.000 1.00", "OK COMMAND 9 COMPLETED"}))
      << "the session is unharmed";
}

// With a plant that reaches its targets at once, a move completes on the tick after it
// started.
class InstantPlantTest : public CommandServerTest {
 protected:
  InstantPlantTest() : CommandServerTest(true) {}
};

TEST_F(InstantPlantTest, MoveCompletesOnTheNextTick) {
  connect_and_control();
  EXPECT_EQ(send("MOVE HEAD LEFT 30 DEGREES"), (Lines{"OK COMMAND 3 QUEUED"}));
  tick();
  EXPECT_EQ(replies_.back(), "OK COMMAND 3 STARTED");
  tick();
  EXPECT_EQ(replies_.back(), "OK COMMAND 3 COMPLETED");
  EXPECT_NEAR(plant_.position(0), 30 * kDeg, 1e-12);
}

TEST_F(InstantPlantTest, ZeroDegreesCompletesAtOnce) {
  connect_and_control();
  EXPECT_EQ(send("MOVE HEAD UP 0 DEGREES"), (Lines{"OK COMMAND 3 QUEUED"}));
  tick();
  const Lines tail(replies_.end() - 2, replies_.end());
  EXPECT_EQ(tail, (Lines{"OK COMMAND 3 STARTED", "OK COMMAND 3 COMPLETED"}));
}

}  // namespace

// ---- the executive: parameters, command states, sessions, control, watchdog, users ----

namespace {

using rhr::core::CommandServer;
using rhr::core::CommandServerOptions;

// A second (third, ...) console on the same server.
struct Console {
  CommandServer::SessionId id = 0;
  Lines lines;
  Console(CommandServer& server, const std::string& source = {}) {  // NOLINT: implicit
    id = server.open([this](const std::string& l) { lines.push_back(l); }, 0, source);
  }
  bool saw(const std::string& l) const {
    return std::find(lines.begin(), lines.end(), l) != lines.end();
  }
};

}  // namespace

TEST_F(CommandServerTest, StopHaltsALongMoveWithinOneTickAndCancelsTheQueue) {
  connect_and_control();
  send("MOVE HEAD LEFT 80 DEGREES");  // 3: ~1.4 s at 1 rad/s
  send("MOVE HEAD UP 10 DEGREES");    // 4
  send("QUERY POSITION");             // 5: not a motion, answered at once
  send("MOVE HEAD DOWN 10 DEGREES");  // 6
  for (int i = 0; i < 300; ++i) tick();
  ASSERT_TRUE(replied("OK COMMAND 3 STARTED"));
  const auto r = send("STOP");
  EXPECT_EQ(r,
            (Lines{"KO COMMAND 3 450 stopped by command 7", "KO COMMAND 4 450 stopped by command 7",
                   "KO COMMAND 6 450 stopped by command 7", "OK COMMAND 7 COMPLETED"}));
  const double at_stop = plant_.position(0);
  tick();  // one control tick later the head stands
  EXPECT_NEAR(plant_.position(0), at_stop, 1e-12);
  EXPECT_NEAR(plant_.target(0), at_stop, 1e-12);
  EXPECT_EQ(send("QUERY PARAM command.3"),
            (Lines{"PARAM command.3 FAILED 450 stopped by command 7", "OK COMMAND 8 COMPLETED"}));
  EXPECT_EQ(send("QUERY PARAM command.5"),
            (Lines{"PARAM command.5 COMPLETED", "OK COMMAND 9 COMPLETED"}));
}

TEST_F(CommandServerTest, RuntimeParameters) {
  connect_and_control();
  EXPECT_EQ(send("QUERY PARAM head_speed"),
            (Lines{"PARAM head_speed 0", "OK COMMAND 3 COMPLETED"}));
  EXPECT_EQ(send("QUERY PARAM watchdog_s"),
            (Lines{"PARAM watchdog_s 0.5", "OK COMMAND 4 COMPLETED"}));
  EXPECT_EQ(send("SET head_speed 20"), (Lines{"OK COMMAND 5 COMPLETED"}));
  EXPECT_EQ(send("QUERY PARAM head_speed"),
            (Lines{"PARAM head_speed 20", "OK COMMAND 6 COMPLETED"}));
  EXPECT_EQ(send("SET head_speed 400"),
            (Lines{"KO COMMAND 7 501 head_speed must be a number in [0, 360] degrees/s; 0: the "
                   "joints' own limits (bounds set by the robot's graph)"}));
  EXPECT_EQ(send("SET head_speed fast"),
            (Lines{"KO COMMAND 8 501 head_speed must be a number in [0, 360] degrees/s; 0: the "
                   "joints' own limits (bounds set by the robot's graph)"}));
  EXPECT_EQ(send("SET control alice"),
            (Lines{"KO COMMAND 9 501 parameter 'control' is read-only"}));
  const auto unknown = send("SET warp 9");
  ASSERT_EQ(unknown.size(), 1u);
  EXPECT_EQ(unknown[0].rfind("KO COMMAND 10 550 no parameter 'warp'", 0), 0u) << unknown[0];
  const auto unknown_q = send("QUERY PARAM warp");
  ASSERT_EQ(unknown_q.size(), 1u);
  EXPECT_EQ(unknown_q[0].rfind("KO COMMAND 11 550 no parameter 'warp'", 0), 0u);
  EXPECT_EQ(send("QUERY PARAM control"),
            (Lines{"PARAM control operator", "OK COMMAND 12 COMPLETED"}));

  // head_speed paces the move: 20 degrees at 20 degrees/s take about a second.
  send("MOVE HEAD LEFT 20 DEGREES");  // 13
  const int ticks = tick_until("OK COMMAND 13 COMPLETED");
  EXPECT_NEAR(ticks * kDt, 1.0, 0.05);
}

TEST_F(CommandServerTest, CommandStates) {
  connect_and_control();
  send("MOVE HEAD LEFT 10 DEGREES");  // 3
  EXPECT_EQ(send("QUERY PARAM command.3"),
            (Lines{"PARAM command.3 QUEUED", "OK COMMAND 4 COMPLETED"}));
  tick();
  EXPECT_EQ(send("QUERY PARAM command.3"),
            (Lines{"PARAM command.3 STARTED", "OK COMMAND 5 COMPLETED"}));
  ASSERT_GT(tick_until("OK COMMAND 3 COMPLETED"), 0);
  EXPECT_EQ(send("QUERY PARAM command.3"),
            (Lines{"PARAM command.3 COMPLETED", "OK COMMAND 6 COMPLETED"}));
  EXPECT_EQ(send("QUERY PARAM command.99"),
            (Lines{"KO COMMAND 7 550 no command 99 in this session"}));
  EXPECT_EQ(send("QUERY PARAM command.x"),
            (Lines{"KO COMMAND 8 550 no command x in this session"}));
}

TEST_F(CommandServerTest, ControlBelongsToOneSession) {
  connect_and_control();  // session 1 is "operator"
  Console bob(server_), eve(server_);
  server_.on_line(bob.id, "CONNECT pilot", t_);
  server_.on_line(eve.id, "CONNECT observer", t_);
  server_.on_line(bob.id, "CONTROL BEGIN", t_);
  server_.on_line(bob.id, "MOVE HEAD LEFT 10 DEGREES", t_);
  server_.on_line(bob.id, "QUERY POSITION", t_);
  server_.on_line(bob.id, "SET head_speed 5", t_);
  EXPECT_EQ(bob.lines,
            (Lines{"OK COMMAND 1 COMPLETED", "KO COMMAND 2 453 control is held by operator",
                   "KO COMMAND 3 453 control is held by operator", "POSITION 0.000 0.000 1.00",
                   "OK COMMAND 4 COMPLETED", "KO COMMAND 5 453 control is held by operator"}));
  server_.on_line(eve.id, "MOVE HEAD LEFT 10 DEGREES", t_);
  server_.on_line(eve.id, "CONTROL BEGIN", t_);
  server_.on_line(eve.id, "QUERY SENSOR [grips]", t_);
  server_.on_line(eve.id, "STOP", t_);
  EXPECT_EQ(
      eve.lines,
      (Lines{"OK COMMAND 1 COMPLETED", "KO COMMAND 2 531 observer observes; observers may not MOVE",
             "KO COMMAND 3 531 profile of observer observes; it may not take control",
             "SENSOR grips r_thumb=0.250000", "OK COMMAND 4 COMPLETED", "OK COMMAND 5 COMPLETED"}));
  EXPECT_EQ(plant_.commands, 0) << "no other session moved the robot";

  // Control passes when its holder ends it; the others are told.
  EXPECT_EQ(send("CONTROL END"), (Lines{"OK COMMAND 3 COMPLETED"}));
  EXPECT_TRUE(bob.saw("NOTIFY STATE CONTROL none"));
  server_.on_line(bob.id, "CONTROL BEGIN", t_);
  EXPECT_EQ(bob.lines.back(), "OK COMMAND 6 COMPLETED");
  EXPECT_TRUE(eve.saw("NOTIFY STATE CONTROL pilot"));
  EXPECT_EQ(send("MOVE HEAD UP 5 DEGREES"), (Lines{"KO COMMAND 4 453 control is held by pilot"}));
  EXPECT_EQ(server_.controller(), "pilot");
}

TEST_F(CommandServerTest, LocalOverrideTakesControlBack) {
  connect_and_control();
  send("MOVE HEAD LEFT 60 DEGREES");  // 3
  for (int i = 0; i < 100; ++i) tick();
  server_.take_local_control(t_);
  EXPECT_TRUE(replied("KO COMMAND 3 450 control taken back by the local console"));
  EXPECT_TRUE(replied("NOTIFY STATE CONTROL local"));
  const double held = plant_.position(0);
  for (int i = 0; i < 100; ++i) tick();
  EXPECT_NEAR(plant_.position(0), held, 1e-12);
  EXPECT_EQ(send("MOVE HEAD LEFT 5 DEGREES"),
            (Lines{"KO COMMAND 4 453 control is held by the local console"}));
  EXPECT_EQ(send("CONTROL BEGIN"),
            (Lines{"KO COMMAND 5 453 control is held by the local console"}));
  server_.release_local_control(t_);
  EXPECT_EQ(send("CONTROL BEGIN"), (Lines{"OK COMMAND 6 COMPLETED"}));
}

TEST_F(CommandServerTest, WatchdogStopsTheRobotWhenTheControllingLinkIsLost) {
  connect_and_control();
  send("MOVE HEAD LEFT 80 DEGREES");  // 3
  send("MOVE HEAD UP 10 DEGREES");    // 4
  for (int i = 0; i < 200; ++i) tick();
  ASSERT_TRUE(replied("OK COMMAND 3 STARTED"));
  Console other(server_);
  server_.on_line(other.id, "CONNECT pilot", t_);
  const double lost_at = t_;
  server_.link_lost(session_, t_);
  EXPECT_TRUE(other.saw("NOTIFY STATE CONTROL operator (link lost)"));
  server_.on_line(other.id, "CONTROL BEGIN", t_);
  EXPECT_EQ(other.lines.back(), "KO COMMAND 2 453 control is held by operator (link lost)");

  // The motion goes on for watchdog_s (0.5 s), then the head stops within a tick.
  double stopped_at = -1, pan = plant_.position(0);
  for (int i = 0; i < 1000 && stopped_at < 0; ++i) {
    tick();
    if (std::abs(plant_.position(0) - pan) < 1e-12) stopped_at = t_;
    pan = plant_.position(0);
  }
  ASSERT_GT(stopped_at, 0) << "the head never stopped";
  EXPECT_GE(stopped_at - lost_at, 0.5 - 1e-9);
  EXPECT_LE(stopped_at - lost_at, 0.5 + 2 * kDt);
  EXPECT_LT(plant_.position(0), 79 * kDeg) << "stopped before the end of the move";
  EXPECT_TRUE(other.saw("NOTIFY STATE CONTROL none"));
  EXPECT_EQ(server_.controller(), "");

  // The same user connects again: the session resumes, its commands can be asked for.
  Console back(server_);
  server_.on_line(back.id, "CONNECT operator", t_);
  EXPECT_EQ(back.lines, (Lines{"OK COMMAND 1 COMPLETED", "NOTIFY STATE SESSION resumed 4"}));
  server_.on_line(back.id, "QUERY PARAM command.3", t_);
  server_.on_line(back.id, "QUERY PARAM command.4", t_);
  EXPECT_EQ(back.lines.at(2),
            "PARAM command.3 FAILED 451 link lost; stopped after watchdog_s = 0.5 s");
  EXPECT_EQ(back.lines.at(3), "OK COMMAND 5 COMPLETED") << "ids continue the lost connection's";
  EXPECT_EQ(back.lines.at(4),
            "PARAM command.4 FAILED 451 link lost; stopped after watchdog_s = 0.5 s");
  server_.on_line(back.id, "CONTROL BEGIN", t_);
  EXPECT_EQ(back.lines.back(), "OK COMMAND 7 COMPLETED");
}

TEST_F(CommandServerTest, ReconnectingWithinTheWatchdogKeepsTheMotion) {
  connect_and_control();
  send("MOVE HEAD LEFT 40 DEGREES");  // 3
  for (int i = 0; i < 100; ++i) tick();
  server_.link_lost(session_, t_);
  for (int i = 0; i < 100; ++i) tick();
  Console back(server_);
  server_.on_line(back.id, "CONNECT operator", t_);
  EXPECT_TRUE(back.saw("NOTIFY STATE SESSION resumed 3"));
  EXPECT_TRUE(back.saw("NOTIFY STATE CONTROL operator"));
  for (int i = 0; i < 2000 && !back.saw("OK COMMAND 3 COMPLETED"); ++i) tick();
  EXPECT_TRUE(back.saw("OK COMMAND 3 COMPLETED")) << "the resumed session hears the end";
  EXPECT_NEAR(plant_.position(0), 40 * kDeg, 0.5 * kDeg);
  EXPECT_EQ(server_.controller(), "operator");
}

TEST_F(CommandServerTest, LoginTimeout) {
  Console idle(server_);
  server_.tick(0);
  server_.tick(29.9);
  EXPECT_FALSE(server_.finished(idle.id));
  server_.tick(30.0);
  EXPECT_TRUE(server_.finished(idle.id));
  EXPECT_EQ(idle.lines, (Lines{"KO 421 no CONNECT within 30 s; closing"}));
}

// A robot with a user list; hashes of the cheapest cost, so the tests stay fast.
class AuthenticatedServerTest : public ::testing::Test {
 protected:
  static CommandServerOptions options() {
    CommandServerOptions o;
    rhr::core::UserDirectory d;
    d.profiles = {{"operator", rhr::core::ProfileRole::Operator},
                  {"observer", rhr::core::ProfileRole::Observer}};
    d.users["alice"] = {"alice",
                        rhr::core::hash_password("correct horse", rhr::core::HashCost::Minimal),
                        {"operator", "observer"}};
    d.users["bob"] = {
        "bob", rhr::core::hash_password("b0b", rhr::core::HashCost::Minimal), {"observer"}};
    o.users = std::move(d);
    return o;
  }
  AuthenticatedServerTest() : server_(plant_, nullptr, options()) {}
  // Sends a line and ticks until `n` more lines arrived (or 5 s of wall time).
  Lines exchange(Console& c, const std::string& line, std::size_t n = 1) {
    const std::size_t before = c.lines.size();
    server_.on_line(c.id, line, t_);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (c.lines.size() < before + n && std::chrono::steady_clock::now() < until) {
      server_.tick(t_ += 0.001);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return {c.lines.begin() + static_cast<std::ptrdiff_t>(before), c.lines.end()};
  }
  TestPlant plant_;
  CommandServer server_;
  double t_ = 0;
};

TEST_F(AuthenticatedServerTest, PasswordsAreChecked) {
  Console c(server_);
  EXPECT_EQ(exchange(c, "CONNECT operator"),
            (Lines{"KO COMMAND 1 535 this robot needs credentials: CONNECT <profile> <user> "
                   "<password>"}));
  EXPECT_EQ(exchange(c, "CONNECT pilot alice correct horse"),
            (Lines{"KO COMMAND 2 535 unknown profile 'pilot'"}));
  EXPECT_EQ(exchange(c, "CONNECT operator alice wrong"),
            (Lines{"KO COMMAND 3 535 bad user, password or profile"}));
  EXPECT_EQ(exchange(c, "CONNECT operator mallory correct horse"),
            (Lines{"KO COMMAND 4 535 bad user, password or profile"}))
      << "an unknown user is answered as a wrong password";
  EXPECT_EQ(exchange(c, "CONNECT operator bob b0b"),
            (Lines{"KO COMMAND 5 535 bad user, password or profile"}))
      << "bob may only observe";
  EXPECT_EQ(exchange(c, "QUERY POSITION"),
            (Lines{"KO COMMAND 6 530 not connected; send CONNECT <profile> first"}));
  EXPECT_EQ(exchange(c, "CONNECT operator alice correct horse"), (Lines{"OK COMMAND 7 COMPLETED"}));
  EXPECT_EQ(exchange(c, "CONTROL BEGIN"), (Lines{"OK COMMAND 8 COMPLETED"}));
  EXPECT_EQ(server_.controller(), "alice");

  Console b(server_);
  EXPECT_EQ(exchange(b, "CONNECT observer bob b0b"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(exchange(b, "MOVE HEAD UP 3 DEGREES"),
            (Lines{"KO COMMAND 2 531 bob observes; observers may not MOVE"}));
}

TEST_F(AuthenticatedServerTest, LinesAfterConnectWaitForTheCheckAndKeepTheirOrder) {
  Console c(server_);
  server_.on_line(c.id, "CONNECT operator alice correct horse", t_);
  server_.on_line(c.id, "CONTROL BEGIN", t_);
  server_.on_line(c.id, "QUERY POSITION", t_);
  EXPECT_TRUE(c.lines.empty()) << "nothing is answered before the password is checked";
  EXPECT_EQ(exchange(c, "STOP", 4),
            (Lines{"OK COMMAND 1 COMPLETED", "OK COMMAND 2 COMPLETED", "POSITION 0.000 0.000 1.00",
                   "OK COMMAND 3 COMPLETED", "OK COMMAND 4 COMPLETED"}));
}

TEST(Users, HashesAreSaltedAndVerify) {
  const std::string a = rhr::core::hash_password("pw", rhr::core::HashCost::Minimal);
  const std::string b = rhr::core::hash_password("pw", rhr::core::HashCost::Minimal);
  EXPECT_EQ(a.rfind("$argon2id$", 0), 0u) << a;
  EXPECT_NE(a, b) << "two hashes of one password differ (salt)";
  EXPECT_TRUE(rhr::core::verify_password(a, "pw"));
  EXPECT_FALSE(rhr::core::verify_password(a, "pW"));
  EXPECT_FALSE(rhr::core::verify_password("not a hash", "pw"));
  EXPECT_FALSE(rhr::core::verify_password("", ""));
}

TEST(Users, TheDecoyHashCostsWhatTheUsersHashesCost) {
  rhr::core::UserDirectory d;
  d.profiles = {{"operator", rhr::core::ProfileRole::Operator}};
  for (const char* name : {"a", "b"}) {
    d.users[name] = {
        name, rhr::core::hash_password("pw", rhr::core::HashCost::Minimal), {"operator"}};
  }
  auto parameters = [](const std::string& hash) {  // "$argon2id$v=19$m=..,t=..,p=1"
    std::size_t at = 0;
    for (int i = 0; i < 3; ++i) at = hash.find('$', at + 1);
    return hash.substr(0, at);
  };
  const std::string decoy = rhr::core::decoy_hash(d);
  EXPECT_EQ(parameters(decoy), parameters(d.users["a"].hash)) << decoy;
  EXPECT_NE(decoy, d.users["a"].hash);
  EXPECT_FALSE(rhr::core::verify_password(decoy, "pw"));
  EXPECT_FALSE(rhr::core::verify_password(decoy, ""));
}

TEST(Users, LoadsAndChecksTheFile) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("rhr-users-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto write = [&](const std::string& text) {
    std::ofstream(dir / "users.yaml") << text;
    return dir / "users.yaml";
  };
  const std::string hash = rhr::core::hash_password("pw", rhr::core::HashCost::Minimal);
  const auto good = rhr::core::UserDirectory::load(
      write("profiles: { operator: operator, observer: observer }\nusers:\n  alice: { hash: '" +
            hash + "', profiles: [operator] }\n"));
  EXPECT_EQ(good.users.at("alice").profiles, (std::vector<std::string>{"operator"}));
  auto fails = [&](const std::string& text, const std::string& needle) {
    try {
      rhr::core::UserDirectory::load(write(text));
      ADD_FAILURE() << "loaded: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  fails("profiles: { operator: pilot }\nusers: {}\n", "role must be operator or observer");
  fails("profiles: { operator: operator }\nusers:\n  a: { hash: plain, profiles: [operator] }\n",
        "not a crypto_pwhash_str line");
  fails(
      "profiles: { operator: operator }\nusers:\n  a: { hash: '" + hash + "', profiles: [root] }\n",
      "no profile 'root'");
  fails("[1, 2", "users.yaml");
  std::filesystem::remove_all(dir);
}

// 200,000 nested collections once went to yaml-cpp, whose guard answered "bad file";
// a users file of any size was read whole.
TEST(Users, DeepAndOversizedFilesAreRefusedWithThePlace) {
  rhr_test::TempDir dir;
  std::string deep = "profiles: { operator: operator }\nusers: ";
  for (int i = 0; i < 200000; ++i) deep += "{a: ";
  const auto deep_file = dir.write("deep.yaml", deep);
  std::string huge(std::size_t{1} << 20, '#');
  huge += "\n";
  const auto huge_file = dir.write("huge.yaml", huge);
  const auto cycle_file = dir.write("cycle.yaml", "profiles: &p { operator: *p }\nusers: {}\n");
  const std::vector<std::pair<std::filesystem::path, std::string>> cases = {
      {deep_file, deep_file.string() + ":2:" + std::to_string(8 + 63 * 4) +
                      ": nesting is too deep: more than 64 levels"},
      {huge_file, huge_file.string() + ": file is 1048577 bytes; the limit is 1048576 (1 MiB)"},
      {cycle_file, cycle_file.string() + ":1:26: alias '*p' is inside the node it names (a cycle)"},
  };
  for (const auto& [file, message] : cases) {
    try {
      rhr::core::UserDirectory::load(file);
      ADD_FAILURE() << "loaded " << file;
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), message);
    }
  }
}

// ---- limits: logins, backoff, connection slots, idle sessions, SET bounds, liveness ------

namespace {

using rhr::core::RcpServing;

// A robot with users (hashes of the cheapest cost) and the limits a test gives it; the
// test owns the clock, and the password checker runs on its own thread in wall time.
class GuardedServerTest : public ::testing::Test {
 protected:
  static CommandServerOptions with_users(RcpServing serving = {}) {
    CommandServerOptions o;
    rhr::core::UserDirectory d;
    d.profiles = {{"operator", rhr::core::ProfileRole::Operator},
                  {"observer", rhr::core::ProfileRole::Observer}};
    d.users["alice"] = {"alice",
                        rhr::core::hash_password("correct horse", rhr::core::HashCost::Minimal),
                        {"operator", "observer"}};
    d.users["bob"] = {
        "bob", rhr::core::hash_password("b0b", rhr::core::HashCost::Minimal), {"observer"}};
    o.users = std::move(d);
    o.serving = serving;
    return o;
  }
  void start(CommandServerOptions o) {
    server_ = std::make_unique<CommandServer>(plant_, nullptr, std::move(o));
    server_->tick(t_);
  }
  // A connection from `source`; the fixture keeps it as long as the server may write to it.
  Console* console(const std::string& source) {
    consoles_.push_back(std::make_unique<Console>(*server_, source));
    return consoles_.back().get();
  }
  // Ticks (1 ms of robot time per ms of wall time) until `c` has `n` lines, or 5 s.
  void settle(const Console& c, std::size_t n) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (c.lines.size() < n && std::chrono::steady_clock::now() < until) {
      server_->tick(t_ += 0.001);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  // Sends a line and returns the next line it gets once answered.
  std::string ask(Console& c, const std::string& line) {
    const std::size_t before = c.lines.size();
    server_->on_line(c.id, line, t_);
    settle(c, before + 1);
    return c.lines.size() > before ? c.lines[before] : "<no reply>";
  }
  // Robot time passes with no line.
  void wait(double seconds) {
    t_ += seconds;
    server_->tick(t_);
  }
  TestPlant plant_;
  std::unique_ptr<CommandServer> server_;
  std::vector<std::unique_ptr<Console>> consoles_;
  double t_ = 0;
};

}  // namespace

TEST_F(GuardedServerTest, ALoginFloodFromOneSourceDoesNotKeepAnotherSourceOut) {
  start(with_users());  // logins_per_source 2 of pending_logins 16
  std::vector<Console*> flood;
  for (int i = 0; i < 24; ++i) {
    flood.push_back(console("10.0.0.66"));
    server_->on_line(flood.back()->id, "CONNECT operator alice wrong", t_);
  }
  // Connections beyond sessions_per_source (16) were refused; of the rest two are checked.
  int refused = 0, checked = 0, busy = 0;
  for (const auto& c : flood) {
    if (c->id == 0) {
      EXPECT_EQ(c->lines, (Lines{"KO 421 too many connections from 10.0.0.66 "
                                 "(sessions_per_source = 16)"}));
      ++refused;
    } else if (c->lines.empty()) {
      ++checked;
    } else {
      EXPECT_EQ(c->lines, (Lines{"KO COMMAND 1 421 2 logins from 10.0.0.66 are being checked "
                                 "(logins_per_source); retry when one is answered"}));
      ++busy;
    }
  }
  EXPECT_EQ(refused, 8);
  EXPECT_EQ(checked, 2);
  EXPECT_EQ(busy, 14);
  // Meanwhile an operator at another address is checked, and gets in.
  auto op = console("10.0.0.1");
  EXPECT_EQ(ask(*op, "CONNECT operator alice correct horse"), "OK COMMAND 1 COMPLETED");
  EXPECT_EQ(ask(*op, "CONTROL BEGIN"), "OK COMMAND 2 COMPLETED");
  for (const auto& c : flood) {
    if (c->id != 0 && !c->lines.empty() && c->lines[0].find(" 421 ") == std::string::npos) {
      EXPECT_EQ(c->lines, (Lines{"KO COMMAND 1 535 bad user, password or profile"}));
    }
  }
}

TEST_F(GuardedServerTest, FailedLoginsFromASourceBackOffExponentiallyUpToTheCap) {
  RcpServing lim;
  lim.login_failures = 3;
  lim.backoff_s = 1;
  lim.backoff_max_s = 4;
  start(with_users(lim));
  auto c = console("10.0.0.66");
  for (int i = 1; i <= 3; ++i) {
    EXPECT_EQ(ask(*c, "CONNECT operator alice guess" + std::to_string(i)),
              "KO COMMAND " + std::to_string(i) + " 535 bad user, password or profile");
  }
  // The third failure starts the backoff: the password is not even checked, right or wrong.
  EXPECT_EQ(ask(*c, "CONNECT operator alice correct horse"),
            "KO COMMAND 4 455 too many failed logins from 10.0.0.66; retry in 1 s");
  wait(1.0);
  EXPECT_EQ(ask(*c, "CONNECT operator alice guess4"),
            "KO COMMAND 5 535 bad user, password or profile");
  EXPECT_EQ(ask(*c, "CONNECT operator alice guess5"),
            "KO COMMAND 6 455 too many failed logins from 10.0.0.66; retry in 2 s");
  wait(2.0);
  ask(*c, "CONNECT operator alice guess6");  // 7: 535, then 4 s
  EXPECT_EQ(ask(*c, "CONNECT operator alice guess7"),
            "KO COMMAND 8 455 too many failed logins from 10.0.0.66; retry in 4 s");
  wait(4.0);
  ask(*c, "CONNECT operator alice guess8");  // 9: 535, 8 s capped at backoff_max_s
  EXPECT_EQ(ask(*c, "CONNECT operator alice guess9"),
            "KO COMMAND 10 455 too many failed logins from 10.0.0.66; retry in 4 s");
  // Quiet for backoff_max_s after the backoff ended: the failures are forgotten.
  wait(4.0 + 4.0 + 0.01);
  EXPECT_EQ(ask(*c, "CONNECT operator alice correct horse"), "OK COMMAND 11 COMPLETED");
}

TEST_F(GuardedServerTest, AUsersBackoffHoldsBackItsGuessersNotTheUser) {
  RcpServing lim;
  lim.backoff_s = 10;
  lim.backoff_max_s = 60;
  start(with_users(lim));
  auto console_of_alice = console("10.0.0.5");
  EXPECT_EQ(ask(*console_of_alice, "CONNECT operator alice correct horse"),
            "OK COMMAND 1 COMPLETED");
  EXPECT_EQ(ask(*console_of_alice, "DISCONNECT"), "OK COMMAND 2 COMPLETED");
  // Three guessers at three addresses, one guess each: alice's account backs off.
  for (const char* source : {"10.0.1.1", "10.0.1.2", "10.0.1.3"}) {
    auto g = console(source);
    EXPECT_EQ(ask(*g, "CONNECT operator alice guess"),
              "KO COMMAND 1 535 bad user, password or profile");
  }
  auto again = console("10.0.1.1");
  EXPECT_EQ(ask(*again, "CONNECT operator alice correct horse"),
            "KO COMMAND 1 455 too many failed logins for alice; retry in 10 s")
      << "a source that failed for alice is held back, even with her password";
  // A new address that never failed for alice is checked, and so is alice's own console,
  // even after a typo of hers.
  auto elsewhere = console("10.0.2.9");
  EXPECT_EQ(ask(*elsewhere, "CONNECT observer alice correct horse"), "OK COMMAND 1 COMPLETED");
  auto home = console("10.0.0.5");
  EXPECT_EQ(ask(*home, "CONNECT operator alice typo"),
            "KO COMMAND 1 535 bad user, password or profile");
  EXPECT_EQ(ask(*home, "CONNECT operator alice correct horse"), "OK COMMAND 2 COMPLETED");

  // A name that does not exist earns the same backoff, with the same words.
  for (const char* source : {"10.0.3.1", "10.0.3.2", "10.0.3.3"}) {
    auto g = console(source);
    EXPECT_EQ(ask(*g, "CONNECT operator mallory guess"),
              "KO COMMAND 1 535 bad user, password or profile");
  }
  auto probe = console("10.0.3.2");
  EXPECT_EQ(ask(*probe, "CONNECT operator mallory guess"),
            "KO COMMAND 1 455 too many failed logins for mallory; retry in 10 s");
}

TEST_F(GuardedServerTest, EveryRefusedLoginIsAPasswordCheck) {
  start(with_users());
  // Unknown user, wrong password, a profile the user may not use: none is answered at once
  // (each waits for the checker, as a right password does), all three alike.
  for (const char* line : {"CONNECT operator mallory correct horse", "CONNECT operator alice wrong",
                           "CONNECT operator bob b0b"}) {
    SCOPED_TRACE(line);
    auto c = console("");
    server_->on_line(c->id, line, t_);
    EXPECT_TRUE(c->lines.empty()) << "answered before a check: " << c->lines.front();
    settle(*c, 1);
    EXPECT_EQ(c->lines, (Lines{"KO COMMAND 1 535 bad user, password or profile"}));
  }
}

TEST_F(GuardedServerTest, LinesBeyondTheHeldBoundAreEachRefusedWithTheirOwnId) {
  RcpServing lim;
  lim.held_lines = 2;
  start(with_users(lim));
  auto c = console("10.0.0.1");
  for (const char* line : {"CONNECT operator alice correct horse", "CONTROL BEGIN",
                           "QUERY POSITION", "STOP", "QUERY PARAM control"}) {
    server_->on_line(c->id, line, t_);
  }
  EXPECT_TRUE(c->lines.empty());
  settle(*c, 6);
  EXPECT_EQ(c->lines,
            (Lines{"OK COMMAND 1 COMPLETED", "OK COMMAND 2 COMPLETED", "POSITION 0.000 0.000 1.00",
                   "OK COMMAND 3 COMPLETED",
                   "KO COMMAND 4 421 line not taken: 2 lines were already waiting for the login "
                   "check (held_lines)",
                   "KO COMMAND 5 421 line not taken: 2 lines were already waiting for the login "
                   "check (held_lines)"}));
  EXPECT_EQ(ask(*c, "QUERY PARAM command.4"),
            "PARAM command.4 FAILED 421 line not taken: 2 lines were already waiting for the "
            "login check (held_lines)");
  EXPECT_EQ(c->lines.back(), "OK COMMAND 6 COMPLETED") << "ids go on after the refused lines";
}

TEST_F(GuardedServerTest, ConnectionSlotsPerSourceForTheNotLoggedInAndForOperators) {
  RcpServing lim;
  lim.max_sessions = 8;
  lim.reserved_sessions = 2;
  lim.sessions_per_source = 3;
  lim.pending_sessions = 4;
  CommandServerOptions open_robot;  // no users: CONNECT <profile> is enough
  open_robot.serving = lim;
  start(open_robot);
  std::vector<Console*> a;
  for (int i = 0; i < 4; ++i) a.push_back(console("10.0.0.66"));
  EXPECT_NE(a[2]->id, 0u);
  EXPECT_EQ(a[3]->id, 0u);
  EXPECT_EQ(a[3]->lines,
            (Lines{"KO 421 too many connections from 10.0.0.66 (sessions_per_source = 3)"}));
  // Four not logged in: a fifth makes room by closing the oldest of the busiest source.
  const Console* b = console("10.0.0.67");
  wait(0.1);
  auto c = console("10.0.0.68");
  EXPECT_NE(c->id, 0u);
  EXPECT_FALSE(server_->finished(b->id)) << "10.0.0.67 has one, 10.0.0.66 three";
  EXPECT_TRUE(server_->finished(a[0]->id));
  EXPECT_EQ(a[0]->lines,
            (Lines{"KO 421 the server is full; closing this connection, which has not logged in"}))
      << "the oldest of the source with the most";
  EXPECT_FALSE(server_->finished(a[1]->id));

  // Observers may fill max_sessions - reserved_sessions = 6 slots, not the last 2.
  std::vector<Console*> watchers;
  for (int i = 0; i < 7; ++i) {
    watchers.push_back(console("10.0.1." + std::to_string(i)));
    server_->on_line(watchers.back()->id, "CONNECT observer", t_);
  }
  for (int i = 0; i < 6; ++i) EXPECT_EQ(watchers[i]->lines, (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(watchers[6]->lines,
            (Lines{"KO COMMAND 1 421 the server is full: its last 2 of 8 connections are kept "
                   "for operators (reserved_sessions); closing"}));
  EXPECT_TRUE(server_->finished(watchers[6]->id));
  // Six observers and one connection not logged in: an operator still comes in, and another
  // after it, each closing a connection that had not logged in when the server was full.
  auto op = console("10.0.2.1");
  ASSERT_NE(op->id, 0u);
  server_->on_line(op->id, "CONNECT operator", t_);
  EXPECT_EQ(op->lines, (Lines{"OK COMMAND 1 COMPLETED"}));
  auto pending = console("10.0.2.2");
  ASSERT_NE(pending->id, 0u);
  auto op2 = console("10.0.2.3");
  ASSERT_NE(op2->id, 0u) << "the connection not logged in made room";
  EXPECT_TRUE(server_->finished(pending->id));
  server_->on_line(op2->id, "CONNECT pilot", t_);
  EXPECT_EQ(op2->lines, (Lines{"OK COMMAND 1 COMPLETED"}));
  // Eight logged in: the server is full, and says so.
  auto late = console("10.0.2.4");
  EXPECT_EQ(late->id, 0u);
  EXPECT_EQ(late->lines, (Lines{"KO 421 the server is full"}));
  // The local override needs no slot.
  server_->take_local_control(t_);
  EXPECT_TRUE(op->saw("NOTIFY STATE CONTROL local"));
  EXPECT_TRUE(watchers[0]->saw("NOTIFY STATE CONTROL local"));
  EXPECT_EQ(server_->controller(), "local");
}

TEST_F(GuardedServerTest, LoggedInSessionsWithoutControlAreClosedWhenIdle) {
  RcpServing lim;
  lim.idle_timeout_s = 2;
  CommandServerOptions o;
  o.serving = lim;
  start(o);
  auto watcher = console("10.0.0.1");
  auto chatty = console("10.0.0.2");
  auto pilot = console("10.0.0.3");
  server_->on_line(watcher->id, "CONNECT observer", t_);
  server_->on_line(chatty->id, "CONNECT observer", t_);
  server_->on_line(pilot->id, "CONNECT operator", t_);
  server_->on_line(pilot->id, "CONTROL BEGIN", t_);
  for (int i = 0; i < 3; ++i) {
    wait(0.9);
    server_->on_line(chatty->id, "QUERY PARAM control", t_);
  }
  EXPECT_TRUE(server_->finished(watcher->id));
  EXPECT_EQ(watcher->lines.back(), "KO 421 no line for 2 s (idle_timeout_s); closing");
  EXPECT_FALSE(server_->finished(chatty->id)) << "a line now and then keeps a session";
  EXPECT_FALSE(server_->finished(pilot->id)) << "the controller is not idle";
  EXPECT_EQ(server_->controller(), "operator");
}

TEST_F(GuardedServerTest, SetStaysWithinTheBoundsTheGraphSets) {
  RcpServing lim;
  lim.watchdog_s = {0.5, 0.1, 2};
  lim.head_speed = {30, 0, 60};
  CommandServerOptions o;
  o.serving = lim;
  start(o);
  auto c = console("10.0.0.1");
  EXPECT_EQ(ask(*c, "CONNECT operator"), "OK COMMAND 1 COMPLETED");
  EXPECT_EQ(ask(*c, "CONTROL BEGIN"), "OK COMMAND 2 COMPLETED");
  EXPECT_EQ(ask(*c, "SET watchdog_s 86400"),
            "KO COMMAND 3 501 watchdog_s must be a number in [0.1, 2] s (bounds set by the "
            "robot's graph)");
  EXPECT_EQ(ask(*c, "SET watchdog_s 0.05"),
            "KO COMMAND 4 501 watchdog_s must be a number in [0.1, 2] s (bounds set by the "
            "robot's graph)");
  EXPECT_EQ(ask(*c, "SET watchdog_s 2"), "OK COMMAND 5 COMPLETED");
  EXPECT_EQ(ask(*c, "SET head_speed 61"),
            "KO COMMAND 6 501 head_speed must be a number in [0, 60] degrees/s, not 0 (the "
            "joints' own limits, faster than the bound) (bounds set by the robot's graph)");
  EXPECT_EQ(ask(*c, "SET head_speed 0"),
            "KO COMMAND 7 501 head_speed must be a number in [0, 60] degrees/s, not 0 (the "
            "joints' own limits, faster than the bound) (bounds set by the robot's graph)");
  EXPECT_EQ(ask(*c, "SET head_speed 45"), "OK COMMAND 8 COMPLETED");
  server_->on_line(c->id, "QUERY PARAM watchdog_s", t_);
  server_->on_line(c->id, "QUERY PARAM head_speed", t_);
  EXPECT_EQ(Lines(c->lines.end() - 4, c->lines.end()),
            (Lines{"PARAM watchdog_s 2", "OK COMMAND 9 COMPLETED", "PARAM head_speed 45",
                   "OK COMMAND 10 COMPLETED"}));
}

TEST_F(CommandServerTest, WithoutABoundFromTheGraphAWatchdogOfADayIsRefused) {
  connect_and_control();
  EXPECT_EQ(send("SET watchdog_s 86400"),
            (Lines{"KO COMMAND 3 501 watchdog_s must be a number in [0.001, 5] s (bounds set by "
                   "the robot's graph)"}));
  EXPECT_EQ(send("QUERY PARAM watchdog_s"),
            (Lines{"PARAM watchdog_s 0.5", "OK COMMAND 4 COMPLETED"}));
}

namespace {

// One robot, one controller moving the head 80 degrees (about 1.4 s), and a liveness rule.
class LivenessTest : public ::testing::Test {
 protected:
  explicit LivenessTest(double liveness_s) : server_(plant_, nullptr, options(liveness_s)) {
    server_.tick(t_);
    server_.on_line(pilot_.id, "CONNECT operator", t_);
    server_.on_line(pilot_.id, "CONTROL BEGIN", t_);
    server_.on_line(watcher_.id, "CONNECT observer", t_);
    server_.on_line(pilot_.id, "MOVE HEAD LEFT 80 DEGREES", t_);  // 3
  }
  static CommandServerOptions options(double liveness_s) {
    CommandServerOptions o;
    o.liveness_s = liveness_s;
    return o;
  }
  // Runs the 1 kHz loop for `seconds`; the pilot sends a line every `every_s` (0: none).
  void run(double seconds, double every_s = 0) {
    double next = every_s;
    for (int i = 0; i < static_cast<int>(seconds / 0.001); ++i) {
      server_.tick(t_);
      plant_.step(0.001);
      t_ += 0.001;
      if (every_s > 0 && t_ >= next) {
        server_.on_line(pilot_.id, "QUERY PARAM control", t_);
        next += every_s;
      }
    }
  }
  TestPlant plant_;
  CommandServer server_;
  double t_ = 0;
  Console pilot_{server_, "10.0.0.1"};
  Console watcher_{server_, "10.0.0.2"};
};

class LivenessOn : public LivenessTest {
 protected:
  LivenessOn() : LivenessTest(0.5) {}
};
class LivenessOff : public LivenessTest {
 protected:
  LivenessOff() : LivenessTest(0) {}
};

}  // namespace

TEST_F(LivenessOn, ASilentControllerLosesItsMotionsAndControl) {
  run(0.6);
  EXPECT_TRUE(
      pilot_.saw("KO COMMAND 3 451 no line from operator for liveness_s = 0.5 s; "
                 "stopped"));
  EXPECT_TRUE(pilot_.saw("NOTIFY STATE CONTROL none")) << "the controller is told too";
  EXPECT_TRUE(watcher_.saw("NOTIFY STATE CONTROL none"));
  EXPECT_EQ(server_.controller(), "");
  const double stopped = plant_.position(0);
  EXPECT_LT(stopped, 40 * kDeg) << "stopped early, about 0.5 s into the move";
  run(0.5);
  EXPECT_NEAR(plant_.position(0), stopped, 1e-9) << "and stays stopped";
}

TEST_F(LivenessOn, AControllerThatSpeaksKeepsItsMotion) {
  run(2.0, 0.3);
  EXPECT_TRUE(pilot_.saw("OK COMMAND 3 COMPLETED"));
  EXPECT_NEAR(plant_.position(0), 80 * kDeg, 0.5 * kDeg);
  EXPECT_EQ(server_.controller(), "operator");
  run(1.0);  // silent with nothing moving: control stays
  EXPECT_EQ(server_.controller(), "operator");
}

TEST_F(LivenessOff, ASilentControllerKeepsItsMotionOnALongDelayLink) {
  run(2.0);
  EXPECT_TRUE(pilot_.saw("OK COMMAND 3 COMPLETED"));
  EXPECT_NEAR(plant_.position(0), 80 * kDeg, 0.5 * kDeg);
  EXPECT_EQ(server_.controller(), "operator");
}

// ---- USE OBJECT through the store, GOTO / GRAB / DROP, DIRECT ----------------------------

namespace {

using rhr::core::CommandServerComponents;

// A small real store in memory: the 1.0 calls the server makes, and enough of the rest.
class MemoryStore : public rhr::sdk::Store {
 public:
  void put_object(const rhr::sdk::ObjectRecord& object) override { objects_[object.id] = object; }
  std::optional<rhr::sdk::ObjectRecord> get_object(const std::string& id) const override {
    auto it = objects_.find(id);
    if (it == objects_.end()) return std::nullopt;
    return it->second;
  }
  std::vector<rhr::sdk::ObjectRecord> find_objects(
      const std::map<std::string, std::string>& attributes) const override {
    std::vector<rhr::sdk::ObjectRecord> out;
    for (const auto& [id, o] : objects_) {
      bool all = true;
      for (const auto& [k, v] : attributes) {
        auto a = o.attributes.find(k);
        all = all && a != o.attributes.end() && a->second == v;
      }
      if (all) out.push_back(o);
    }
    return out;
  }
  std::int64_t upload_skill(const std::string& object_id, const std::string& task,
                            const std::string& document,
                            const rhr::sdk::Provenance& provenance) override {
    if (!objects_.count(object_id)) throw rhr::sdk::StoreError("no object '" + object_id + "'");
    auto& versions = skills_[{object_id, task}];
    rhr::sdk::SkillRecord r;
    r.object_id = object_id;
    r.task = task;
    r.version = static_cast<std::int64_t>(versions.size()) + 1;
    r.document = document;
    r.provenance = provenance;
    versions.push_back(r);
    events_.push_back({static_cast<std::int64_t>(events_.size()) + 1, object_id, task, r.version});
    return r.version;
  }
  std::optional<rhr::sdk::SkillRecord> download_skill(
      const std::string& object_id, const std::string& task,
      std::optional<std::int64_t> version) const override {
    ++downloads;
    auto it = skills_.find({object_id, task});
    if (it == skills_.end() || it->second.empty()) return std::nullopt;
    const std::int64_t v = version.value_or(static_cast<std::int64_t>(it->second.size()));
    if (v < 1 || v > static_cast<std::int64_t>(it->second.size())) return std::nullopt;
    last_download = task + " v" + std::to_string(v);
    return it->second[static_cast<std::size_t>(v - 1)];
  }
  std::vector<rhr::sdk::SkillRecord> list_skills(const std::string& object_id) const override {
    if (fail) throw rhr::sdk::StoreError("database is locked");
    std::vector<rhr::sdk::SkillRecord> out;
    for (const auto& [key, versions] : skills_) {
      if (key.first == object_id && !versions.empty()) out.push_back(versions.back());
    }
    return out;
  }
  void put_behaviour(const rhr::sdk::Behaviour& b) override { behaviours_[b.name] = b; }
  std::optional<rhr::sdk::Behaviour> get_behaviour(const std::string& name) const override {
    auto it = behaviours_.find(name);
    if (it == behaviours_.end()) return std::nullopt;
    return it->second;
  }
  bool remove_behaviour(const std::string& name) override { return behaviours_.erase(name) > 0; }
  std::vector<rhr::sdk::Behaviour> list_behaviours() const override {
    std::vector<rhr::sdk::Behaviour> out;
    for (const auto& [n, b] : behaviours_) out.push_back(b);
    return out;
  }
  std::vector<rhr::sdk::StoreEvent> events_since(std::int64_t after) const override {
    std::vector<rhr::sdk::StoreEvent> out;
    for (const auto& e : events_) {
      if (e.sequence > after) out.push_back(e);
    }
    return out;
  }
  int subscribe(std::function<void(const rhr::sdk::StoreEvent&)>) override { return 1; }
  void unsubscribe(int) override {}
  std::size_t poll_notifications() override { return 0; }
  void acknowledge(const rhr::sdk::Acknowledgement& ack) override { acks_.push_back(ack); }
  std::vector<rhr::sdk::Acknowledgement> acknowledgements(const std::string& object_id,
                                                          const std::string& task) const override {
    std::vector<rhr::sdk::Acknowledgement> out;
    for (const auto& a : acks_) {
      if (a.object_id == object_id && a.task == task) out.push_back(a);
    }
    return out;
  }

  bool fail = false;
  mutable int downloads = 0;
  mutable std::string last_download;

 private:
  std::map<std::string, rhr::sdk::ObjectRecord> objects_;
  std::map<std::pair<std::string, std::string>, std::vector<rhr::sdk::SkillRecord>> skills_;
  std::map<std::string, rhr::sdk::Behaviour> behaviours_;
  std::vector<rhr::sdk::StoreEvent> events_;
  std::vector<rhr::sdk::Acknowledgement> acks_;
};

// Stand-ins that only exist: the server must see that the graph has the component.
class IdleManipulation : public rhr::sdk::Manipulation {
 public:
  std::vector<std::string> controlled_joints() const override { return {}; }
  void request(const rhr::sdk::ManipulationRequest&) override {}
  void update_frame(const std::string&, const Eigen::Isometry3d&) override {}
  rhr::sdk::JointCommand update(const rhr::sdk::JointState&, const rhr::sdk::SensorReadings&,
                                double, const std::vector<std::string>&) override {
    return {};
  }
  rhr::sdk::MotionStatus status() const override { return rhr::sdk::MotionStatus::Idle; }
  rhr::sdk::ManipulationFailure failure() const override { return {}; }
  Eigen::Isometry3d hand_pose(const std::string&) const override {
    return Eigen::Isometry3d::Identity();
  }
  rhr::sdk::Reachability reachable(const std::string&, const Eigen::Isometry3d&,
                                   bool) const override {
    return {};
  }
  bool holding(const std::string&) const override { return false; }
};
class IdleLocomotion : public rhr::sdk::Locomotion {
 public:
  std::vector<std::string> controlled_joints() const override { return {}; }
  void request(const rhr::sdk::LocomotionRequest&) override {}
  rhr::sdk::JointCommand update(const rhr::sdk::JointState&, const rhr::sdk::SensorReadings&,
                                double, const std::vector<std::string>&) override {
    return {};
  }
  rhr::sdk::MotionStatus status() const override { return rhr::sdk::MotionStatus::Idle; }
  rhr::sdk::Pose2D odometry() const override { return {}; }
  rhr::sdk::LocomotionState state() const override { return {}; }
  rhr::sdk::LocomotionFailure failure() const override { return {}; }
};

// A valid, stable skill document (D = 1, K = 1): ẋ = −(x − x_mean) + v_mean, so with the
// default means the field is ẋ = −x, whose attractor is the target 0.
std::string skill_document(double x_mean = 0, double v_mean = 0) {
  rhr::sdk::SkillModel m;
  m.method = "seds";
  m.state_names = {"x"};
  m.frame = "target";
  m.target = Eigen::VectorXd::Zero(1);
  m.priors = Eigen::VectorXd::Ones(1);
  m.means = {Eigen::Vector2d(x_mean, v_mean)};
  m.covariances = {(Eigen::MatrixXd(2, 2) << 1, -1, -1, 2).finished()};  // A = −1
  m.stability_margins = {-2};
  return rhr::sdk::to_document(m);
}

class CommandServerGraphTest : public ::testing::Test {
 protected:
  CommandServerGraphTest() : plant_(true) {
    store_.put_object({"door_handle", "door handle", {}});
    store_.put_object({"kettle", "kettle", {}});
    store_.put_object({"cup", "cup", {}});
    store_.upload_skill("door_handle", "push_left", skill_document(), {});
    store_.upload_skill("door_handle", "pull_down", "format: rhr-skill\n", {});  // v1: broken
    store_.upload_skill("door_handle", "pull_down", skill_document(), {});       // v2
    store_.upload_skill("cup", "pour", "format: rhr-skill\nformat_version: 1\n", {});
  }
  void make(CommandServerComponents parts) {
    server_ = std::make_unique<CommandServer>(plant_, std::move(parts));
    session_ = server_->open([this](const std::string& l) { replies_.push_back(l); });
  }
  void make_with_store() {
    CommandServerComponents parts;
    parts.store = &store_;
    make(std::move(parts));
  }
  Lines send(const std::string& line) {
    const std::size_t before = replies_.size();
    server_->on_line(session_, line, 0);
    return {replies_.begin() + static_cast<std::ptrdiff_t>(before), replies_.end()};
  }
  void connect_and_control() {
    ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
    ASSERT_EQ(send("CONTROL BEGIN"), (Lines{"OK COMMAND 2 COMPLETED"}));
  }

  TestPlant plant_;
  MemoryStore store_;
  Lines replies_;
  std::unique_ptr<CommandServer> server_;
  CommandServer::SessionId session_ = 0;
};

TEST_F(CommandServerGraphTest, UseWithoutAStoreIs504) {
  make({});
  connect_and_control();
  const std::string reason =
      " 504 USE needs a store of skills (store: in the graph), which this graph does not have";
  EXPECT_EQ(send("USE OBJECT(cup)"), (Lines{"KO COMMAND 3" + reason}));
  EXPECT_EQ(send("USE STRATEGY FOR 3 pour"), (Lines{"KO COMMAND 4" + reason}));
  EXPECT_EQ(send("USE OBJECT cup"), (Lines{"KO COMMAND 5" + reason})) << "before the arguments";
}

TEST_F(CommandServerGraphTest, UseNeedsControl) {
  make_with_store();
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("USE OBJECT(door_handle)"),
            (Lines{"KO COMMAND 2 531 send CONTROL BEGIN before USE"}));
  EXPECT_EQ(store_.downloads, 0);
}

TEST_F(CommandServerGraphTest, NoSkillNotifiesThatOneIsRequired) {
  make_with_store();
  connect_and_control();
  const std::string ko =
      "KO COMMAND 3 452 no skill for OBJECT(kettle) in the store; teach one, then send USE "
      "OBJECT(kettle) again";
  EXPECT_EQ(send("USE OBJECT(kettle)"),
            (Lines{"OK COMMAND 3 QUEUED", "NOTIFY SKILL REQUIRED FOR 3 OBJECT(kettle)", ko}));
  EXPECT_EQ(send("QUERY PARAM command.3"),
            (Lines{"PARAM command.3 FAILED" + ko.substr(12), "OK COMMAND 4 COMPLETED"}));
  // An object the store does not know at all is the same: a teacher has to show it.
  EXPECT_EQ(send("USE OBJECT(spoon)").at(1), "NOTIFY SKILL REQUIRED FOR 5 OBJECT(spoon)");
  EXPECT_EQ(send("USE STRATEGY FOR 3 pour"),
            (Lines{"KO COMMAND 6 550 no USE command 3 waits for a strategy"}));
}

TEST_F(CommandServerGraphTest, SelectStrategyThenTheChoiceDownloadsTheSkill) {
  make_with_store();
  connect_and_control();
  EXPECT_EQ(send("USE OBJECT(door_handle)"),
            (Lines{"OK COMMAND 3 QUEUED", "SELECT STRATEGY FOR 3 [pull_down, push_left]"}));
  EXPECT_EQ(send("QUERY PARAM command.3"),
            (Lines{"PARAM command.3 QUEUED", "OK COMMAND 4 COMPLETED"}));
  EXPECT_EQ(send("USE STRATEGY FOR 9 pull_down"),
            (Lines{"KO COMMAND 5 550 no USE command 9 waits for a strategy"}));
  EXPECT_EQ(send("USE STRATEGY FOR 3 twist"),
            (Lines{"KO COMMAND 6 550 no strategy 'twist' for command 3 (pull_down, push_left)"}));
  EXPECT_EQ(store_.downloads, 0) << "nothing chosen yet";
  EXPECT_EQ(send("USE STRATEGY FOR 3 pull_down"),
            (Lines{"OK COMMAND 7 COMPLETED",
                   "KO COMMAND 3 502 reproducing skill pull_down v2 of OBJECT(door_handle) needs "
                   "a manipulation component, which this graph does not have"}));
  EXPECT_EQ(store_.last_download, "pull_down v2") << "the version offered, downloaded";
  EXPECT_EQ(send("USE STRATEGY FOR 3 pull_down"),
            (Lines{"KO COMMAND 8 550 no USE command 3 waits for a strategy"}));
}

TEST_F(CommandServerGraphTest, AMalformedSkillDocumentHasItsOwnCode) {
  make_with_store();
  connect_and_control();
  EXPECT_EQ(send("USE OBJECT(cup)"),
            (Lines{"OK COMMAND 3 QUEUED", "SELECT STRATEGY FOR 3 [pour]"}));
  const Lines r = send("USE STRATEGY FOR 3 pour");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0], "OK COMMAND 4 COMPLETED");
  EXPECT_EQ(r[1].rfind("KO COMMAND 3 554 skill pour v1 of OBJECT(cup) is malformed: pour v1", 0),
            0u)
      << r[1];
}

TEST_F(CommandServerGraphTest, WithManipulationTheReproductionNeedsALearner) {
  IdleManipulation arm;
  CommandServerComponents parts;
  parts.store = &store_;
  parts.manipulation = &arm;
  make(std::move(parts));
  connect_and_control();
  ASSERT_EQ(send("USE OBJECT(door_handle)").size(), 2u);
  EXPECT_EQ(send("USE STRATEGY FOR 3 push_left"),
            (Lines{"OK COMMAND 4 COMPLETED",
                   "KO COMMAND 3 502 reproducing skill push_left v1 of OBJECT(door_handle) "
                   "needs a learner to turn the skill into a policy, and this robot's command "
                   "server is given none"}));
}

TEST_F(CommandServerGraphTest, ASkillWhoseCertificateDoesNotHoldIsRefused) {
  // The document claims a certificate (margin −2, certified: true), but its velocity mean
  // was edited: the field now vanishes at x = 0.5, not at the target.
  store_.put_object({"lever", "lever", {}});
  store_.upload_skill("lever", "yank", skill_document(0, 0.5), {});
  IdleManipulation arm;
  CommandServerComponents parts;
  parts.store = &store_;
  parts.manipulation = &arm;
  make(std::move(parts));
  connect_and_control();
  ASSERT_EQ(send("USE OBJECT(lever)").size(), 2u);
  const Lines r = send("USE STRATEGY FOR 3 yank");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[1],
            "KO COMMAND 3 554 skill yank v1 of OBJECT(lever) is not certified stable: component "
            "0: its field vanishes 0.5 from the target, not at it (tolerance 1e-06)");
}

TEST_F(CommandServerGraphTest, AStoredDocumentNestedTooDeeplyIsRefusedNotACrash) {
  // The attack of issue 17 §1: 200,000 nested '[' (a few hundred KB, under every size cap)
  // in a store that does not validate; the robot reads it when the operator picks it.
  std::string deep = "rhr_skill: 1\ntask: ";
  deep.append(200000, '[');
  store_.put_object({"lever", "lever", {}});
  store_.upload_skill("lever", "deep", deep + "\n", {});
  IdleManipulation arm;
  CommandServerComponents parts;
  parts.store = &store_;
  parts.manipulation = &arm;
  make(std::move(parts));
  connect_and_control();
  ASSERT_EQ(send("USE OBJECT(lever)").size(), 2u);
  const Lines r = send("USE STRATEGY FOR 3 deep");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[1].rfind("KO COMMAND 3 554 ", 0), 0u) << r[1];
  EXPECT_NE(r[1].find("nesting is too deep: more than 64 levels"), std::string::npos) << r[1];
  // The robot still serves.
  const Lines q = send("QUERY PARAM control");
  ASSERT_FALSE(q.empty());
  EXPECT_EQ(q.back(), "OK COMMAND 5 COMPLETED") << q.back();
}

TEST_F(CommandServerGraphTest, StopAndControlEndEndAWaitingUse) {
  make_with_store();
  connect_and_control();
  ASSERT_EQ(send("USE OBJECT(door_handle)").size(), 2u);
  EXPECT_EQ(send("STOP"),
            (Lines{"KO COMMAND 3 450 stopped by command 4", "OK COMMAND 4 COMPLETED"}));
  EXPECT_EQ(send("USE STRATEGY FOR 3 push_left"),
            (Lines{"KO COMMAND 5 550 no USE command 3 waits for a strategy"}));
  ASSERT_EQ(send("USE OBJECT(door_handle)").size(), 2u);
  EXPECT_EQ(send("CONTROL END"),
            (Lines{"KO COMMAND 6 450 control ended by command 7", "OK COMMAND 7 COMPLETED"}));
  EXPECT_EQ(store_.downloads, 0);
}

TEST_F(CommandServerGraphTest, AFailingStoreIs454) {
  make_with_store();
  connect_and_control();
  store_.fail = true;
  EXPECT_EQ(send("USE OBJECT(door_handle)"),
            (Lines{"KO COMMAND 3 454 the store cannot list the skills of OBJECT(door_handle): "
                   "database is locked"}));
}

TEST_F(CommandServerGraphTest, GoalsNameTheMissingComponent) {
  make_with_store();
  connect_and_control();
  const std::string loco = "locomotion component, which this graph does not have";
  const std::string arm = "manipulation component, which this graph does not have";
  EXPECT_EQ(send("GOTO OBJECT(cup)"), (Lines{"KO COMMAND 3 502 GOTO needs a " + loco}));
  EXPECT_EQ(send("GOTO 2 -1.5"), (Lines{"KO COMMAND 4 502 GOTO needs a " + loco}));
  EXPECT_EQ(send("GRAB OBJECT(cup)"), (Lines{"KO COMMAND 5 502 GRAB needs a " + arm}));
  EXPECT_EQ(send("DROP OBJECT(cup)"), (Lines{"KO COMMAND 6 502 DROP needs a " + arm}));
  EXPECT_EQ(plant_.commands, 0);
}

// Components that take a request, run for `ticks` updates, then complete (or fail), and
// remember what they were asked.
template <class Base, class Request>
class ScriptedMotion : public Base {
 public:
  std::vector<Request> requests;
  int ticks = 3;
  bool fail = false;
  std::vector<std::string> controlled_joints() const override { return {}; }
  void request(const Request& r) override {
    requests.push_back(r);
    left_ = ticks;
    status_ =
        r.type == Request::Stop ? rhr::sdk::MotionStatus::Stopped : rhr::sdk::MotionStatus::Running;
  }
  rhr::sdk::MotionStatus status() const override { return status_; }

 protected:
  void advance() {
    if (status_ == rhr::sdk::MotionStatus::Running && --left_ <= 0) {
      status_ = fail ? rhr::sdk::MotionStatus::Failed : rhr::sdk::MotionStatus::Completed;
    }
  }

 private:
  int left_ = 0;
  rhr::sdk::MotionStatus status_ = rhr::sdk::MotionStatus::Idle;
};
class ScriptedLocomotion
    : public ScriptedMotion<rhr::sdk::Locomotion, rhr::sdk::LocomotionRequest> {
 public:
  std::vector<double> dts;  // the dt of every update
  rhr::sdk::LocomotionFailure why;
  bool arrive = false;  // a completed go-to moves the odometry to its target
  rhr::sdk::Pose2D pose;
  rhr::sdk::JointCommand update(const rhr::sdk::JointState&, const rhr::sdk::SensorReadings&,
                                double dt, const std::vector<std::string>&) override {
    dts.push_back(dt);
    const bool was_running = status() == rhr::sdk::MotionStatus::Running;
    advance();
    if (arrive && was_running && status() == rhr::sdk::MotionStatus::Completed &&
        requests.back().type == rhr::sdk::LocomotionRequest::GoTo) {
      const auto& r = requests.back();
      pose = {r.x, r.y, r.heading_rad.value_or(pose.theta), 1};
    }
    return {};
  }
  rhr::sdk::Pose2D odometry() const override { return pose; }
  rhr::sdk::LocomotionState state() const override { return {}; }
  rhr::sdk::LocomotionFailure failure() const override {
    return status() == rhr::sdk::MotionStatus::Failed ? why : rhr::sdk::LocomotionFailure{};
  }
};
class ScriptedManipulation
    : public ScriptedMotion<rhr::sdk::Manipulation, rhr::sdk::ManipulationRequest> {
 public:
  rhr::sdk::ManipulationFailure why;
  std::vector<std::pair<std::string, Eigen::Isometry3d>> frames;  // every update_frame
  void update_frame(const std::string& frame, const Eigen::Isometry3d& pose) override {
    frames.emplace_back(frame, pose);
  }
  rhr::sdk::JointCommand update(const rhr::sdk::JointState&, const rhr::sdk::SensorReadings&,
                                double, const std::vector<std::string>&) override {
    advance();
    return {};
  }
  rhr::sdk::ManipulationFailure failure() const override {
    return status() == rhr::sdk::MotionStatus::Failed ? why : rhr::sdk::ManipulationFailure{};
  }
  Eigen::Isometry3d hand_pose(const std::string&) const override {
    return Eigen::Isometry3d::Identity();
  }
  rhr::sdk::Reachability reachable(const std::string&, const Eigen::Isometry3d&,
                                   bool) const override {
    return {};
  }
  bool holding(const std::string&) const override { return false; }
};

TEST_F(CommandServerGraphTest, MotionsRunThroughLocomotionAndManipulation) {
  ScriptedManipulation arm;
  ScriptedLocomotion legs;
  CommandServerComponents parts;
  parts.manipulation = &arm;
  parts.locomotion = &legs;
  make(std::move(parts));
  double t = 0;
  // The executive's progress lines (DROP's) are left out here.
  const auto tick = [&] {
    const std::size_t before = replies_.size();
    server_->tick(t += 0.01);
    Lines out;
    for (auto it = replies_.begin() + static_cast<std::ptrdiff_t>(before); it != replies_.end();
         ++it) {
      if (it->rfind("NOTIFY STATE PROGRESS", 0) != 0) out.push_back(*it);
    }
    return out;
  };
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("GRAB OBJECT(cup)"), (Lines{"KO COMMAND 2 531 send CONTROL BEGIN before GRAB"}));
  EXPECT_EQ(send("GRAB OBJECT cup"),
            (Lines{"KO COMMAND 3 500 expected '(' after OBJECT; usage: GRAB OBJECT(<id>)"}));
  ASSERT_EQ(send("CONTROL BEGIN"), (Lines{"OK COMMAND 4 COMPLETED"}));

  // Pipelined: a walk, a turn and a go-to queue and run one after the other.
  EXPECT_EQ(send("MOVE WALKING FORWARD 3 STEPS"), (Lines{"OK COMMAND 5 QUEUED"}));
  EXPECT_EQ(send("MOVE TURNING RIGHT 90 DEGREES"), (Lines{"OK COMMAND 6 QUEUED"}));
  EXPECT_EQ(send("GOTO 1.5 -2"), (Lines{"OK COMMAND 7 QUEUED"}));
  EXPECT_EQ(tick(), (Lines{"OK COMMAND 5 STARTED"}));
  EXPECT_EQ(tick(), Lines{});
  EXPECT_EQ(tick(), (Lines{"OK COMMAND 5 COMPLETED"}));
  EXPECT_EQ(tick(), (Lines{"OK COMMAND 6 STARTED"}));
  tick();
  EXPECT_EQ(tick(), (Lines{"OK COMMAND 6 COMPLETED"}));
  tick();
  tick();
  EXPECT_EQ(tick(), (Lines{"OK COMMAND 7 COMPLETED"}));
  ASSERT_EQ(legs.requests.size(), 3u);
  EXPECT_EQ(legs.requests[0].type, rhr::sdk::LocomotionRequest::Walk);
  EXPECT_EQ(legs.requests[0].steps, 3);
  EXPECT_EQ(legs.requests[1].type, rhr::sdk::LocomotionRequest::Turn);
  EXPECT_NEAR(legs.requests[1].angle_rad, -3.14159265358979 / 2, 1e-12);
  EXPECT_EQ(legs.requests[2].type, rhr::sdk::LocomotionRequest::GoTo);
  EXPECT_EQ(legs.requests[2].x, 1.5);
  EXPECT_EQ(legs.requests[2].y, -2.0);

  EXPECT_EQ(send("MOVE WALKING BACKWARD 0 STEPS"),
            (Lines{"KO COMMAND 8 501 MOVE WALKING needs a whole number of steps, 1 to 10000"}));
  EXPECT_EQ(send("GOTO OBJECT(cup)"),
            (Lines{"KO COMMAND 9 502 GOTO OBJECT needs a perception component to locate the "
                   "object, which this robot's command server does not have"}));

  // DROP releases the hand through manipulation.
  EXPECT_EQ(send("DROP OBJECT(cup)"), (Lines{"OK COMMAND 10 QUEUED"}));
  EXPECT_EQ(tick(), (Lines{"OK COMMAND 10 STARTED"}));
  tick();
  tick();
  EXPECT_EQ(tick(), (Lines{"OK COMMAND 10 COMPLETED"}));
  ASSERT_EQ(arm.requests.size(), 1u);
  EXPECT_EQ(arm.requests[0].type, rhr::sdk::ManipulationRequest::Release);

  // STOP pre-empts a walk and tells locomotion to stop.
  EXPECT_EQ(send("MOVE WALKING BACKWARD 2 STEPS"), (Lines{"OK COMMAND 11 QUEUED"}));
  EXPECT_EQ(tick(), (Lines{"OK COMMAND 11 STARTED"}));
  EXPECT_EQ(send("STOP"),
            (Lines{"KO COMMAND 11 450 stopped by command 12", "OK COMMAND 12 COMPLETED"}));
  EXPECT_EQ(legs.requests.back().type, rhr::sdk::LocomotionRequest::Stop);
  EXPECT_EQ(legs.requests[legs.requests.size() - 2].steps, -2);

  // A motion the component cannot complete fails with its own code.
  legs.fail = true;
  EXPECT_EQ(send("MOVE WALKING FORWARD 1 STEPS"), (Lines{"OK COMMAND 13 QUEUED"}));
  tick();
  tick();
  EXPECT_EQ(tick(), (Lines{"KO COMMAND 13 551 locomotion could not complete it"}));

  // Locomotion 2.0 says why a request failed, and the 551 reply carries it.
  legs.why = {rhr::sdk::LocomotionFailure::Fell, "torso pitch 52 deg"};
  EXPECT_EQ(send("MOVE WALKING FORWARD 1 STEPS"), (Lines{"OK COMMAND 14 QUEUED"}));
  tick();
  tick();
  EXPECT_EQ(tick(), (Lines{"KO COMMAND 14 551 locomotion: fell: torso pitch 52 deg"}));
  legs.why = {rhr::sdk::LocomotionFailure::Unreachable, "(9, 9) is inside crater c1"};
  EXPECT_EQ(send("GOTO 9 9"), (Lines{"OK COMMAND 15 QUEUED"}));
  tick();
  tick();
  EXPECT_EQ(
      tick(),
      (Lines{"KO COMMAND 15 551 locomotion: target unreachable: (9, 9) is inside crater c1"}));
  // Each update is given the time since the server's previous tick.
  ASSERT_FALSE(legs.dts.empty());
  EXPECT_NEAR(legs.dts.back(), 0.01, 1e-9);

  // Manipulation 2.0 says why too, and the 551 reply carries it.
  arm.fail = true;
  arm.why = {rhr::sdk::ManipulationFailure::GraspMissed, "the right grip sensor felt 0.0 N"};
  EXPECT_EQ(send("DROP OBJECT(cup)"), (Lines{"OK COMMAND 16 QUEUED"}));
  tick();
  tick();
  tick();
  EXPECT_EQ(tick(), (Lines{"KO COMMAND 16 551 DROP OBJECT(cup): manipulation: grasp missed: the "
                           "right grip sensor felt 0.0 N"}));
  EXPECT_TRUE(arm.requests.back().release_in_place);
}

TEST_F(CommandServerGraphTest, DirectNamesAComponentOfTheRobot) {
  IdleLocomotion legs;
  CommandServerComponents parts;
  parts.locomotion = &legs;
  parts.named = {{"plant", &plant_}, {"locomotion", &legs}};
  make(std::move(parts));
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("DIRECT locomotion gait slow"),
            (Lines{"KO COMMAND 2 502 component 'locomotion' has no direct interface"}));
  EXPECT_EQ(send("DIRECT plant"),
            (Lines{"KO COMMAND 3 502 component 'plant' has no direct interface"}));
  EXPECT_EQ(send("DIRECT arm open"),
            (Lines{"KO COMMAND 4 550 no component 'arm' in this robot (locomotion, plant)"}));
  EXPECT_EQ(send("DIRECT"), (Lines{"KO COMMAND 5 500 usage: DIRECT <command>"}));
}

TEST_F(CommandServerGraphTest, DirectWithoutComponents) {
  make({});
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("DIRECT locomotion gait slow"),
            (Lines{"KO COMMAND 2 550 no component 'locomotion' in this robot (none)"}));
}

// What the robot's perception has seen answers QUERY SENSOR [objects] (odometry frame) and
// locates GOTO and GRAB OBJECT; an object it has not seen is refused by name.
TEST_F(CommandServerGraphTest, ObjectsPerceptionSawAreListedAndReached) {
  ScriptedManipulation arm;
  ScriptedLocomotion legs;  // odometry at the origin
  rhr::core::WorldModel world;
  rhr::sdk::Detection cup;
  cup.object_id = "cup";
  cup.colour = "red";
  cup.position_base = Eigen::Vector3d(1.2, -0.5, 0.1);
  cup.covariance = Eigen::Matrix3d::Identity() * 1e-4;
  cup.confidence = 0.87;
  rhr::sdk::Detection unnamed = cup;
  unnamed.object_id.clear();
  // Seen from a base at (0.5, 0.25) facing +y: the cup is at (1.0, 1.45) in odometry.
  world.update({cup, unnamed}, rhr::sdk::Pose2D{0.5, 0.25, 3.14159265358979323846 / 2, 1});
  ASSERT_EQ(world.objects().size(), 1u) << "only catalogued objects are kept";
  CommandServerComponents parts;
  parts.manipulation = &arm;
  parts.locomotion = &legs;
  parts.world = &world;
  make(std::move(parts));
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("QUERY SENSOR [objects]"),
            (Lines{"SENSOR objects cup 1.000 1.450 0.100 0.00 0.87", "OK COMMAND 2 COMPLETED"}));
  EXPECT_EQ(send("QUERY SENSOR [sonar]"),
            (Lines{"KO COMMAND 3 501 unknown sensor label 'sonar' (encoders, contacts, grips, "
                   "imu, objects)"}));
  ASSERT_EQ(send("CONTROL BEGIN"), (Lines{"OK COMMAND 4 COMPLETED"}));
  legs.arrive = true;  // from here on each go-to ends at its target
  double t = 0;
  Lines seen;
  const auto run = [&](double seconds) {
    const std::size_t before = replies_.size();
    for (const double end = t + seconds; t < end - 1e-9;) server_->tick(t += 0.01);
    seen.assign(replies_.begin() + static_cast<std::ptrdiff_t>(before), replies_.end());
  };
  const auto got = [&](const std::string& line) {
    return std::find(seen.begin(), seen.end(), line) != seen.end();
  };
  // GOTO OBJECT walks first to an approach point, the cup 0.6 m ahead of the base and 0.07 m
  // to its right (where the whole of it is in view), heading so that the robot walks
  // straight at it; it looks there, then walks on to the stand-off, 0.22 m before the cup.
  const auto cup_in = [](const rhr::sdk::LocomotionRequest& go, const Eigen::Vector2d& at) {
    const double h = *go.heading_rad;
    const Eigen::Vector2d d = at - Eigen::Vector2d(go.x, go.y);
    return Eigen::Vector2d(std::cos(h) * d.x() + std::sin(h) * d.y(),
                           -std::sin(h) * d.x() + std::cos(h) * d.y());
  };
  EXPECT_EQ(send("GOTO OBJECT(cup)"), (Lines{"OK COMMAND 5 QUEUED"}));
  run(0.05);
  EXPECT_TRUE(got("OK COMMAND 5 STARTED")) << ::testing::PrintToString(seen);
  ASSERT_EQ(legs.requests.size(), 1u);
  const auto approach = legs.requests[0];
  EXPECT_EQ(approach.type, rhr::sdk::LocomotionRequest::GoTo);
  ASSERT_TRUE(approach.heading_rad.has_value());
  EXPECT_LT((cup_in(approach, {1.0, 1.45}) - Eigen::Vector2d(0.6, -0.07)).norm(), 1e-9);
  // From the origin towards the goal is the heading: the robot walks straight.
  EXPECT_NEAR(std::atan2(approach.y, approach.x), *approach.heading_rad, 1e-9);
  run(2);
  ASSERT_EQ(legs.requests.size(), 2u);
  const auto standoff = legs.requests[1];
  ASSERT_TRUE(standoff.heading_rad.has_value());
  EXPECT_NEAR(*standoff.heading_rad, *approach.heading_rad, 1e-12);
  EXPECT_LT((cup_in(standoff, {1.0, 1.45}) - Eigen::Vector2d(0.22, -0.07)).norm(), 1e-9);
  EXPECT_TRUE(got("OK COMMAND 5 COMPLETED")) << ::testing::PrintToString(seen);
  EXPECT_NE(std::find_if(replies_.begin(), replies_.end(),
                         [](const std::string& l) {
                           return l.rfind("NOTIFY STATE PROGRESS 5 GOTO OBJECT(cup) phase=looking",
                                          0) == 0;
                         }),
            replies_.end());

  // GRAB steps in to the hand's work spot and grasps the cup where the approach measured
  // it, in the base frame, the hand's orientation free; a sighting from nearer does not
  // move it.
  rhr::sdk::Detection near = cup;
  near.position_base = Eigen::Vector3d(0.14, -0.07, 0.1);
  world.update({near}, rhr::sdk::Pose2D{0, 0, 0, 1});
  EXPECT_EQ(send("GRAB OBJECT(cup)"), (Lines{"OK COMMAND 6 QUEUED"}));
  run(3.0);
  EXPECT_TRUE(got("OK COMMAND 6 COMPLETED")) << ::testing::PrintToString(seen);
  // It steps in, grasps, and steps back off what the cup stands on.
  ASSERT_EQ(legs.requests.size(), 4u);
  EXPECT_LT((cup_in(legs.requests[2], {1.0, 1.45}) - Eigen::Vector2d(0.14, -0.07)).norm(), 1e-9);
  EXPECT_EQ(legs.requests[3].type, rhr::sdk::LocomotionRequest::Walk);
  EXPECT_EQ(legs.requests[3].steps, -2);
  ASSERT_EQ(arm.requests.size(), 1u);
  EXPECT_EQ(arm.requests[0].type, rhr::sdk::ManipulationRequest::Grasp);
  EXPECT_EQ(arm.requests[0].object, "cup");
  EXPECT_EQ(arm.requests[0].frame, rhr::sdk::kBaseFrame);
  EXPECT_TRUE(arm.requests[0].position_only);
  EXPECT_LT((arm.requests[0].target.translation() - Eigen::Vector3d(0.14, -0.07, 0.1)).norm(),
            1e-9);
  EXPECT_TRUE(got("OK COMMAND 6 COMPLETED")) << ::testing::PrintToString(seen);
  // An object never seen: GRAB says so at once.
  EXPECT_EQ(send("GRAB OBJECT(kettle)"), (Lines{"OK COMMAND 7 QUEUED"}));
  run(0.05);
  EXPECT_TRUE(
      got("KO COMMAND 7 551 GRAB OBJECT(kettle): not seen: perception has not seen "
          "OBJECT(kettle) (QUERY SENSOR [objects] lists what it has seen)"))
      << ::testing::PrintToString(seen);
}

TEST_F(CommandServerGraphTest, ObjectsNeedPerception) {
  make({});
  ASSERT_EQ(send("CONNECT operator"), (Lines{"OK COMMAND 1 COMPLETED"}));
  EXPECT_EQ(send("QUERY SENSOR [objects]"),
            (Lines{"KO COMMAND 2 502 QUERY SENSOR objects needs a perception component, which "
                   "this robot does not have"}));
}

// A learner that turns any model into ẋ = −(x − target), of the model's dimension.
class LinearLearner : public rhr::sdk::Learner {
 public:
  std::vector<std::string> methods() const override { return {"seds"}; }
  rhr::sdk::SkillModel learn(const rhr::sdk::DemonstrationSet&,
                             const rhr::sdk::ProgressCallback&) override {
    throw std::invalid_argument("LinearLearner does not learn");
  }
  std::unique_ptr<rhr::sdk::Policy> policy(const rhr::sdk::SkillModel& model) const override {
    class Linear : public rhr::sdk::Policy {
     public:
      explicit Linear(Eigen::VectorXd target) : target_(std::move(target)) {}
      std::size_t dimension() const override { return static_cast<std::size_t>(target_.size()); }
      Eigen::VectorXd velocity(const Eigen::VectorXd& x) const override { return target_ - x; }

     private:
      Eigen::VectorXd target_;
    };
    return std::make_unique<Linear>(model.target);
  }
};

// USE OBJECT → USE STRATEGY: the certified skill becomes the learner's policy, reproduced
// by manipulation in the object's frame where perception saw it; the reply is the USE
// command's STARTED and COMPLETED (or 551 with manipulation's reason).
TEST_F(CommandServerGraphTest, TheChosenSkillIsReproducedInTheObjectsFrame) {
  ScriptedManipulation arm;
  LinearLearner learner;
  rhr::core::WorldModel world;
  rhr::sdk::Detection handle;
  handle.object_id = "door_handle";
  handle.position_base = Eigen::Vector3d(0.3, -0.1, 0.2);
  handle.confidence = 0.9;
  world.update({handle}, rhr::sdk::Pose2D{});
  CommandServerComponents parts;
  parts.store = &store_;
  parts.manipulation = &arm;
  parts.learner = &learner;
  parts.world = &world;
  make(std::move(parts));
  connect_and_control();
  ASSERT_EQ(send("USE OBJECT(door_handle)").size(), 2u);
  EXPECT_EQ(send("USE STRATEGY FOR 3 push_left"), (Lines{"OK COMMAND 4 COMPLETED"}));
  double t = 0;
  const auto tick = [&] {
    const std::size_t before = replies_.size();
    server_->tick(t += 0.01);
    return Lines(replies_.begin() + static_cast<std::ptrdiff_t>(before), replies_.end());
  };
  EXPECT_EQ(tick(), (Lines{"OK COMMAND 3 STARTED"}));
  tick();
  EXPECT_EQ(tick(), (Lines{"OK COMMAND 3 COMPLETED"}));
  ASSERT_EQ(arm.requests.size(), 1u);
  const auto& r = arm.requests[0];
  EXPECT_EQ(r.type, rhr::sdk::ManipulationRequest::Reproduce);
  EXPECT_EQ(r.frame, "door_handle");
  EXPECT_LT((r.frame_pose.translation() - Eigen::Vector3d(0.3, -0.1, 0.2)).norm(), 1e-9);
  ASSERT_TRUE(r.policy);
  EXPECT_EQ(r.policy->dimension(), 1u) << "the skill document's dimension";
  EXPECT_EQ(r.attractor.size(), 1);

  // A reproduction manipulation cannot complete fails with its reason.
  arm.fail = true;
  arm.why = {rhr::sdk::ManipulationFailure::Fault, "a policy of the hand's pose is 3-D"};
  ASSERT_EQ(send("USE OBJECT(door_handle)").size(), 2u);
  EXPECT_EQ(send("USE STRATEGY FOR 5 push_left"), (Lines{"OK COMMAND 6 COMPLETED"}));
  tick();
  tick();
  EXPECT_EQ(tick(), (Lines{"KO COMMAND 5 551 manipulation: fault: a policy of the hand's pose is "
                           "3-D"}));
}

TEST_F(CommandServerGraphTest, AReproductionNeedsToKnowWhereTheObjectIs) {
  ScriptedManipulation arm;
  LinearLearner learner;
  CommandServerComponents parts;
  parts.store = &store_;
  parts.manipulation = &arm;
  parts.learner = &learner;
  make(std::move(parts));
  connect_and_control();
  ASSERT_EQ(send("USE OBJECT(door_handle)").size(), 2u);
  EXPECT_EQ(send("USE STRATEGY FOR 3 push_left"),
            (Lines{"OK COMMAND 4 COMPLETED",
                   "KO COMMAND 3 502 reproducing skill push_left v1 of OBJECT(door_handle) needs "
                   "a perception component to locate the object, which this robot's command "
                   "server does not have"}));
  EXPECT_TRUE(arm.requests.empty());
}

// The SDK's default Store::import_contents, which this store keeps, does not know a store's
// document rule: it takes the strict one and refuses a malformed document before it writes.
TEST(StoreDefaultImport, AMalformedDocumentIsRefusedBeforeAnythingIsWritten) {
  MemoryStore store;
  rhr::sdk::StoreContents contents;
  contents.objects.push_back({"spoon", "spoon", {}});
  rhr::sdk::SkillRecord v;
  v.object_id = "spoon";
  v.task = "stir";
  v.version = 1;
  v.document = "feed v1";
  contents.versions.push_back(v);
  try {
    store.import_contents(contents);
    ADD_FAILURE() << "a malformed document was imported";
  } catch (const rhr::sdk::StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("stir"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(store.get_object("spoon").has_value()) << "the refused import wrote its object";
}

}  // namespace
