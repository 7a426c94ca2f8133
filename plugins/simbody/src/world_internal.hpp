#pragma once
// World's internals, shared by its source files (world_build, world_step, world_sensors,
// world_geometry): the Simbody system, rhr's own record of its bodies, frames, joints,
// solids and contact points, and the geometry they are built from. Every file that
// includes this includes Simbody, so it must be compiled with -UNDEBUG (see CMakeLists.txt).

#include <Simbody.h>
#include <urdf_model/model.h>

#include <Eigen/Sparse>

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "aabb_tree.hpp"
#include "world.hpp"

namespace rhr::plugins::simbody {

// The narrow phase's slack around a solid's reach (m), and the broad phase's extra width of
// every box: rounding can then never drop a candidate the narrow phase would accept.
constexpr double kReachSlack = 1e-3;
constexpr double kBroadPhaseMargin = 1e-6;
// Islands with more mobilities than this are solved as sparse matrices: a heap of objects
// touching each other stays one island, coupled only where they touch.
constexpr int kDenseIslandMobilities = 120;
// A gripper turning slower than this (rad/s), within this of its target (rad), has closed:
// its grasp is decided.
constexpr double kGripperRestRadPerS = 0.05;
constexpr double kGripperRestRad = 0.02;

inline Eigen::Vector3d to_eigen(const SimTK::Vec3& v) { return {v[0], v[1], v[2]}; }
inline SimTK::Vec3 to_simtk(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

inline Eigen::Isometry3d to_eigen(const SimTK::Transform& x) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = x.R().asMat33()(r, c);
  }
  out.translation() = to_eigen(x.p());
  return out;
}

inline SimTK::Transform to_simtk(const Eigen::Isometry3d& x) {
  SimTK::Mat33 m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = x.linear()(r, c);
  }
  return SimTK::Transform(SimTK::Rotation(m, true), to_simtk(x.translation()));
}

// Geometry (world_geometry.cpp).
Eigen::Isometry3d urdf_pose(const urdf::Pose& p);
/// Inertia of a uniform solid about its own centre, in its own frame, per kg.
Eigen::Matrix3d unit_inertia(const Shape& s);
/// Signed distance from point p (world) to a solid at world pose x, with the outward
/// normal at the nearest surface point.
double signed_distance(const Shape& s, const Eigen::Isometry3d& x, const Eigen::Vector3d& p,
                       Eigen::Vector3d& normal);
/// Points that stand for a solid in contact: corners, rims, or a sphere's centre; each
/// with its radius.
void contact_points(const Shape& s, std::vector<std::pair<Eigen::Vector3d, double>>& out);
/// A URDF collision or visual solid; `where` names it in the ModelError.
Shape shape_from_urdf(const urdf::Geometry& g, const urdf::Pose& origin, const std::string& where);
/// Geometry for Simbody's visualizer (drawn only when it is shown).
void decorate(SimTK::MobilizedBody& mb, const Shape& s);

struct World::Impl {
  struct Body {
    std::string name;
    SimTK::MobilizedBody mb;
    double mass = 0;
    Eigen::Vector3d com = Eigen::Vector3d::Zero();  // body frame
    bool robot = true;
    int object = -1;
    bool hand = false;  // objects do not collide with hands, so that they can be grasped
    double friction = 0.8;
    double k = 0, c = 0;  // stiffness and damping of this body's contact points
    Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
    // Angular and linear velocity at the body origin, world.
    Eigen::Vector3d w = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
    Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();  // body frame
    int parent = -1;  // body index of the inboard body; -1 for ground
    bool free = false;
    int u0 = 0;  // first mobility
    // A pin's axis, in the body frame and in the world.
    Eigen::Vector3d axis_local = Eigen::Vector3d::UnitZ(), axis_w = Eigen::Vector3d::UnitZ();
  };
  struct Frame {
    int body = 0;
    Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();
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
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    double radius = 0;
    int sensor = -1;
    bool active = false;
    int touching = -3;
    Eigen::Vector3d anchor = Eigen::Vector3d::Zero();  // in the touched solid's frame
    double fn = 0;
  };
  // An active contact's stiffness and damping, for the implicit update: added once the
  // islands are known.
  struct ImplicitContact {
    int a_body = 0, b_body = -1;
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    Eigen::Matrix3d k3 = Eigen::Matrix3d::Zero(), c3 = Eigen::Matrix3d::Zero();
  };
  // One block of the implicit system that no contact or joint couples to any other: the
  // robot with what touches it, or a free object with what touches it. Solved alone.
  struct Island {
    std::vector<int> u;                           // its mobilities, ascending
    bool sparse = false;                          // solved as a sparse matrix (large islands)
    Eigen::MatrixXd a;                            // dense islands
    std::vector<Eigen::Triplet<double>> entries;  // sparse islands
    Eigen::VectorXd rhs, du;
    Eigen::LDLT<Eigen::MatrixXd> ldlt;
  };
  struct Wrench {
    int body = 0;
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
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
  Eigen::Isometry3d imu_offset = Eigen::Isometry3d::Identity();
  Eigen::Vector3d imu_velocity = Eigen::Vector3d::Zero(),
                  imu_acceleration = Eigen::Vector3d::Zero();
  Eigen::Vector3d gravity{0, 0, -9.81};
  int nu = 0;

  // The broad phase (aabb_tree.hpp): the static solids' tree, built once; the moving solids
  // a point of an object may touch (every body's but the hands'), rebuilt each step.
  AabbTree static_tree, moving_tree;
  std::vector<int> static_solids, moving_solids;  // tree entry -> solid
  std::vector<Eigen::Vector3d> moving_centres;
  std::vector<double> moving_reach;
  std::vector<int> found, candidates;

  // The implicit system, one island at a time (see Island).
  std::vector<int> body_of_u;   // mobility -> body
  std::vector<int> group_of_u;  // mobility -> island group: 0 the robot, 1 + i object i
  std::vector<int> group_root;  // union-find over groups, per step
  std::vector<int> island_of_u, local_of_u, island_of_root;
  std::vector<char> frozen_u;      // a held object's mobilities: du = 0
  std::vector<double> joint_diag;  // the servos' and stops' h·c + h²·k, per joint
  std::vector<ImplicitContact> implicit;
  std::vector<Island> islands;
  std::size_t island_count = 0;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> sparse_ldlt;
  Eigen::SparseMatrix<double> sparse_a;

  // Scratch, kept to avoid allocation per step.
  SimTK::Vector mobility_forces, residual, zero_udot, qdot, u_new;
  SimTK::Vector_<SimTK::SpatialVec> body_forces;
  Eigen::VectorXd rhs, u, du;
  Eigen::Matrix<double, 3, Eigen::Dynamic> jac;
  std::vector<int> cols;
  std::vector<Eigen::Vector3d> col_vec, ang_vec;

  // The broad phase, the islands and their solve (world_step.cpp).
  void refresh_moving_tree();
  /// Fills `candidates` with the solids point `p` (at `pw`) may touch, ascending, the ground
  /// (-2) first when there is one: every solid the old exhaustive list held that the broad
  /// phase cannot rule out.
  void contact_candidates(const Point& p, const Eigen::Vector3d& pw, bool ground, bool exhaustive);
  /// Groups the mobilities into islands from this step's contacts (`single`: one island).
  void form_islands(bool single);
  /// Solves every island into `du`; a held object's mobilities get du = 0.
  void solve_islands();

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

  Eigen::Vector3d point_velocity(int body, const Eigen::Vector3d& p_world) const {
    const Body& b = bodies[static_cast<std::size_t>(body)];
    return b.v + b.w.cross(p_world - b.x.translation());
  }

  void add_force(int body, const Eigen::Vector3d& p_world, const Eigen::Vector3d& f) {
    const Body& b = bodies[static_cast<std::size_t>(body)];
    const Eigen::Vector3d torque = (p_world - b.x.translation()).cross(f);
    auto& sv = body_forces[b.mb.getMobilizedBodyIndex()];
    sv[0] += to_simtk(torque);
    sv[1] += to_simtk(f);
  }

  // Adds v to entry (r, c) of the implicit system, in the island that holds both; entries
  // of a held object's mobilities are left out (its rows become du = 0).
  void add_a(int r, int c, double v) {
    if (frozen_u[static_cast<std::size_t>(r)] || frozen_u[static_cast<std::size_t>(c)]) return;
    Island& island = islands[static_cast<std::size_t>(island_of_u[static_cast<std::size_t>(r)])];
    const int lr = local_of_u[static_cast<std::size_t>(r)];
    const int lc = local_of_u[static_cast<std::size_t>(c)];
    if (island.sparse) {
      island.entries.emplace_back(lr, lc, v);
    } else {
      island.a(lr, lc) += v;
    }
  }
  void add_rhs(int r, double v) {
    if (!frozen_u[static_cast<std::size_t>(r)]) rhs[r] += v;
  }

  // The joint-space mass matrix, sum over bodies of J^T diag(m, I) J at each centre of
  // mass, added to the islands. Exact, and cheaper than Simbody's column-by-column calcM.
  void add_mass_matrix() {
    for (std::size_t b = 0; b < bodies.size(); ++b) {
      const Body& body = bodies[b];
      const Eigen::Vector3d c = body.x * body.com;
      const Eigen::Matrix3d ic = body.x.linear() * body.inertia_com * body.x.linear().transpose();
      cols.clear();
      col_vec.clear();
      ang_vec.clear();
      for (int k = static_cast<int>(b); k >= 0; k = bodies[static_cast<std::size_t>(k)].parent) {
        const Body& link = bodies[static_cast<std::size_t>(k)];
        if (link.free) {
          for (int i = 0; i < 3; ++i) {
            cols.push_back(link.u0 + i);
            col_vec.push_back(Eigen::Vector3d::Unit(i).cross(c - link.x.translation()));
            ang_vec.push_back(Eigen::Vector3d::Unit(i));
          }
          for (int i = 0; i < 3; ++i) {
            cols.push_back(link.u0 + 3 + i);
            col_vec.push_back(Eigen::Vector3d::Unit(i));
            ang_vec.push_back(Eigen::Vector3d::Zero());
          }
        } else {
          cols.push_back(link.u0);
          col_vec.push_back(link.axis_w.cross(c - link.x.translation()));
          ang_vec.push_back(link.axis_w);
        }
      }
      for (std::size_t i = 0; i < cols.size(); ++i) {
        const Eigen::Vector3d iw = ic * ang_vec[i];
        for (std::size_t j = 0; j <= i; ++j) {
          const double v = body.mass * col_vec[i].dot(col_vec[j]) + ang_vec[j].dot(iw);
          add_a(cols[i], cols[j], v);
          if (j != i) add_a(cols[j], cols[i], v);
        }
      }
    }
  }

  // Columns of the Jacobian of a world point fixed to `body`, over the mobilities of its
  // chain to the ground: a pin turns about its axis, a free body moves in all six.
  void point_columns(int body, const Eigen::Vector3d& p, double sign) {
    for (int b = body; b >= 0; b = bodies[static_cast<std::size_t>(b)].parent) {
      const Body& link = bodies[static_cast<std::size_t>(b)];
      if (link.free) {
        const Eigen::Vector3d r = p - link.x.translation();
        for (int i = 0; i < 3; ++i) {
          cols.push_back(link.u0 + i);
          col_vec.push_back(sign * Eigen::Vector3d::Unit(i).cross(r));
        }
        for (int i = 0; i < 3; ++i) {
          cols.push_back(link.u0 + 3 + i);
          col_vec.push_back(sign * Eigen::Vector3d::Unit(i));
        }
      } else {
        cols.push_back(link.u0);
        col_vec.push_back(sign * link.axis_w.cross(p - link.x.translation()));
      }
    }
  }

  // Adds J^T (h C3 + h^2 K3) J to the system matrix and -h^2 J^T K3 J u to the rhs, J being
  // the relative Jacobian of a point on body `a_body` against body `b_body` (-1: static).
  void add_implicit_point(int a_body, int b_body, const Eigen::Vector3d& p_world,
                          const Eigen::Matrix3d& k3, const Eigen::Matrix3d& c3, double h) {
    cols.clear();
    col_vec.clear();
    point_columns(a_body, p_world, 1.0);
    if (b_body >= 0) point_columns(b_body, p_world, -1.0);
    const auto m = static_cast<Eigen::Index>(cols.size());
    jac.resize(3, m);
    for (Eigen::Index c = 0; c < m; ++c) jac.col(c) = col_vec[static_cast<std::size_t>(c)];
    Eigen::Vector3d ju = Eigen::Vector3d::Zero();
    for (Eigen::Index c = 0; c < m; ++c) ju += jac.col(c) * u[cols[static_cast<std::size_t>(c)]];
    const Eigen::Matrix3d s = h * c3 + h * h * k3;
    const Eigen::Matrix<double, 3, Eigen::Dynamic> sj = s * jac;
    const Eigen::Vector3d kju = (h * h) * (k3 * ju);
    for (Eigen::Index i = 0; i < m; ++i) {
      const int ri = cols[static_cast<std::size_t>(i)];
      add_rhs(ri, -jac.col(i).dot(kju));
      for (Eigen::Index j = 0; j < m; ++j) {
        add_a(ri, cols[static_cast<std::size_t>(j)], jac.col(i).dot(sj.col(j)));
      }
    }
  }

  double ground_distance(const Scene& scene, const Eigen::Vector3d& p,
                         Eigen::Vector3d& normal) const {
    normal = Eigen::Vector3d::UnitZ();
    for (const auto& c : scene.ground.craters) {
      if ((p.head<2>() - c.centre).norm() < c.radius) return p.z() + c.depth;
    }
    return p.z();
  }
};

}  // namespace rhr::plugins::simbody
