#include "world.hpp"

#include <Simbody.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>

#include "rhr/sdk/kinematics.hpp"

namespace rhr::plugins::simbody {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

Vector3d to_eigen(const SimTK::Vec3& v) { return {v[0], v[1], v[2]}; }
SimTK::Vec3 to_simtk(const Vector3d& v) { return {v.x(), v.y(), v.z()}; }

Isometry3d to_eigen(const SimTK::Transform& x) {
  Isometry3d out = Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = x.R().asMat33()(r, c);
  }
  out.translation() = to_eigen(x.p());
  return out;
}

SimTK::Transform to_simtk(const Isometry3d& x) {
  SimTK::Mat33 m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = x.linear()(r, c);
  }
  return SimTK::Transform(SimTK::Rotation(m, true), to_simtk(x.translation()));
}

Isometry3d urdf_pose(const urdf::Pose& p) {
  Isometry3d x = Isometry3d::Identity();
  x.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  x.translation() = Vector3d(p.position.x, p.position.y, p.position.z);
  return x;
}

// Inertia of a uniform solid about its own centre, in its own frame, per kg.
Eigen::Matrix3d unit_inertia(const Shape& s) {
  const Vector3d h = s.half;
  Eigen::Matrix3d i = Eigen::Matrix3d::Zero();
  switch (s.type) {
    case ShapeType::Box:
      i.diagonal() << (h.y() * h.y() + h.z() * h.z()) / 3, (h.x() * h.x() + h.z() * h.z()) / 3,
          (h.x() * h.x() + h.y() * h.y()) / 3;
      break;
    case ShapeType::Sphere:
      i.diagonal().setConstant(0.4 * h.x() * h.x());
      break;
    case ShapeType::Cylinder: {
      const double r2 = h.x() * h.x(), l2 = 4 * h.z() * h.z();
      i.diagonal() << (3 * r2 + l2) / 12, (3 * r2 + l2) / 12, r2 / 2;
      break;
    }
  }
  return i;
}

// Signed distance from point p (world) to a solid at world pose x, with the outward
// normal at the nearest surface point.
double signed_distance(const Shape& s, const Isometry3d& x, const Vector3d& p, Vector3d& normal) {
  const Vector3d q = x.inverse() * p;
  Vector3d n_local;
  double d = 0;
  switch (s.type) {
    case ShapeType::Sphere: {
      const double r = q.norm();
      n_local = r > 1e-12 ? Vector3d(q / r) : Vector3d::UnitZ();
      d = r - s.half.x();
      break;
    }
    case ShapeType::Box: {
      const Vector3d e = q.cwiseAbs() - s.half;
      if ((e.array() > 0).any()) {
        const Vector3d out = e.cwiseMax(0.0);
        const double len = out.norm();
        n_local = out.cwiseProduct(q.cwiseSign()) / len;
        d = len;
      } else {
        Eigen::Index axis = 0;
        d = e.maxCoeff(&axis);
        n_local = Vector3d::Zero();
        n_local[axis] = q[axis] >= 0 ? 1 : -1;
      }
      break;
    }
    case ShapeType::Cylinder: {
      const double rr = std::hypot(q.x(), q.y());
      const Vector3d radial = rr > 1e-12 ? Vector3d(q.x() / rr, q.y() / rr, 0) : Vector3d::UnitX();
      const Vector3d axial(0, 0, q.z() >= 0 ? 1 : -1);
      const double dr = rr - s.half.x();
      const double dz = std::abs(q.z()) - s.half.z();
      if (dr > 0 && dz > 0) {
        d = std::hypot(dr, dz);
        n_local = (dr * radial + dz * axial) / d;
      } else if (dr > dz) {
        d = dr;
        n_local = radial;
      } else {
        d = dz;
        n_local = axial;
      }
      break;
    }
  }
  normal = x.linear() * n_local;
  return d;
}

// Points that stand for a solid in contact: corners, rims, or a sphere's centre.
void contact_points(const Shape& s, std::vector<std::pair<Vector3d, double>>& out) {
  switch (s.type) {
    case ShapeType::Box:
      for (int i = 0; i < 8; ++i) {
        const Vector3d c((i & 1) ? s.half.x() : -s.half.x(), (i & 2) ? s.half.y() : -s.half.y(),
                         (i & 4) ? s.half.z() : -s.half.z());
        out.emplace_back(s.pose * c, 0.0);
      }
      break;
    case ShapeType::Sphere:
      out.emplace_back(s.pose.translation(), s.half.x());
      break;
    case ShapeType::Cylinder:
      for (const double z : {-s.half.z(), s.half.z()}) {
        for (int k = 0; k < 8; ++k) {
          const double a = k * 3.14159265358979323846 / 4;
          out.emplace_back(s.pose * Vector3d(s.half.x() * std::cos(a), s.half.x() * std::sin(a), z),
                           0.0);
        }
        out.emplace_back(s.pose * Vector3d(0, 0, z), 0.0);
      }
      break;
  }
}

Shape shape_from_urdf(const urdf::Geometry& g, const urdf::Pose& origin, const std::string& where) {
  Shape s;
  s.pose = urdf_pose(origin);
  switch (g.type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(g);
      s.type = ShapeType::Box;
      s.half = 0.5 * Vector3d(b.dim.x, b.dim.y, b.dim.z);
      break;
    }
    case urdf::Geometry::SPHERE:
      s.type = ShapeType::Sphere;
      s.half.setConstant(static_cast<const urdf::Sphere&>(g).radius);
      break;
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(g);
      s.type = ShapeType::Cylinder;
      s.half = Vector3d(c.radius, c.radius, 0.5 * c.length);
      break;
    }
    default:
      throw ModelError(where + ": only box, sphere and cylinder geometry is simulated");
  }
  if (!(s.half.minCoeff() > 0) || !s.half.allFinite()) {
    throw ModelError(where + ": geometry sizes must be positive");
  }
  return s;
}

// Geometry for Simbody's visualizer (drawn only when it is shown).
void decorate(SimTK::MobilizedBody& mb, const Shape& s) {
  const SimTK::Vec3 colour(s.colour.r / 255.0, s.colour.g / 255.0, s.colour.b / 255.0);
  switch (s.type) {
    case ShapeType::Box:
      mb.updBody().addDecoration(to_simtk(s.pose),
                                 SimTK::DecorativeBrick(to_simtk(s.half)).setColor(colour));
      break;
    case ShapeType::Sphere:
      mb.updBody().addDecoration(to_simtk(s.pose),
                                 SimTK::DecorativeSphere(s.half.x()).setColor(colour));
      break;
    case ShapeType::Cylinder: {
      // Simbody's cylinder runs along its y axis; ours along z.
      Isometry3d x = s.pose;
      x.linear() =
          x.linear() * Eigen::AngleAxisd(1.5707963267948966, Vector3d::UnitX()).toRotationMatrix();
      mb.updBody().addDecoration(
          to_simtk(x), SimTK::DecorativeCylinder(s.half.x(), s.half.z()).setColor(colour));
      break;
    }
  }
}

}  // namespace

struct World::Impl {
  struct Body {
    std::string name;
    SimTK::MobilizedBody mb;
    double mass = 0;
    Vector3d com = Vector3d::Zero();  // body frame
    bool robot = true;
    int object = -1;
    bool hand = false;  // objects do not collide with hands, so that they can be grasped
    double friction = 0.8;
    double k = 0, c = 0;  // stiffness and damping of this body's contact points
    Isometry3d x = Isometry3d::Identity();
    Vector3d w = Vector3d::Zero(), v = Vector3d::Zero();    // at the body origin, world
    Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();  // body frame
    int parent = -1;  // body index of the inboard body; -1 for ground
    bool free = false;
    int u0 = 0;                                                           // first mobility
    Vector3d axis_local = Vector3d::UnitZ(), axis_w = Vector3d::UnitZ();  // pins
  };
  struct Frame {
    int body = 0;
    Isometry3d offset = Isometry3d::Identity();
  };
  struct Joint {
    int body = 0;
    int q = 0, u = 0;
    sdk::JointMode mode = sdk::JointMode::Position;
    double target = 0;
    double ref_q = 0, ref_u = 0;  // the servo's moving set point
    double kp = 0, kd = 0, kv = 0;
    double effort = 0;  // last applied torque
  };
  struct Solid {
    int body = -1;  // -1: static, pose is in the world
    Shape shape;
    double friction = 0.8;
    double reach = 0;  // bounding radius around the body origin (or world pose)
  };
  struct Point {
    int body = 0;
    Vector3d p = Vector3d::Zero();
    double radius = 0;
    int sensor = -1;
    std::vector<int> solids;  // candidates; -2 is the ground
    bool active = false;
    int touching = -3;
    Vector3d anchor = Vector3d::Zero();  // in the touched solid's frame
    double fn = 0;
  };
  struct Wrench {
    int body = 0;
    Vector3d point = Vector3d::Zero();
    sdk::Wrench wrench;
    double remaining = 0;
    bool once = false;
  };

  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::State state;
  std::unique_ptr<SimTK::Visualizer> visualizer;
  double last_frame = -1;
  std::vector<Body> bodies;  // index 0 is the robot base
  std::map<std::string, Frame> frames;
  std::vector<Joint> joints;
  std::vector<Solid> solids;
  std::vector<Point> points;
  std::vector<Wrench> wrenches;
  std::vector<std::string> contact_sensor_names;
  std::vector<int> object_body;  // scene object index -> body
  int imu_body = 0;
  Isometry3d imu_offset = Isometry3d::Identity();
  Vector3d imu_velocity = Vector3d::Zero(), imu_acceleration = Vector3d::Zero();
  Vector3d gravity{0, 0, -9.81};
  int nu = 0;

  // Scratch, kept to avoid allocation per step.
  SimTK::Vector mobility_forces, residual, zero_udot, qdot, u_new;
  SimTK::Vector_<SimTK::SpatialVec> body_forces;
  SimTK::Matrix m_simtk;  // Simbody's own mass matrix, for the benchmark peer only
  Eigen::MatrixXd a;
  Eigen::VectorXd rhs, u, du;
  Eigen::Matrix<double, 3, Eigen::Dynamic> jac;
  std::vector<int> cols;
  std::vector<Vector3d> col_vec, ang_vec;

  void cache_kinematics() {
    system.realize(state, SimTK::Stage::Velocity);
    for (auto& b : bodies) {
      b.x = to_eigen(b.mb.getBodyTransform(state));
      const auto& vel = b.mb.getBodyVelocity(state);
      b.w = to_eigen(vel[0]);
      b.v = to_eigen(vel[1]);
      b.axis_w = b.x.linear() * b.axis_local;
    }
  }

  Vector3d point_velocity(int body, const Vector3d& p_world) const {
    const Body& b = bodies[static_cast<std::size_t>(body)];
    return b.v + b.w.cross(p_world - b.x.translation());
  }

  void add_force(int body, const Vector3d& p_world, const Vector3d& f) {
    const Body& b = bodies[static_cast<std::size_t>(body)];
    const Vector3d torque = (p_world - b.x.translation()).cross(f);
    auto& sv = body_forces[b.mb.getMobilizedBodyIndex()];
    sv[0] += to_simtk(torque);
    sv[1] += to_simtk(f);
  }

  // The joint-space mass matrix, sum over bodies of J^T diag(m, I) J at each centre of
  // mass, added to `a`. Exact, and cheaper than Simbody's column-by-column calcM.
  void add_mass_matrix() {
    for (std::size_t b = 0; b < bodies.size(); ++b) {
      const Body& body = bodies[b];
      const Vector3d c = body.x * body.com;
      const Eigen::Matrix3d ic = body.x.linear() * body.inertia_com * body.x.linear().transpose();
      cols.clear();
      col_vec.clear();
      ang_vec.clear();
      for (int k = static_cast<int>(b); k >= 0; k = bodies[static_cast<std::size_t>(k)].parent) {
        const Body& link = bodies[static_cast<std::size_t>(k)];
        if (link.free) {
          for (int i = 0; i < 3; ++i) {
            cols.push_back(link.u0 + i);
            col_vec.push_back(Vector3d::Unit(i).cross(c - link.x.translation()));
            ang_vec.push_back(Vector3d::Unit(i));
          }
          for (int i = 0; i < 3; ++i) {
            cols.push_back(link.u0 + 3 + i);
            col_vec.push_back(Vector3d::Unit(i));
            ang_vec.push_back(Vector3d::Zero());
          }
        } else {
          cols.push_back(link.u0);
          col_vec.push_back(link.axis_w.cross(c - link.x.translation()));
          ang_vec.push_back(link.axis_w);
        }
      }
      for (std::size_t i = 0; i < cols.size(); ++i) {
        const Vector3d iw = ic * ang_vec[i];
        for (std::size_t j = 0; j <= i; ++j) {
          const double v = body.mass * col_vec[i].dot(col_vec[j]) + ang_vec[j].dot(iw);
          a(cols[i], cols[j]) += v;
          if (j != i) a(cols[j], cols[i]) += v;
        }
      }
    }
  }

  // Adds J^T (h C3 + h^2 K3) J to the system matrix and -h^2 J^T K3 J u to the rhs, J being
  // the relative Jacobian of a point on body `a_body` against body `b_body` (-1: static).
  // Columns of the Jacobian of a world point fixed to `body`, over the mobilities of its
  // chain to the ground: a pin turns about its axis, a free body moves in all six.
  void point_columns(int body, const Vector3d& p, double sign) {
    for (int b = body; b >= 0; b = bodies[static_cast<std::size_t>(b)].parent) {
      const Body& link = bodies[static_cast<std::size_t>(b)];
      if (link.free) {
        const Vector3d r = p - link.x.translation();
        for (int i = 0; i < 3; ++i) {
          cols.push_back(link.u0 + i);
          col_vec.push_back(sign * Vector3d::Unit(i).cross(r));
        }
        for (int i = 0; i < 3; ++i) {
          cols.push_back(link.u0 + 3 + i);
          col_vec.push_back(sign * Vector3d::Unit(i));
        }
      } else {
        cols.push_back(link.u0);
        col_vec.push_back(sign * link.axis_w.cross(p - link.x.translation()));
      }
    }
  }

  // Adds J^T (h C3 + h^2 K3) J to the system matrix and -h^2 J^T K3 J u to the rhs, J being
  // the relative Jacobian of a point on body `a_body` against body `b_body` (-1: static).
  void add_implicit_point(int a_body, int b_body, const Vector3d& p_world,
                          const Eigen::Matrix3d& k3, const Eigen::Matrix3d& c3, double h) {
    cols.clear();
    col_vec.clear();
    point_columns(a_body, p_world, 1.0);
    if (b_body >= 0) point_columns(b_body, p_world, -1.0);
    const auto m = static_cast<Eigen::Index>(cols.size());
    jac.resize(3, m);
    for (Eigen::Index c = 0; c < m; ++c) jac.col(c) = col_vec[static_cast<std::size_t>(c)];
    Vector3d ju = Vector3d::Zero();
    for (Eigen::Index c = 0; c < m; ++c) ju += jac.col(c) * u[cols[static_cast<std::size_t>(c)]];
    const Eigen::Matrix3d s = h * c3 + h * h * k3;
    const Eigen::Matrix<double, 3, Eigen::Dynamic> sj = s * jac;
    const Vector3d kju = (h * h) * (k3 * ju);
    for (Eigen::Index i = 0; i < m; ++i) {
      const int ri = cols[static_cast<std::size_t>(i)];
      rhs[ri] -= jac.col(i).dot(kju);
      for (Eigen::Index j = 0; j < m; ++j) {
        a(ri, cols[static_cast<std::size_t>(j)]) += jac.col(i).dot(sj.col(j));
      }
    }
  }

  double ground_distance(const Scene& scene, const Vector3d& p, Vector3d& normal) const {
    normal = Vector3d::UnitZ();
    for (const auto& c : scene.ground.craters) {
      if ((p.head<2>() - c.centre).norm() < c.radius) return p.z() + c.depth;
    }
    return p.z();
  }
};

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
  for (auto& b : w.bodies) b.u0 = b.mb.getFirstUIndex(w.state);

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
  for (const auto& s : w.solids) {
    if (s.body < 0) continue;
    corners.clear();
    contact_points(s.shape, corners);
    for (const auto& [pos, radius] : corners) {
      const bool duplicate = std::any_of(w.points.begin(), w.points.end(), [&](const auto& q) {
        return q.body == s.body && (q.p - pos).norm() < 1e-6;
      });
      if (duplicate) continue;
      Impl::Point p;
      p.body = s.body;
      p.p = pos;
      p.radius = radius;
      w.points.push_back(p);
    }
  }
  for (auto& p : w.points) {
    const auto& owner = w.bodies[static_cast<std::size_t>(p.body)];
    if (scene_.ground.present) p.solids.push_back(-2);
    for (std::size_t s = 0; s < w.solids.size(); ++s) {
      const auto& solid = w.solids[s];
      if (solid.body == p.body) continue;
      if (solid.body < 0) {
        p.solids.push_back(static_cast<int>(s));
        continue;
      }
      const auto& other = w.bodies[static_cast<std::size_t>(solid.body)];
      if (owner.robot && other.robot) continue;  // no self-collision
      if (owner.robot) continue;                 // robot points only meet the world
      if (other.hand) continue;
      p.solids.push_back(static_cast<int>(s));
    }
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
  w.a.resize(w.nu, w.nu);
  w.rhs.resize(w.nu);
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
