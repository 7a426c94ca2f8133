// Stepping: commands and wrenches, then per step the servos, stops, wrenches and contacts
// linearised into one implicit velocity update, the solve, and grasp and release.
#include "world_internal.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace rhr::plugins::simbody {

using Eigen::Isometry3d;
using Eigen::Vector3d;

void World::Impl::refresh_moving_tree() {
  for (std::size_t k = 0; k < moving_solids.size(); ++k) {
    const Solid& s = solids[static_cast<std::size_t>(moving_solids[k])];
    moving_centres[k] = bodies[static_cast<std::size_t>(s.body)].x * s.shape.pose.translation();
    moving_reach[k] = s.reach;
  }
  moving_tree.build(moving_centres, moving_reach, kBroadPhaseMargin);
}

void World::Impl::clear_groups(bool ground) {
  // Slack on top of the points' own: the ball's bound and each point's position are
  // rounded differently, and a group is skipped only when no point could touch.
  constexpr double kSlack = kReachSlack + kBroadPhaseMargin;
  for (std::size_t g = 0; g < point_groups.size(); ++g) {
    const PointGroup& group = point_groups[g];
    const Body& owner = bodies[static_cast<std::size_t>(group.body)];
    const Eigen::Vector3d c = owner.x * group.centre;
    const double r = group.reach + kSlack;
    // The ground is at z = 0 or lower (a crater's floor): nothing below r touches it.
    bool clear = !ground || c.z() > r;
    if (clear) {
      found.clear();
      static_tree.query(c, r, found);
      clear = found.empty();
    }
    if (clear && !owner.robot && !moving_solids.empty()) {
      found.clear();
      moving_tree.query(c, r, found);
      for (const int e : found) {
        if (solids[static_cast<std::size_t>(moving_solids[static_cast<std::size_t>(e)])].body !=
            group.body) {
          clear = false;
          break;
        }
      }
    }
    group_clear[g] = clear ? 1 : 0;
  }
}

void World::Impl::contact_candidates(const Point& p, const Vector3d& pw, bool ground,
                                     bool exhaustive) {
  candidates.clear();
  if (ground) candidates.push_back(-2);
  const Body& owner = bodies[static_cast<std::size_t>(p.body)];
  if (exhaustive) {
    for (std::size_t s = 0; s < solids.size(); ++s) {
      const Solid& solid = solids[s];
      if (solid.body == p.body) continue;
      if (solid.body >= 0) {
        if (owner.robot) continue;  // robot points only meet the world
        if (bodies[static_cast<std::size_t>(solid.body)].hand) continue;
      }
      candidates.push_back(static_cast<int>(s));
    }
    return;
  }
  const double r = p.radius + kReachSlack + kBroadPhaseMargin;
  // Every body's solid precedes every static one in `solids`, so the two sorted runs
  // together are ascending.
  const auto append = [&](const std::vector<int>& entry_to_solid, bool skip_own) {
    const std::size_t first = candidates.size();
    for (const int e : found) {
      const int s = entry_to_solid[static_cast<std::size_t>(e)];
      if (skip_own && solids[static_cast<std::size_t>(s)].body == p.body) continue;
      candidates.push_back(s);
    }
    std::sort(candidates.begin() + static_cast<std::ptrdiff_t>(first), candidates.end());
  };
  if (!owner.robot && !moving_solids.empty()) {
    found.clear();
    moving_tree.query(pw, r, found);
    append(moving_solids, true);
  }
  found.clear();
  static_tree.query(pw, r, found);
  append(static_solids, false);
}

void World::Impl::form_islands(bool single) {
  const auto group_of_body = [&](int b) {
    const Body& body = bodies[static_cast<std::size_t>(b)];
    return body.robot ? 0 : 1 + body.object;
  };
  for (std::size_t g = 0; g < group_root.size(); ++g) group_root[g] = static_cast<int>(g);
  const auto find = [&](int g) {
    while (group_root[static_cast<std::size_t>(g)] != g) {
      const int up = group_root[static_cast<std::size_t>(group_root[static_cast<std::size_t>(g)])];
      group_root[static_cast<std::size_t>(g)] = up;
      g = up;
    }
    return g;
  };
  const auto unite = [&](int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) group_root[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  };
  if (single) {
    for (std::size_t g = 1; g < group_root.size(); ++g) unite(0, static_cast<int>(g));
  } else {
    for (const auto& c : implicit) {
      if (c.b_body < 0) continue;
      // A held object's rows are du = 0: a contact with it couples nothing.
      if (frozen_u[static_cast<std::size_t>(bodies[static_cast<std::size_t>(c.b_body)].u0)]) {
        continue;
      }
      unite(group_of_body(c.a_body), group_of_body(c.b_body));
    }
  }
  // Islands numbered by their first mobility; each lists its mobilities in ascending order,
  // so one island holding everything is the whole system as it is numbered.
  island_of_root.assign(group_root.size(), -1);
  island_count = 0;
  for (int u = 0; u < nu; ++u) {
    const int root = find(group_of_u[static_cast<std::size_t>(u)]);
    int& index = island_of_root[static_cast<std::size_t>(root)];
    if (index < 0) {
      index = static_cast<int>(island_count++);
      if (islands.size() < island_count) islands.emplace_back();
      islands[static_cast<std::size_t>(index)].u.clear();
    }
    auto& members = islands[static_cast<std::size_t>(index)].u;
    island_of_u[static_cast<std::size_t>(u)] = index;
    local_of_u[static_cast<std::size_t>(u)] = static_cast<int>(members.size());
    members.push_back(u);
  }
  for (std::size_t i = 0; i < island_count; ++i) {
    Island& island = islands[i];
    const auto n = static_cast<Eigen::Index>(island.u.size());
    island.sparse = !single && n > kDenseIslandMobilities;
    if (island.sparse) {
      island.entries.clear();
    } else {
      island.a.setZero(n, n);
    }
  }
}

void World::Impl::solve_islands() {
  for (std::size_t i = 0; i < island_count; ++i) {
    Island& island = islands[i];
    const auto n = static_cast<Eigen::Index>(island.u.size());
    island.rhs.resize(n);
    for (Eigen::Index k = 0; k < n; ++k) {
      const int u_index = island.u[static_cast<std::size_t>(k)];
      island.rhs[k] = rhs[u_index];
      if (frozen_u[static_cast<std::size_t>(u_index)]) {
        island.rhs[k] = 0;
        if (island.sparse) {
          island.entries.emplace_back(k, k, 1.0);
        } else {
          island.a(k, k) = 1;
        }
      }
    }
    if (island.sparse) {
      sparse_a.resize(n, n);
      sparse_a.setFromTriplets(island.entries.begin(), island.entries.end());
      sparse_ldlt.compute(sparse_a);
      if (sparse_ldlt.info() == Eigen::Success) {
        island.du = sparse_ldlt.solve(island.rhs);
      } else {
        island.du.setConstant(n, std::numeric_limits<double>::quiet_NaN());
      }
    } else {
      island.ldlt.compute(island.a);
      island.du = island.ldlt.solve(island.rhs);
    }
    for (Eigen::Index k = 0; k < n; ++k) du[island.u[static_cast<std::size_t>(k)]] = island.du[k];
  }
}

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
    if (c.modes[i] != joint.mode || clamped != joint.target) still_steps_ = 0;  // wakes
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
  still_steps_ = 0;
}

bool World::still() const {
  const Impl& w = *impl_;
  if (!(options_.rest_speed > 0) || !w.wrenches.empty()) return false;
  for (int i = 0; i < w.nu; ++i) {
    if (std::abs(w.u_new[i]) > options_.rest_speed || std::abs(w.du[i]) > w.rest_du) return false;
  }
  for (const auto& joint : w.joints) {
    if (joint.mode == sdk::JointMode::Position && joint.ref_q != joint.target) return false;
  }
  for (const auto& hand : hands_) {
    if (hand.held < 0 && hand.armed &&
        w.state.getQ()[w.joints[hand.gripper].q] < options_.grasp_close_rad) {
      return false;  // still looking for an object to hold
    }
  }
  return true;
}

void World::step(double h) {
  Impl& w = *impl_;
  if (h == 0) return;
  // At rest nothing moves and nothing acts on it that has changed: only time passes.
  const auto rest_after = static_cast<long>(std::ceil(options_.rest_after_s / h - 1e-9));
  resting_ =
      options_.rest_speed > 0 && still_steps_ >= std::max(1L, rest_after) && w.wrenches.empty();
  if (resting_) {
    for (const auto& joint : w.joints) {
      if (joint.mode == sdk::JointMode::Position && joint.ref_q != joint.target) resting_ = false;
    }
  }
  if (resting_) {
    time_ += h;
    ++rest_steps_;
    return;
  }
  ++revision_;
  w.rest_du = options_.rest_speed * h;
  const auto& q_now = w.state.getQ();
  const auto& u_now = w.state.getU();
  for (int i = 0; i < w.nu; ++i) w.u[i] = u_now[i];
  w.mobility_forces = 0;
  for (auto& f : w.body_forces) f = SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0));
  w.rhs.setZero();
  w.implicit.clear();
  w.joint_diag.assign(w.joints.size(), 0.0);

  // Gravity; a held object's weight hangs on the hand.
  std::vector<int> held_by(w.bodies.size(), -1);
  std::fill(w.frozen_u.begin(), w.frozen_u.end(), 0);
  for (const auto& hand : hands_) {
    if (hand.held >= 0) {
      const auto object =
          static_cast<std::size_t>(w.object_body[static_cast<std::size_t>(hand.held)]);
      held_by[object] = w.frames.at(hand.grasp_frame).body;
      // Held objects ride with the hand: their rows become du = 0, set after the step.
      const int u0 = w.bodies[object].u0;
      for (int i = u0; i < u0 + 6; ++i) w.frozen_u[static_cast<std::size_t>(i)] = 1;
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
    w.joint_diag[j] = h * c + h * h * k;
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
  // Coulomb cone. The broad phase lists each point's candidates; the test below is the
  // exact one, so the contacts are those a test of every solid would find.
  max_penetration_ = 0;
  if (!scene_.objects.empty() && !options_.exhaustive_contacts) w.refresh_moving_tree();
  if (!options_.exhaustive_contacts) w.clear_groups(scene_.ground.present);
  for (std::size_t k = 0; k < w.points.size(); ++k) {
    auto& p = w.points[k];
    p.fn = 0;
    const auto& owner = w.bodies[static_cast<std::size_t>(p.body)];
    if (held_by[static_cast<std::size_t>(p.body)] >= 0 ||
        (!options_.exhaustive_contacts &&
         w.group_clear[static_cast<std::size_t>(w.group_of_point[k])])) {
      p.active = false;
      continue;
    }
    const Vector3d pw = owner.x * p.p;
    double best = 0;
    int touching = -3;
    Vector3d normal = Vector3d::UnitZ();
    w.contact_candidates(p, pw, scene_.ground.present, options_.exhaustive_contacts);
    for (const int s : w.candidates) {
      Vector3d n;
      double d = 0;
      if (s == -2) {
        d = w.ground_distance(scene_, pw, n);
      } else {
        const auto& solid = w.solids[static_cast<std::size_t>(s)];
        const Isometry3d x =
            solid.body < 0 ? solid.shape.pose
                           : w.bodies[static_cast<std::size_t>(solid.body)].x * solid.shape.pose;
        if ((pw - x.translation()).norm() > solid.reach + p.radius + kReachSlack) continue;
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
    w.implicit.push_back({p.body, other, pc, k3, c3});
  }

  // f = applied - bias, by inverse dynamics at zero acceleration.
  w.matter.calcResidualForceIgnoringConstraints(w.state, w.mobility_forces, w.body_forces,
                                                w.zero_udot, w.residual);
  // The implicit system, island by island, its terms added in a fixed order: servos and
  // stops, contacts, the mass matrix, the bias.
  w.form_islands(options_.single_island);
  for (std::size_t j = 0; j < w.joints.size(); ++j) {
    w.add_a(w.joints[j].u, w.joints[j].u, w.joint_diag[j]);
  }
  // Contacts against the static world summed per body first; those between two bodies
  // one by one.
  w.begin_static_contacts();
  for (const auto& c : w.implicit) {
    if (c.b_body < 0) {
      w.add_static_contact(c.a_body, c.p, c.k3, c.c3, h);
    } else {
      w.add_implicit_point(c.a_body, c.b_body, c.p, c.k3, c.c3, h);
    }
  }
  w.end_static_contacts();
  w.add_mass_matrix();
  for (int r = 0; r < w.nu; ++r) w.rhs[r] -= h * w.residual[r];
  w.solve_islands();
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
  // Each free body's quaternion back to unit length. Simbody's normalizeQuaternions does
  // the same, but realizes the positions first, which cache_kinematics does again below.
  {
    SimTK::Vector& q = w.state.updQ();
    for (const auto& body : w.bodies) {
      if (!body.free) continue;
      const int k = body.q0;
      const double norm =
          std::sqrt(q[k] * q[k] + q[k + 1] * q[k + 1] + q[k + 2] * q[k + 2] + q[k + 3] * q[k + 3]);
      for (int i = 0; i < 4; ++i) q[k + i] /= norm;
    }
  }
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

  // Grasp and release. A closing hand looks for an object at every step until its fingers
  // have closed: the hand still settles (onto a table, say) while they close, so the first
  // step below grasp_close_rad may find the grasp point a few millimetres further off than
  // where the fingers end up. A finger stopped short of its target (on the table) is still
  // closing. Once they rest at their target without an object, the hand stays empty until
  // it opens again.
  for (auto& hand : hands_) {
    const auto& gj = w.joints[hand.gripper];
    const auto& gl = limits_[hand.gripper];
    const double g = w.state.getQ()[gj.q];
    const double g_rate = w.state.getU()[gj.u];
    const bool pushing = gj.mode == sdk::JointMode::Position &&
                         std::abs(std::clamp(gj.target, gl.lower, gl.upper) - g) > kGripperRestRad;
    if (hand.held >= 0 && g > options_.grasp_open_rad) {
      hand.held = -1;
      hand.armed = true;
    } else if (hand.held < 0 && g > options_.grasp_open_rad) {
      hand.armed = true;
    } else if (hand.held < 0 && hand.armed && g < options_.grasp_close_rad) {
      if (!pushing && std::abs(g_rate) < kGripperRestRadPerS) hand.armed = false;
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
  still_steps_ = still() ? still_steps_ + 1 : 0;
}

double World::mass_matrix_deviation() {
  Impl& w = *impl_;
  std::fill(w.frozen_u.begin(), w.frozen_u.end(), 0);
  w.form_islands(true);
  w.add_mass_matrix();
  SimTK::Matrix m;
  w.matter.calcM(w.state, m);
  double worst = 0, scale = 0;
  for (int r = 0; r < w.nu; ++r) {
    for (int c = 0; c < w.nu; ++c) {
      worst = std::max(worst, std::abs(w.islands[0].a(r, c) - m(r, c)));
      scale = std::max(scale, std::abs(m(r, c)));
    }
  }
  return worst / scale;
}

double World::dynamics_floor_seconds(int calls) {
  Impl& w = *impl_;
  w.mobility_forces = 0;
  for (auto& f : w.body_forces) f = SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0));
  SimTK::Matrix m_simtk;
  Eigen::MatrixXd a(w.nu, w.nu);
  double sink = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < calls; ++i) {
    w.matter.calcResidualForceIgnoringConstraints(w.state, w.mobility_forces, w.body_forces,
                                                  w.zero_udot, w.residual);
    w.matter.calcM(w.state, m_simtk);
    for (int r = 0; r < w.nu; ++r) {
      for (int c = 0; c < w.nu; ++c) a(r, c) = m_simtk(r, c);
      w.rhs[r] = w.residual[r];
    }
    w.du = a.ldlt().solve(w.rhs);
    sink += w.du[0];
  }
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  volatile double keep = sink;  // the solves must not be optimised away
  (void)keep;
  return t / calls;
}

}  // namespace rhr::plugins::simbody
