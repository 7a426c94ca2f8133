// Stepping: commands and wrenches, then per step the servos, stops, wrenches and contacts
// linearised into one implicit velocity update, the solve, and grasp and release.
#include "world_internal.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rhr::plugins::simbody {

using Eigen::Isometry3d;
using Eigen::Vector3d;

sdk::CommandReport World::command(const sdk::JointCommand& c) {
  if (c.modes.size() != c.joints.size() ||
      static_cast<std::size_t>(c.values.size()) != c.joints.size()) {
    throw std::invalid_argument("joint command: " + std::to_string(c.joints.size()) + " joints, " +
                                std::to_string(c.modes.size()) + " modes and " +
                                std::to_string(c.values.size()) + " values; they must be equal");
  }
  for (std::size_t i = 0; i < c.joints.size(); ++i) {
    if (c.joints[i] >= joint_names_.size()) {
      throw std::out_of_range("joint command: joint index " + std::to_string(c.joints[i]) +
                              " out of range (the robot has " +
                              std::to_string(joint_names_.size()) + " joints)");
    }
    const double v = c.values[static_cast<Eigen::Index>(i)];
    if (c.modes[i] != sdk::JointMode::Passive && !std::isfinite(v)) {
      throw std::invalid_argument("joint command: value for '" + joint_names_[c.joints[i]] +
                                  "' is not finite");
    }
  }
  sdk::CommandReport report;
  for (std::size_t i = 0; i < c.joints.size(); ++i) {
    const std::size_t j = c.joints[i];
    auto& joint = impl_->joints[j];
    const auto& l = limits_[j];
    double v = c.values[static_cast<Eigen::Index>(i)];
    double clamped = v;
    switch (c.modes[i]) {
      case sdk::JointMode::Position:
        clamped = std::clamp(v, l.lower, l.upper);
        break;
      case sdk::JointMode::Velocity:
        clamped = std::clamp(v, -l.velocity, l.velocity);
        break;
      case sdk::JointMode::Torque:
        clamped = std::clamp(v, -l.effort, l.effort);
        break;
      case sdk::JointMode::Passive:
        clamped = 0;
        v = 0;
        break;
    }
    if (clamped != v) report.clamped.push_back(j);
    // A servo taking over starts from where the joint is, so nothing jumps.
    if (c.modes[i] == sdk::JointMode::Position && joint.mode != sdk::JointMode::Position) {
      joint.ref_q = impl_->state.getQ()[joint.q];
      joint.ref_u = 0;
    }
    joint.mode = c.modes[i];
    joint.target = clamped;
  }
  return report;
}

void World::apply_wrench(const sdk::ExternalWrench& wrench) {
  const auto it = impl_->frames.find(wrench.link);
  if (it == impl_->frames.end()) {
    throw std::out_of_range("external wrench: no link '" + wrench.link + "' in the robot");
  }
  if (!wrench.wrench.force.allFinite() || !wrench.wrench.torque.allFinite() ||
      !wrench.point.allFinite() || !std::isfinite(wrench.duration_s) || wrench.duration_s < 0) {
    throw std::invalid_argument("external wrench on '" + wrench.link +
                                "': force, torque, point and duration must be finite, duration "
                                ">= 0");
  }
  Impl::Wrench w;
  w.body = it->second.body;
  w.point = it->second.offset * wrench.point;
  w.wrench = wrench.wrench;
  w.remaining = wrench.duration_s;
  w.once = wrench.duration_s == 0;
  impl_->wrenches.push_back(w);
}

void World::step(double h) {
  Impl& w = *impl_;
  if (h == 0) return;
  const auto& q_now = w.state.getQ();
  const auto& u_now = w.state.getU();
  for (int i = 0; i < w.nu; ++i) w.u[i] = u_now[i];
  w.mobility_forces = 0;
  for (auto& f : w.body_forces) f = SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0));
  w.a.setZero();
  w.rhs.setZero();

  // Gravity; a held object's weight hangs on the hand.
  std::vector<int> held_by(w.bodies.size(), -1);
  for (const auto& hand : hands_) {
    if (hand.held >= 0) {
      held_by[static_cast<std::size_t>(w.object_body[static_cast<std::size_t>(hand.held)])] =
          w.frames.at(hand.grasp_frame).body;
    }
  }
  for (std::size_t b = 0; b < w.bodies.size(); ++b) {
    const auto& body = w.bodies[b];
    const int carrier = held_by[b] >= 0 ? held_by[b] : static_cast<int>(b);
    w.add_force(carrier, body.x * body.com, body.mass * w.gravity);
  }

  // Servos, stops and friction: diagonal terms.
  for (std::size_t j = 0; j < w.joints.size(); ++j) {
    auto& joint = w.joints[j];
    const auto& l = limits_[j];
    const double q = q_now[joint.q];
    const double u = u_now[joint.u];
    double tau = 0, k = 0, c = 0;
    switch (joint.mode) {
      case sdk::JointMode::Position: {
        const double speed = l.velocity * options_.speed_scale;
        joint.ref_u = std::clamp((joint.target - joint.ref_q) / h, -speed, speed);
        joint.ref_q += joint.ref_u * h;
        tau = joint.kp * (joint.ref_q - q) + joint.kd * (joint.ref_u - u);
        k = joint.kp;
        c = joint.kd;
        break;
      }
      case sdk::JointMode::Velocity:
        tau = joint.kv * (joint.target - u);
        c = joint.kv;
        break;
      case sdk::JointMode::Torque:
        tau = joint.target;
        break;
      case sdk::JointMode::Passive: {
        const double v_eps = 0.01;
        const double slope = options_.passive_coulomb / v_eps;
        tau = -options_.passive_viscous * u -
              std::clamp(slope * u, -options_.passive_coulomb, options_.passive_coulomb);
        c = options_.passive_viscous + (std::abs(slope * u) < options_.passive_coulomb ? slope : 0);
        break;
      }
    }
    if (std::abs(tau) > l.effort) {
      tau = std::copysign(l.effort, tau);
      k = c = 0;
      if (joint.mode == sdk::JointMode::Passive) c = options_.passive_viscous;
    }
    joint.effort = tau;
    // Stops: a stiff spring-damper beyond each limit.
    const double ks = l.effort / 0.002, cs = ks * 0.01;
    double over = 0;
    if (q > l.upper) over = q - l.upper;
    if (q < l.lower) over = q - l.lower;
    if (over != 0) {
      tau += -ks * over - cs * u;
      k += ks;
      c += cs;
    }
    w.mobility_forces[joint.u] += tau;
    w.a(joint.u, joint.u) += h * c + h * h * k;
    w.rhs[joint.u] -= h * h * k * u;
  }

  // External wrenches.
  for (auto& wr : w.wrenches) {
    const auto& body = w.bodies[static_cast<std::size_t>(wr.body)];
    const Vector3d p = body.x * wr.point;
    w.add_force(wr.body, p, wr.wrench.force);
    w.body_forces[body.mb.getMobilizedBodyIndex()][0] += to_simtk(wr.wrench.torque);
  }

  // Contacts: penalty normal force, friction by an anchored spring that slips beyond the
  // Coulomb cone.
  max_penetration_ = 0;
  for (auto& p : w.points) {
    p.fn = 0;
    const auto& owner = w.bodies[static_cast<std::size_t>(p.body)];
    if (held_by[static_cast<std::size_t>(p.body)] >= 0) {
      p.active = false;
      continue;
    }
    const Vector3d pw = owner.x * p.p;
    double best = 0;
    int touching = -3;
    Vector3d normal = Vector3d::UnitZ();
    for (const int s : p.solids) {
      Vector3d n;
      double d = 0;
      if (s == -2) {
        d = w.ground_distance(scene_, pw, n);
      } else {
        const auto& solid = w.solids[static_cast<std::size_t>(s)];
        const Isometry3d x =
            solid.body < 0 ? solid.shape.pose
                           : w.bodies[static_cast<std::size_t>(solid.body)].x * solid.shape.pose;
        if ((pw - x.translation()).norm() > solid.reach + p.radius + 1e-3) continue;
        d = signed_distance(solid.shape, x, pw, n);
      }
      const double pen = p.radius - d;
      if (pen > best) {
        best = pen;
        touching = s;
        normal = n;
      }
    }
    if (touching == -3) {
      p.active = false;
      continue;
    }
    max_penetration_ = std::max(max_penetration_, best);
    const int other = touching >= 0 ? w.solids[static_cast<std::size_t>(touching)].body : -1;
    const Isometry3d other_x =
        other >= 0 ? w.bodies[static_cast<std::size_t>(other)].x : Isometry3d::Identity();
    const Vector3d pc = pw - p.radius * normal;  // contact point on the surface
    Vector3d v = w.point_velocity(p.body, pc);
    if (other >= 0) v -= w.point_velocity(other, pc);
    const double vn = v.dot(normal);
    // Hunt-Crossley: damping grows with penetration, so a touching point feels no jolt.
    const double fn = owner.k * best * (1 - options_.contact_dissipation * vn);
    if (fn <= 0) {
      p.active = false;
      continue;
    }
    if (!p.active || p.touching != touching) p.anchor = other_x.inverse() * pc;
    p.active = true;
    p.touching = touching;
    const double mu = std::sqrt(
        owner.friction * (touching == -2 ? scene_.ground.friction
                                         : w.solids[static_cast<std::size_t>(touching)].friction));
    const Eigen::Matrix3d nn = normal * normal.transpose();
    const Eigen::Matrix3d tt = Eigen::Matrix3d::Identity() - nn;
    const Vector3d s = tt * (pc - other_x * p.anchor);
    const Vector3d vt = tt * v;
    Vector3d ft = -owner.k * s - owner.c * vt;
    Eigen::Matrix3d k3 = owner.k * (1 - options_.contact_dissipation * vn) * nn;
    Eigen::Matrix3d c3 = owner.k * best * options_.contact_dissipation * nn;
    if (ft.norm() > mu * fn) {
      ft *= mu * fn / ft.norm();
      p.anchor = other_x.inverse() * (pc + tt * ft / owner.k);
    } else {
      k3 += owner.k * tt;
      c3 += owner.c * tt;
    }
    p.fn = fn;
    const Vector3d f = fn * normal + ft;
    w.add_force(p.body, pc, f);
    if (other >= 0) w.add_force(other, pc, -f);
    w.add_implicit_point(p.body, other, pc, k3, c3, h);
  }

  // f = applied - bias, by inverse dynamics at zero acceleration.
  w.matter.calcResidualForceIgnoringConstraints(w.state, w.mobility_forces, w.body_forces,
                                                w.zero_udot, w.residual);
  w.add_mass_matrix();
  for (int r = 0; r < w.nu; ++r) w.rhs[r] -= h * w.residual[r];
  // Held objects ride with the hand: their rows are replaced by du = 0 and set below.
  for (const auto& hand : hands_) {
    if (hand.held < 0) continue;
    const auto& mb =
        w.bodies[static_cast<std::size_t>(w.object_body[static_cast<std::size_t>(hand.held)])].mb;
    const int u0 = mb.getFirstUIndex(w.state);
    for (int i = u0; i < u0 + 6; ++i) {
      w.a.row(i).setZero();
      w.a.col(i).setZero();
      w.a(i, i) = 1;
      w.rhs[i] = 0;
    }
  }
  w.du = w.a.ldlt().solve(w.rhs);
  if (!w.du.allFinite()) {
    throw std::runtime_error("simbody plant: the step at t=" + std::to_string(time_) +
                             " s diverged (non-finite velocities); nothing was applied");
  }
  const Vector3d imu_v0 = w.point_velocity(
      w.imu_body, w.bodies[static_cast<std::size_t>(w.imu_body)].x * w.imu_offset.translation());

  w.u_new.resize(w.nu);
  for (int i = 0; i < w.nu; ++i) w.u_new[i] = w.u[i] + w.du[i];
  w.state.updU() = w.u_new;
  w.matter.multiplyByN(w.state, false, w.u_new, w.qdot);
  w.state.updQ() += h * w.qdot;
  w.matter.normalizeQuaternions(w.state);
  time_ += h;
  w.state.updTime() = time_;

  // Held objects: exactly where the hand carries them.
  for (auto& hand : hands_) {
    if (hand.held < 0) continue;
    w.system.realize(w.state, SimTK::Stage::Velocity);
    const auto& frame = w.frames.at(hand.grasp_frame);
    const auto& hand_mb = w.bodies[static_cast<std::size_t>(frame.body)].mb;
    const Isometry3d xh = to_eigen(hand_mb.getBodyTransform(w.state));
    const auto vh = hand_mb.getBodyVelocity(w.state);
    const Isometry3d xo = xh * frame.offset * hand.held_offset;
    const auto& obj =
        w.bodies[static_cast<std::size_t>(w.object_body[static_cast<std::size_t>(hand.held)])].mb;
    obj.setQToFitTransform(w.state, to_simtk(xo));
    const Vector3d wv = to_eigen(vh[0]);
    const Vector3d vo = to_eigen(vh[1]) + wv.cross(xo.translation() - xh.translation());
    obj.setUToFitVelocity(w.state, SimTK::SpatialVec(to_simtk(wv), to_simtk(vo)));
  }
  w.cache_kinematics();
  if (w.visualizer && time_ - w.last_frame >= 1.0 / 30) {
    w.visualizer->report(w.state);
    w.last_frame = time_;
  }
  const Vector3d imu_v1 = w.point_velocity(
      w.imu_body, w.bodies[static_cast<std::size_t>(w.imu_body)].x * w.imu_offset.translation());
  w.imu_acceleration = (imu_v1 - imu_v0) / h;

  // Wrenches that were for one step, or whose time is up, end.
  for (auto& wr : w.wrenches) wr.remaining -= h;
  w.wrenches.erase(std::remove_if(w.wrenches.begin(), w.wrenches.end(),
                                  [](const auto& wr) { return wr.once || wr.remaining <= 1e-12; }),
                   w.wrenches.end());

  // Grasp and release.
  for (auto& hand : hands_) {
    const double g = w.state.getQ()[w.joints[hand.gripper].q];
    if (hand.held >= 0 && g > options_.grasp_open_rad) {
      hand.held = -1;
      hand.armed = true;
    } else if (hand.held < 0 && g > options_.grasp_open_rad) {
      hand.armed = true;
    } else if (hand.held < 0 && hand.armed && g < options_.grasp_close_rad) {
      hand.armed = false;
      const Isometry3d xg = frame_pose(hand.grasp_frame);
      double best = options_.grasp_margin_m;
      for (std::size_t o = 0; o < w.object_body.size(); ++o) {
        const bool taken = std::any_of(hands_.begin(), hands_.end(), [&](const Hand& other) {
          return other.held == static_cast<int>(o);
        });
        if (taken) continue;
        const auto& body = w.bodies[static_cast<std::size_t>(w.object_body[o])];
        for (const auto& part : scene_.objects[o].parts) {
          Vector3d n;
          const double d = signed_distance(part, body.x * part.pose, xg.translation(), n);
          if (d < best) {
            best = d;
            hand.held = static_cast<int>(o);
          }
        }
      }
      if (hand.held >= 0) {
        hand.held_offset =
            xg.inverse() *
            w.bodies[static_cast<std::size_t>(w.object_body[static_cast<std::size_t>(hand.held)])]
                .x;
      }
    }
  }
}

double World::dynamics_floor_seconds(int calls) {
  Impl& w = *impl_;
  w.mobility_forces = 0;
  for (auto& f : w.body_forces) f = SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0));
  double sink = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < calls; ++i) {
    w.matter.calcResidualForceIgnoringConstraints(w.state, w.mobility_forces, w.body_forces,
                                                  w.zero_udot, w.residual);
    w.matter.calcM(w.state, w.m_simtk);
    for (int r = 0; r < w.nu; ++r) {
      for (int c = 0; c < w.nu; ++c) w.a(r, c) = w.m_simtk(r, c);
      w.rhs[r] = w.residual[r];
    }
    w.du = w.a.ldlt().solve(w.rhs);
    sink += w.du[0];
  }
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  volatile double keep = sink;  // the solves must not be optimised away
  (void)keep;
  return t / calls;
}

}  // namespace rhr::plugins::simbody
