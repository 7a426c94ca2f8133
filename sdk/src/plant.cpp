#include "rhr/sdk/plant.hpp"

namespace rhr::sdk {

const char* to_string(JointMode mode) {
  switch (mode) {
    case JointMode::Position:
      return "position";
    case JointMode::Velocity:
      return "velocity";
    case JointMode::Torque:
      return "torque";
    case JointMode::Passive:
      return "passive";
  }
  return "?";
}

JointCommand& JointCommand::add(std::size_t joint, JointMode mode, double value) {
  joints.push_back(joint);
  modes.push_back(mode);
  values.conservativeResize(values.size() + 1);
  values[values.size() - 1] = value;
  return *this;
}

JointCommand JointCommand::positions(const Eigen::VectorXd& q) {
  JointCommand c;
  for (Eigen::Index i = 0; i < q.size(); ++i) c.joints.push_back(static_cast<std::size_t>(i));
  c.modes.assign(static_cast<std::size_t>(q.size()), JointMode::Position);
  c.values = q;
  return c;
}

JointCommand JointCommand::velocities(const Eigen::VectorXd& qd) {
  JointCommand c = positions(qd);
  c.modes.assign(c.modes.size(), JointMode::Velocity);
  return c;
}

cv::Mat Plant::render(const std::string& camera) const {
  throw std::out_of_range("plant has no camera '" + camera + "'");
}

void Plant::apply_wrench(const ExternalWrench& wrench) {
  throw Unsupported("plant cannot apply external wrenches (asked for link '" + wrench.link + "')");
}

std::size_t Plant::joint_index(const std::string& name) const {
  const auto& names = joint_names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return i;
  }
  throw std::out_of_range("plant has no joint '" + name + "'");
}

}  // namespace rhr::sdk
