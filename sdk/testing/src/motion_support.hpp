#pragma once
// A stand-in plant for the locomotion and manipulation suites: joint positions follow
// the commands exactly, and every command is checked against the controlled joints.
// Private to the contract library.

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/manipulation.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/types.hpp"

namespace rhr::testing::detail {

class EchoPlant {
 public:
  // The plant's joints: the controlled ones between two the component does not know, so
  // that indices and names cannot be confused.
  explicit EchoPlant(const std::vector<std::string>& controlled)
      : controlled_(controlled.begin(), controlled.end()) {
    names_.push_back("contract_extra_a");
    names_.insert(names_.end(), controlled.begin(), controlled.end());
    names_.push_back("contract_extra_b");
    const auto n = static_cast<Eigen::Index>(names_.size());
    state_.position = Eigen::VectorXd::Zero(n);
    state_.velocity = Eigen::VectorXd::Zero(n);
    state_.effort = Eigen::VectorXd::Zero(n);
  }

  const std::vector<std::string>& names() const { return names_; }
  const sdk::JointState& state() const { return state_; }
  // What a robot without IMU or contact switches senses: its encoders.
  sdk::SensorReadings sensors() const {
    sdk::SensorReadings r;
    r.time_s = state_.time_s;
    r.encoders = state_.position;
    return r;
  }

  // Checks `command` and applies it over the next `dt` seconds, then advances time.
  void apply(const sdk::JointCommand& command, double dt) {
    state_.velocity.setZero();
    if (command.joints.size() != command.modes.size() ||
        static_cast<Eigen::Index>(command.joints.size()) != command.values.size()) {
      problem("command has " + std::to_string(command.joints.size()) + " joints, " +
              std::to_string(command.modes.size()) + " modes and " +
              std::to_string(command.values.size()) + " values");
      state_.time_s += dt;
      return;
    }
    for (std::size_t i = 0; i < command.joints.size(); ++i) {
      const std::size_t j = command.joints[i];
      if (j >= names_.size()) {
        problem("command names joint index " + std::to_string(j) + " of " +
                std::to_string(names_.size()));
        continue;
      }
      if (controlled_.count(names_[j]) == 0) {
        problem("command names joint '" + names_[j] + "', not one of controlled_joints()");
        continue;
      }
      const double value = command.values[static_cast<Eigen::Index>(i)];
      if (!std::isfinite(value) && command.modes[i] != sdk::JointMode::Passive) {
        problem("command gives joint '" + names_[j] + "' the value " + std::to_string(value));
        continue;
      }
      const auto k = static_cast<Eigen::Index>(j);
      switch (command.modes[i]) {
        case sdk::JointMode::Position:
          if (dt > 0) state_.velocity[k] = (value - state_.position[k]) / dt;
          state_.position[k] = value;
          break;
        case sdk::JointMode::Velocity:
          state_.velocity[k] = value;
          state_.position[k] += value * dt;
          break;
        case sdk::JointMode::Torque:
          state_.effort[k] = value;
          break;
        case sdk::JointMode::Passive:
          break;
      }
    }
    state_.time_s += dt;
  }

 private:
  // Records a failure; after a few, further ones would only repeat them.
  void problem(const std::string& what) {
    ++problems_;
    if (problems_ <= 5) ADD_FAILURE() << what;
    if (problems_ == 6) ADD_FAILURE() << "further command problems are not shown";
  }

  std::set<std::string> controlled_;
  std::vector<std::string> names_;
  sdk::JointState state_;
  int problems_ = 0;
};

// Drives `component` (Locomotion or Manipulation) against `plant` until its status
// leaves Running or `max_updates` pass; returns the last status.
// Locomotion 2.0 and Manipulation 2.0 are also given the sensors and dt.
inline sdk::JointCommand next_command(sdk::Locomotion& locomotion, const EchoPlant& plant,
                                      double dt) {
  return locomotion.update(plant.state(), plant.sensors(), dt, plant.names());
}
inline sdk::JointCommand next_command(sdk::Manipulation& manipulation, const EchoPlant& plant,
                                      double dt) {
  return manipulation.update(plant.state(), plant.sensors(), dt, plant.names());
}

template <class Component>
sdk::MotionStatus drive(Component& component, EchoPlant& plant, int max_updates, double dt = 0.01) {
  for (int i = 0; i < max_updates; ++i) {
    plant.apply(next_command(component, plant, dt), dt);
    if (component.status() != sdk::MotionStatus::Running) break;
  }
  return component.status();
}

}  // namespace rhr::testing::detail
