#pragma once
// What the simbody plant's tests and the plant's benchmarks share without GoogleTest: a
// file's text, and the plugin's default frames for HOAP-3 as WorldOptions.

#include <fstream>
#include <sstream>
#include <string>

#include "world.hpp"

namespace rhr_sim_test {

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The plugin's defaults, as WorldOptions.
inline rhr::plugins::simbody::WorldOptions hoap3_options() {
  rhr::plugins::simbody::WorldOptions o;
  o.contact_frames = {"r_sole_fl", "r_sole_fr", "r_sole_rl", "r_sole_rr",
                      "l_sole_fl", "l_sole_fr", "l_sole_rl", "l_sole_rr"};
  o.grasp_frames = {"r_hand_tip", "l_hand_tip"};
  o.gripper_joints = {"r_gripper", "l_gripper"};
  o.grip_frames = {"r_grip_sensor", "l_grip_sensor"};
  o.camera_frames = {"r_camera", "l_camera"};
  return o;
}

}  // namespace rhr_sim_test
