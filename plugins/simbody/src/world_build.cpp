// Building the world: the URDF's links and joints and the scene's objects become Simbody
// bodies, with their solids, contact points, hands and sensors, and the robot is placed
// on the ground.
#include "world_internal.hpp"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "rhr/sdk/kinematics.hpp"

namespace rhr::plugins::simbody {

using Eigen::Isometry3d;
using Eigen::Vector3d;

World::World(const std::string& urdf_text, const std::string& source, Scene scene,
             WorldOptions options, const Eigen::VectorXd& q0)
    : impl_(std::make_unique<Impl>()), scene_(std::move(scene)), options_(std::move(options)) {
  Impl& w = *impl_;
  const auto model = sdk::RobotModel::from_urdf_string(urdf_text, source);
  joint_names_ = model.joint_names();
  limits_ = model.joint_limits();
  const auto parsed = urdf::parseURDF(urdf_text);
  if (!parsed) throw ModelError(source + ": the URDF does not parse");
  w.gravity = scene_.gravity;

  // Every link becomes a body unless a fixed joint merges it into its parent.
  std::map<std::string, int> link_body;
  std::vector<urdf::LinkConstSharedPtr> order;
  std::vector<urdf::LinkConstSharedPtr> stack{parsed->getRoot()};
  while (!stack.empty()) {
    auto link = stack.back();
    stack.pop_back();
    order.push_back(link);
    auto children = link->child_links;
    std::sort(children.begin(), children.end(),
              [](const auto& x, const auto& y) { return x->name > y->name; });
    for (const auto& c : children) stack.push_back(c);
  }
  const auto inertia_of = [&](const urdf::Link& link, double& mass, Vector3d& com,
                              Eigen::Matrix3d& inertia_origin) {
    const auto& in = link.inertial;
    if (!in) {
      mass = 0;
      com.setZero();
      inertia_origin.setZero();
      return;
    }
    mass = in->mass;
    const Isometry3d x = urdf_pose(in->origin);
    com = x.translation();
    Eigen::Matrix3d ic;
    ic << in->ixx, in->ixy, in->ixz, in->ixy, in->iyy, in->iyz, in->ixz, in->iyz, in->izz;
    const std::string where = source + ": link '" + link.name + "'";
    if (!std::isfinite(mass) || mass < 0) throw ModelError(where + ": mass must be >= 0");
    if (!ic.allFinite()) throw ModelError(where + ": inertia is not finite");
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(ic);
    const auto ev = eig.eigenvalues();
    if (mass > 0 && (ev.minCoeff() <= 0 || ev[0] + ev[1] < ev[2] * (1 - 1e-9))) {
      throw ModelError(where +
                       ": inertia is not physical (positive definite, triangle "
                       "inequality)");
    }
    const Eigen::Matrix3d ir = x.linear() * ic * x.linear().transpose();
    inertia_origin =
        ir + mass * (com.squaredNorm() * Eigen::Matrix3d::Identity() - com * com.transpose());
  };

  const auto body_of = [&](const std::string& link) { return link_body.at(link); };
  for (const auto& link : order) {
    const auto& joint = link->parent_joint;
    const bool fixed = joint && joint->type == urdf::Joint::FIXED;
    double mass = 0;
    Vector3d com;
    Eigen::Matrix3d io;
    inertia_of(*link, mass, com, io);
    if (fixed) {
      const int b = body_of(joint->parent_link_name);
      const Isometry3d off = w.frames.at(joint->parent_link_name).offset *
                             urdf_pose(joint->parent_to_joint_origin_transform);
      w.frames[link->name] = Impl::Frame{b, off};
      link_body[link->name] = b;
      if (mass > 0) {
        throw ModelError(source + ": link '" + link->name +
                         "' has mass but hangs on fixed joint '" + joint->name +
                         "'; merge it into its parent link");
      }
      continue;
    }
    const std::string where = source +
                              (joint ? ": joint '" + joint->name + "'" : std::string(": root")) +
                              ": link '" + link->name + "'";
    if (!link->inertial) throw ModelError(where + " has no <inertial>; a moving body needs mass");
    if (!(mass > 0)) throw ModelError(where + " is massless; a moving body needs mass");
    SimTK::Mat33 im;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) im(r, c) = io(r, c);
    }
    SimTK::Body::Rigid rigid(SimTK::MassProperties(mass, to_simtk(com), SimTK::Inertia(im)));
    Impl::Body body;
    body.name = link->name;
    body.mass = mass;
    body.com = com;
    body.inertia_com =
        io - mass * (com.squaredNorm() * Eigen::Matrix3d::Identity() - com * com.transpose());
    body.friction = options_.robot_friction;
    body.k = options_.contact_stiffness;
    body.c = options_.contact_damping;
    if (!joint) {
      body.free = true;
      body.mb = SimTK::MobilizedBody::Free(w.matter.Ground(), SimTK::Transform(), rigid,
                                           SimTK::Transform());
    } else {
      if (joint->type != urdf::Joint::REVOLUTE && joint->type != urdf::Joint::CONTINUOUS) {
        throw ModelError(source + ": joint '" + joint->name +
                         "': only revolute, continuous and fixed joints are simulated");
      }
      const Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
      if (!(axis.norm() > 0.5)) throw ModelError(source + ": joint '" + joint->name + "': no axis");
      // A Pin turns about the z axis of its frames: rotate z onto the URDF axis.
      Isometry3d align = Isometry3d::Identity();
      align.linear() = Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), axis.normalized())
                           .toRotationMatrix();
      const auto& parent_frame = w.frames.at(joint->parent_link_name);
      const Isometry3d x_pf =
          parent_frame.offset * urdf_pose(joint->parent_to_joint_origin_transform) * align;
      auto& parent_mb = w.bodies[static_cast<std::size_t>(parent_frame.body)].mb;
      body.parent = parent_frame.body;
      body.axis_local = axis.normalized();
      body.mb = SimTK::MobilizedBody::Pin(parent_mb, to_simtk(x_pf), rigid, to_simtk(align));
    }
    const int index = static_cast<int>(w.bodies.size());
    link_body[link->name] = index;
    w.frames[link->name] = Impl::Frame{index, Isometry3d::Identity()};
    for (const auto& col : link->collision_array) {
      if (!col || !col->geometry) continue;
      Impl::Solid s;
      s.body = index;
      s.shape = shape_from_urdf(*col->geometry, col->origin, where);
      s.friction = options_.robot_friction;
      s.reach = s.shape.bounding_radius();
      w.solids.push_back(s);
    }
    for (const auto& vis : link->visual_array) {
      if (!vis || !vis->geometry) continue;
      Drawable d;
      d.body = index;
      d.shape = shape_from_urdf(*vis->geometry, vis->origin, where);
      d.shape.colour = Colour{150, 150, 150};
      if (vis->material) {
        const auto& c = vis->material->color;
        if (c.r + c.g + c.b > 0) {
          d.shape.colour =
              Colour{static_cast<std::uint8_t>(255 * c.b), static_cast<std::uint8_t>(255 * c.g),
                     static_cast<std::uint8_t>(255 * c.r)};
        }
      }
      drawables_.push_back(d);
      decorate(body.mb, d.shape);
    }
    w.bodies.push_back(std::move(body));
  }

  // Joints in the SDK's order.
  std::map<std::string, std::string> joint_child;
  for (const auto& [name, j] : parsed->joints_) joint_child[name] = j->child_link_name;
  const int robot_bodies = static_cast<int>(w.bodies.size());

  // Scene objects: one free body each.
  for (std::size_t i = 0; i < scene_.objects.size(); ++i) {
    const auto& o = scene_.objects[i];
    double volume = 0;
    for (const auto& p : o.parts) volume += p.volume();
    Vector3d com = Vector3d::Zero();
    for (const auto& p : o.parts) com += p.volume() / volume * p.pose.translation();
    Eigen::Matrix3d io = Eigen::Matrix3d::Zero();
    for (const auto& p : o.parts) {
      const double m = o.mass * p.volume() / volume;
      const Vector3d r = p.pose.translation();
      io += m * (p.pose.linear() * unit_inertia(p) * p.pose.linear().transpose()) +
            m * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
    }
    SimTK::Mat33 im;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) im(r, c) = io(r, c);
    }
    SimTK::Body::Rigid rigid(SimTK::MassProperties(o.mass, to_simtk(com), SimTK::Inertia(im)));
    Impl::Body body;
    body.name = o.id;
    body.mass = o.mass;
    body.com = com;
    body.inertia_com =
        io - o.mass * (com.squaredNorm() * Eigen::Matrix3d::Identity() - com * com.transpose());
    body.robot = false;
    body.object = static_cast<int>(i);
    body.friction = o.friction;
    body.k = options_.object_stiffness_per_kg * o.mass;
    body.c = options_.object_damping_per_kg * o.mass;
    body.free = true;
    body.mb = SimTK::MobilizedBody::Free(w.matter.Ground(), SimTK::Transform(), rigid,
                                         SimTK::Transform());
    const int index = static_cast<int>(w.bodies.size());
    w.object_body.push_back(index);
    for (const auto& p : o.parts) {
      Impl::Solid s;
      s.body = index;
      s.shape = p;
      s.friction = o.friction;
      s.reach = p.bounding_radius();
      w.solids.push_back(s);
      drawables_.push_back(Drawable{index, p});
      decorate(body.mb, p);
    }
    w.bodies.push_back(std::move(body));
  }
  for (const auto& o : scene_.statics) {
    for (const auto& p : o.parts) {
      Impl::Solid s;
      s.body = -1;
      s.shape = p;
      s.shape.pose = o.pose * p.pose;
      s.friction = o.friction;
      s.reach = p.half.norm() + (s.shape.type == ShapeType::Cylinder ? p.half.x() : 0);
      w.solids.push_back(s);
      drawables_.push_back(Drawable{-1, s.shape});
    }
  }

  w.system.realizeTopology();
  w.state = w.system.getDefaultState();
  w.nu = w.state.getNU();
  for (auto& b : w.bodies) {
    b.u0 = b.mb.getFirstUIndex(w.state);
    b.q0 = b.mb.getFirstQIndex(w.state);
    if (b.free && b.mb.getNumQ(w.state) != 7) {
      throw ModelError(source + ": body '" + b.name + "': a free body without a quaternion");
    }
  }
  // Each mobility's body and island group: the robot's tree is one group, each object one.
  w.body_of_u.assign(static_cast<std::size_t>(w.nu), 0);
  w.group_of_u.assign(static_cast<std::size_t>(w.nu), 0);
  for (std::size_t b = 0; b < w.bodies.size(); ++b) {
    const auto& body = w.bodies[b];
    const int n = body.free ? 6 : 1;
    for (int i = body.u0; i < body.u0 + n; ++i) {
      w.body_of_u[static_cast<std::size_t>(i)] = static_cast<int>(b);
      w.group_of_u[static_cast<std::size_t>(i)] = body.robot ? 0 : 1 + body.object;
    }
  }

  for (std::size_t j = 0; j < joint_names_.size(); ++j) {
    Impl::Joint joint;
    joint.body = link_body.at(joint_child.at(joint_names_[j]));
    const auto& mb = w.bodies[static_cast<std::size_t>(joint.body)].mb;
    joint.q = mb.getFirstQIndex(w.state);
    joint.u = mb.getFirstUIndex(w.state);
    const auto& l = limits_[j];
    joint.kp = l.effort / options_.servo_saturation_rad;
    joint.kd = joint.kp * options_.servo_damping_s;
    joint.kv = 10 * joint.kd;
    w.joints.push_back(joint);
  }

  // Hands, sensors and cameras refer to frames; all must exist.
  const auto frame = [&](const std::string& name, const char* what) -> const Impl::Frame& {
    const auto it = w.frames.find(name);
    if (it == w.frames.end()) {
      throw ModelError(source + ": no link or frame '" + name + "' for the " + what);
    }
    return it->second;
  };
  if (options_.grasp_frames.size() != options_.gripper_joints.size() ||
      options_.grasp_frames.size() != options_.grip_frames.size()) {
    throw ModelError("grasp_frames, gripper_joints and grip_frames must have equal lengths");
  }
  for (std::size_t h = 0; h < options_.grasp_frames.size(); ++h) {
    Hand hand;
    hand.grasp_frame = options_.grasp_frames[h];
    hand.gripper_joint = options_.gripper_joints[h];
    hand.grip_frame = options_.grip_frames[h];
    const int body = frame(hand.grasp_frame, "grasp point").body;
    frame(hand.grip_frame, "grip sensor");
    const auto it = std::find(joint_names_.begin(), joint_names_.end(), hand.gripper_joint);
    if (it == joint_names_.end()) {
      throw ModelError(source + ": no joint '" + hand.gripper_joint + "' for a gripper");
    }
    hand.gripper = static_cast<std::size_t>(it - joint_names_.begin());
    w.bodies[static_cast<std::size_t>(body)].hand = true;
    w.bodies[static_cast<std::size_t>(w.joints[hand.gripper].body)].hand = true;
    hands_.push_back(hand);
  }
  for (const auto& c : options_.camera_frames) frame(c, "camera");
  if (w.frames.count("imu_link")) {
    w.imu_body = w.frames["imu_link"].body;
    w.imu_offset = w.frames["imu_link"].offset;
  }

  // Contact points: the corners of every collision solid of the robot and the objects,
  // plus the named contact switches.
  for (const auto& name : options_.contact_frames) {
    const auto& f = frame(name, "contact switch");
    Impl::Point p;
    p.body = f.body;
    p.p = f.offset.translation();
    p.sensor = static_cast<int>(w.contact_sensor_names.size());
    w.contact_sensor_names.push_back(name);
    w.points.push_back(p);
  }
  std::vector<std::pair<Vector3d, double>> corners;
  std::vector<std::vector<std::size_t>> points_of_body(w.bodies.size());
  for (std::size_t i = 0; i < w.points.size(); ++i) {
    points_of_body[static_cast<std::size_t>(w.points[i].body)].push_back(i);
  }
  for (const auto& s : w.solids) {
    if (s.body < 0) continue;
    corners.clear();
    contact_points(s.shape, corners);
    auto& mine = points_of_body[static_cast<std::size_t>(s.body)];
    for (const auto& [pos, radius] : corners) {
      const bool duplicate = std::any_of(mine.begin(), mine.end(), [&](std::size_t q) {
        return (w.points[q].p - pos).norm() < 1e-6;
      });
      if (duplicate) continue;
      Impl::Point p;
      p.body = s.body;
      p.p = pos;
      p.radius = radius;
      mine.push_back(w.points.size());
      w.points.push_back(p);
    }
  }
  // Each body's points in one ball, around their middle.
  w.group_of_point.assign(w.points.size(), -1);
  for (std::size_t b = 0; b < w.bodies.size(); ++b) {
    const auto& mine = points_of_body[b];
    if (mine.empty()) continue;
    Impl::PointGroup g;
    g.body = static_cast<int>(b);
    Eigen::AlignedBox3d span;
    for (std::size_t q : mine) span.extend(w.points[q].p);
    g.centre = span.center();
    for (std::size_t q : mine) {
      g.reach = std::max(g.reach, (w.points[q].p - g.centre).norm() + w.points[q].radius);
      w.group_of_point[q] = static_cast<int>(w.point_groups.size());
    }
    w.point_groups.push_back(g);
  }
  w.group_clear.assign(w.point_groups.size(), 0);
  // The broad phase: static solids in a tree built once; the solids an object's point may
  // touch (any body's but the hands', which must close around objects) in a tree rebuilt
  // each step. Robot points only meet the world.
  {
    // Static solids by their tight boxes: a cliff 14 m long has a bounding sphere that
    // holds the whole corridor, its box only what is near it.
    std::vector<Vector3d> centres;
    std::vector<Eigen::AlignedBox3d> boxes;
    for (std::size_t s = 0; s < w.solids.size(); ++s) {
      const auto& solid = w.solids[s];
      if (solid.body < 0) {
        w.static_solids.push_back(static_cast<int>(s));
        centres.push_back(solid.shape.pose.translation());
        boxes.push_back(world_bounds(solid.shape, solid.shape.pose));
      } else if (!w.bodies[static_cast<std::size_t>(solid.body)].hand) {
        w.moving_solids.push_back(static_cast<int>(s));
      }
    }
    w.static_tree.build_boxes(boxes, centres, kBroadPhaseMargin);
    w.moving_centres.resize(w.moving_solids.size());
    w.moving_reach.resize(w.moving_solids.size());
  }

  // Initial posture and placement.
  Eigen::VectorXd q =
      q0.size() == static_cast<Eigen::Index>(joint_names_.size())
          ? model.clamp(q0)
          : model.clamp(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(joint_names_.size())));
  for (std::size_t j = 0; j < w.joints.size(); ++j) {
    auto& joint = w.joints[j];
    w.state.updQ()[joint.q] = q[static_cast<Eigen::Index>(j)];
    joint.target = joint.ref_q = q[static_cast<Eigen::Index>(j)];
  }
  for (std::size_t i = 0; i < scene_.objects.size(); ++i) {
    w.bodies[static_cast<std::size_t>(w.object_body[i])].mb.setQToFitTransform(
        w.state, to_simtk(scene_.objects[i].pose));
  }
  w.system.realize(w.state, SimTK::Stage::Position);
  double lowest = 1e9;
  for (const auto& p : w.points) {
    if (p.body >= robot_bodies) continue;
    const Isometry3d x =
        to_eigen(w.bodies[static_cast<std::size_t>(p.body)].mb.getBodyTransform(w.state));
    lowest = std::min(lowest, (x * p.p).z() - p.radius);
  }
  Isometry3d base = Isometry3d::Identity();
  base.linear() = Eigen::AngleAxisd(scene_.robot_yaw, Vector3d::UnitZ()).toRotationMatrix();
  base.translation() = Vector3d(scene_.robot_xy.x(), scene_.robot_xy.y(), -lowest);
  w.bodies[0].mb.setQToFitTransform(w.state, to_simtk(base));

  w.mobility_forces.resize(w.nu);
  w.residual.resize(w.nu);
  w.zero_udot.resize(w.nu);
  w.zero_udot = 0;
  w.body_forces.resize(w.matter.getNumBodies());
  w.rhs.resize(w.nu);
  w.island_of_u.resize(static_cast<std::size_t>(w.nu));
  w.local_of_u.resize(static_cast<std::size_t>(w.nu));
  w.frozen_u.resize(static_cast<std::size_t>(w.nu));
  w.group_root.resize(1 + scene_.objects.size());
  w.u.resize(w.nu);
  w.du.resize(w.nu);
  w.jac.resize(3, w.nu);
  w.cache_kinematics();
}

World::~World() = default;

void World::show() {
  if (!impl_->visualizer) {
    impl_->visualizer = std::make_unique<SimTK::Visualizer>(impl_->system);
    impl_->visualizer->setShowSimTime(true);
    impl_->visualizer->report(impl_->state);
  }
}

}  // namespace rhr::plugins::simbody
