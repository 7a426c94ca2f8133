// What the world reports: frames and poses, joint state, sensors and ground truth.
#include "world_internal.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rhr::plugins::simbody {

using Eigen::Isometry3d;
using Eigen::Vector3d;

bool World::has_frame(const std::string& frame) const { return impl_->frames.count(frame) > 0; }

int World::frame_body(const std::string& frame) const {
  const auto it = impl_->frames.find(frame);
  if (it == impl_->frames.end()) throw std::out_of_range("no link or frame '" + frame + "'");
  return it->second.body;
}

Eigen::Isometry3d World::body_pose(int body) const {
  if (body < 0) return Isometry3d::Identity();
  return impl_->bodies.at(static_cast<std::size_t>(body)).x;
}

Eigen::Isometry3d World::frame_pose(const std::string& frame) const {
  const auto it = impl_->frames.find(frame);
  if (it == impl_->frames.end()) {
    throw std::out_of_range("no link or frame '" + frame + "' in the robot");
  }
  return impl_->bodies[static_cast<std::size_t>(it->second.body)].x * it->second.offset;
}

sdk::JointState World::joint_state() const {
  const auto& w = *impl_;
  sdk::JointState s;
  const auto n = static_cast<Eigen::Index>(w.joints.size());
  s.time_s = time_;
  s.position.resize(n);
  s.velocity.resize(n);
  s.effort.resize(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto& joint = w.joints[static_cast<std::size_t>(j)];
    s.position[j] = w.state.getQ()[joint.q];
    s.velocity[j] = w.state.getU()[joint.u];
    s.effort[j] = joint.effort;
  }
  return s;
}

sdk::SensorReadings World::sensors() const {
  const auto& w = *impl_;
  sdk::SensorReadings r;
  r.time_s = time_;
  r.encoders = joint_state().position;
  const Isometry3d x = w.bodies[static_cast<std::size_t>(w.imu_body)].x * w.imu_offset;
  sdk::ImuReading imu;
  imu.angular_velocity = x.linear().transpose() * w.bodies[static_cast<std::size_t>(w.imu_body)].w;
  imu.linear_acceleration = x.linear().transpose() * (w.imu_acceleration - w.gravity);
  r.imu = imu;
  r.contacts.resize(w.contact_sensor_names.size());
  for (std::size_t i = 0; i < w.contact_sensor_names.size(); ++i)
    r.contacts[i].name = w.contact_sensor_names[i];
  for (const auto& p : w.points) {
    if (p.sensor < 0) continue;
    auto& c = r.contacts[static_cast<std::size_t>(p.sensor)];
    c.normal_force_n = p.fn;
    c.in_contact = p.fn > 0;
  }
  for (const auto& hand : hands_) {
    sdk::GripReading g;
    g.name = hand.grip_frame;
    g.holding = hand.held >= 0;
    // The finger presses with the servo's torque over its length.
    g.force_n = g.holding ? std::abs(w.joints[hand.gripper].effort) / 0.03 : 0;
    r.grips.push_back(g);
  }
  return r;
}

sdk::GroundTruth World::ground_truth() const {
  const auto& w = *impl_;
  sdk::GroundTruth g;
  g.time_s = time_;
  g.base = w.bodies[0].x;
  for (std::size_t o = 0; o < w.object_body.size(); ++o) {
    g.objects[scene_.objects[o].id] = w.bodies[static_cast<std::size_t>(w.object_body[o])].x;
  }
  for (const auto& s : scene_.statics) g.objects[s.id] = s.pose;
  return g;
}

Eigen::Vector3d World::robot_com() const {
  const auto& w = *impl_;
  Vector3d sum = Vector3d::Zero();
  double mass = 0;
  for (const auto& b : w.bodies) {
    if (!b.robot) continue;
    sum += b.mass * (b.x * b.com);
    mass += b.mass;
  }
  return sum / mass;
}

std::string World::held_object(std::size_t hand) const {
  const int o = hands_.at(hand).held;
  return o < 0 ? std::string() : scene_.objects[static_cast<std::size_t>(o)].id;
}

}  // namespace rhr::plugins::simbody
