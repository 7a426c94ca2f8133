// dls_arm reproducing a learned skill on the simbody plant (issue 13 §5): the control cost
// of one 1 kHz tick of reproduction, median over the ticks (the policy's GMR, the CLIK's
// damped least squares, the joint and speed limits: one Manipulation::update), for a 3-D
// position policy and a 7-D position and axis-angle policy, each beside the plant's own
// 1 ms step in the same run. The policies are seds_gmm models learned from synthetic
// demonstrations that converge on a pose the right hand reaches; all three plugins are
// loaded through the runtime's loader.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "bench_report.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/kinematics.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/stability.hpp"
#include "rhr/sdk/task_space.hpp"

namespace {

struct Rig {
  rhr::core::ComponentHandle plant_h, arm_h;
  rhr::sdk::Plant* plant = nullptr;
  rhr::sdk::Manipulation* arm = nullptr;
};

Rig make_rig(rhr::core::PluginLoader& loader) {
  Rig r{loader.create("simbody", rhr::sdk::Kind::Plant),
        loader.create("dls_arm", rhr::sdk::Kind::Manipulation)};
  r.plant = r.plant_h.as<rhr::sdk::Plant>();
  r.arm = r.arm_h.as<rhr::sdk::Manipulation>();
  rhr::sdk::ComponentContext pc;
  pc.role = "robot";
  pc.name = "plant";
  pc.base_dir = RHR_BENCH_MODELS_DIR;
  rhr::sdk::Params pp;
  pp.apply_defaults(r.plant_h.info().parameters);
  r.plant->configure(pc, pp);
  rhr::sdk::ComponentContext ac = pc;
  ac.name = "manipulation";
  auto* plant = r.plant;
  ac.find_peer = [plant](const std::string& n) -> rhr::sdk::Component* {
    return n == "plant" ? plant : nullptr;
  };
  rhr::sdk::Params ap;
  ap.apply_defaults(r.arm_h.info().parameters);
  r.arm->configure(ac, ap);
  for (int i = 0; i < 300; ++i) {
    r.plant->command(
        r.arm->update(r.plant->joint_state(), r.plant->sensors(), 1e-3, r.plant->joint_names()));
    r.plant->step(1e-3);
  }
  return r;
}

// Four demonstrations from near `start` to the origin of the state (the attractor), each
// bending a little differently; `dims` 3 (position) or 7 (position, axis, angle).
rhr::sdk::DemonstrationSet demonstrations(const Eigen::VectorXd& start) {
  rhr::sdk::DemonstrationSet set;
  const auto d = start.size();
  set.state_names = rhr::sdk::task_space_names(
      d == 3 ? rhr::sdk::TaskSpaceParts::Position : rhr::sdk::TaskSpaceParts::Both,
      rhr::sdk::OrientationCoordinates::AxisAngle);
  set.frame = "target";
  Eigen::VectorXd goal = Eigen::VectorXd::Zero(d);
  if (d == 7) goal[5] = 1;  // axis z, angle 0
  for (int k = 0; k < 4; ++k) {
    rhr::sdk::Demonstration demo;
    demo.id = k;
    const int n = 200;
    demo.time_s.resize(n);
    demo.position.resize(d, n);
    Eigen::VectorXd from = start;
    from[0] += 0.01 * (k - 1.5);
    from[1] += 0.008 * ((k % 2) ? 1 : -1);
    for (int i = 0; i < n; ++i) {
      const double t = 2.0 * i / (n - 1);
      const double s = std::exp(-2.5 * t) * (1 - t / 2.0);
      demo.time_s[i] = t;
      demo.position.col(i) = goal + s * (from - goal);
      demo.position(2, i) += 0.01 * std::sin(rhr::sdk::kPi * t / 2) * (k - 1.5) * s;
    }
    set.demos.push_back(demo);
  }
  return set;
}

struct Cost {
  double arm_us = 0, plant_us = 0;
};

Cost reproduce(rhr::core::PluginLoader& loader, rhr::sdk::Learner& learner, bool pose) {
  Rig rig = make_rig(loader);
  // The target: a pose the right hand reaches, well in front of the body.
  const auto model = rhr::sdk::RobotModel::from_urdf_string(rig.plant->robot_description());
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.dof()));
  q[static_cast<Eigen::Index>(*model.joint_index("r_shoulder_pitch"))] = 0.9;
  q[static_cast<Eigen::Index>(*model.joint_index("r_elbow"))] = -0.8;
  const Eigen::Isometry3d frame = model.link_pose(q, "r_hand_tip");
  const Eigen::Isometry3d in_frame = frame.inverse() * rig.arm->hand_pose("right");
  Eigen::VectorXd start(pose ? 7 : 3);
  start.head<3>() = in_frame.translation();
  if (pose) {
    const auto aa = rhr::sdk::continuous_axis_angle(in_frame.linear());
    start.segment<3>(3) = aa.axis;
    start[6] = aa.angle;
  }
  const rhr::sdk::SkillModel skill = learner.learn(demonstrations(start), {});
  if (!rhr::sdk::certify(skill).certified) return {};
  rhr::sdk::ManipulationRequest r;
  r.type = rhr::sdk::ManipulationRequest::Reproduce;
  r.frame = "target";
  r.frame_pose = frame;
  r.policy = learner.policy(skill);
  r.attractor = skill.target;
  r.tolerance_m = 1e-4;  // keep it running for the whole measurement
  r.tolerance_rad = 1e-4;
  rig.arm->request(r);
  std::vector<double> arm_s, plant_s;
  int ticks = 0;
  // Only ticks of a running reproduction count (a stopped arm's update is a hold).
  for (int i = 0; i < 2000 && rig.arm->status() == rhr::sdk::MotionStatus::Running; ++i, ++ticks) {
    const auto a = std::chrono::steady_clock::now();
    const auto cmd = rig.arm->update(rig.plant->joint_state(), rig.plant->sensors(), 1e-3,
                                     rig.plant->joint_names());
    const auto b = std::chrono::steady_clock::now();
    rig.plant->command(cmd);
    rig.plant->step(1e-3);
    const auto c = std::chrono::steady_clock::now();
    arm_s.push_back(std::chrono::duration<double>(b - a).count());
    plant_s.push_back(std::chrono::duration<double>(c - b).count());
  }
  if (ticks < 500) {
    std::fprintf(stderr, "manipulation bench: the %s reproduction ended after %d ticks (%s: %s)\n",
                 pose ? "7-D" : "3-D", ticks, rhr::sdk::to_string(rig.arm->status()),
                 rig.arm->failure().detail.c_str());
    return {};
  }
  // Medians: a shared machine's preemptions land on single ticks.
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  return {1e6 * median(arm_s), 1e6 * median(plant_s)};
}

}  // namespace

int main() {
  rhr::core::SearchPath path;
  path.add(RHR_BENCH_PLUGIN_DIR, "bench");
  rhr::core::PluginLoader loader(rhr::core::PluginCatalog::discover(path));
  auto lh = loader.create("seds_gmm", rhr::sdk::Kind::Learner);
  auto* learner = lh.as<rhr::sdk::Learner>();
  rhr::sdk::ComponentContext ctx;
  rhr::sdk::Params params;
  params.set("k", std::int64_t{2});
  params.set("seed", std::int64_t{1});
  params.apply_defaults(lh.info().parameters);
  learner->configure(ctx, params);
  for (const bool pose : {false, true}) {
    const Cost c = reproduce(loader, *learner, pose);
    rhr::bench::emit("manipulation", pose ? "reproduce_tick_7d_us" : "reproduce_tick_3d_us",
                     c.arm_us, "us", "simbody_step_us", c.plant_us);
  }
  return 0;
}
