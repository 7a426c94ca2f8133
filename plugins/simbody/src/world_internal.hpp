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
/// The axis-aligned box around a solid at world pose x (tight: a box's or a cylinder's
/// own extent along each world axis, not its bounding sphere's).
Eigen::AlignedBox3d world_bounds(const Shape& s, const Eigen::Isometry3d& x);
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
    int q0 = 0;  // first coordinate (a free body's: its quaternion, then its position)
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
  double rest_du = 0;  // the largest change of speed per step that is still (rest_speed · h)

  // The broad phase (aabb_tree.hpp): the static solids' tree, built once; the moving solids
  // a point of an object may touch (every body's but the hands'), rebuilt each step.
  AabbTree static_tree, moving_tree;
  std::vector<int> static_solids, moving_solids;  // tree entry -> solid
  std::vector<Eigen::Vector3d> moving_centres;
  std::vector<double> moving_reach;
  std::vector<int> found, candidates;
  // The contact points of each body, with a ball (centre in the body frame, radius) that
  // holds every point's own ball: a body whose ball meets nothing is skipped whole.
  struct PointGroup {
    int body = 0;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    double reach = 0;
  };
  std::vector<PointGroup> point_groups;
  std::vector<int> group_of_point;
  std::vector<char> group_clear;  // per group, this step: no point of it can touch anything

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
  std::vector<double> composite_mass;  // per body, of its subtree (add_mass_matrix)
  std::vector<Eigen::Vector3d> composite_first, reference;
  std::vector<Eigen::Matrix3d> composite_second;

  // The broad phase, the islands and their solve (world_step.cpp).
  void refresh_moving_tree();
  /// Marks in `group_clear` the bodies whose points all lie clear of everything: above the
  /// ground, and outside the broad phase's boxes of the solids they may meet.
  void clear_groups(bool ground);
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

  // The joint-space mass matrix by composite bodies: entry (a, b), a of body i and b of
  // body i or one of its ancestors, is M v_a(c)·v_b(c) + w_aᵀ I w_b, with M, c and I the
  // mass, centre of mass and inertia of the subtree at i, and (w, v(c)) the rigid motion
  // each mobility gives it. Equal to the sum over bodies of Jᵀ diag(m, I) J at each centre
  // of mass (and to Simbody's calcM) to rounding, at the cost of one pass over each
  // body's chain instead of over every pair in it.
  void add_mass_matrix() {
    const std::size_t n = bodies.size();
    composite_mass.resize(n);
    composite_first.resize(n);
    composite_second.resize(n);
    reference.resize(n);
    // Moments about each tree's root origin (near every body of it: no cancellation).
    for (std::size_t b = 0; b < n; ++b) {
      const Body& body = bodies[b];
      reference[b] =
          body.parent < 0 ? body.x.translation() : reference[static_cast<std::size_t>(body.parent)];
      const Eigen::Vector3d d = body.x * body.com - reference[b];
      composite_mass[b] = body.mass;
      composite_first[b] = body.mass * d;
      composite_second[b] =
          body.x.linear() * body.inertia_com * body.x.linear().transpose() +
          body.mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
    }
    for (std::size_t b = n; b-- > 0;) {  // children follow their parents
      const int parent = bodies[b].parent;
      if (parent < 0) continue;
      const auto p = static_cast<std::size_t>(parent);
      composite_mass[p] += composite_mass[b];
      composite_first[p] += composite_first[b];
      composite_second[p] += composite_second[b];
    }
    struct Column {
      int u;
      Eigen::Vector3d w, v;  // angular velocity, velocity at the composite's centre
    };
    const auto columns_of = [](const Body& link, const Eigen::Vector3d& c, Column* out) {
      if (!link.free) {
        out[0] = {link.u0, link.axis_w, link.axis_w.cross(c - link.x.translation())};
        return 1;
      }
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
        out[k] = {link.u0 + k, e, e.cross(c - link.x.translation())};
        out[3 + k] = {link.u0 + 3 + k, Eigen::Vector3d::Zero(), e};
      }
      return 6;
    };
    Column mine[6], theirs[6];
    for (std::size_t b = 0; b < n; ++b) {
      const double m = composite_mass[b];
      const Eigen::Vector3d d = composite_first[b] / m;
      const Eigen::Vector3d c = reference[b] + d;
      const Eigen::Matrix3d inertia =
          composite_second[b] -
          m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
      const int count = columns_of(bodies[b], c, mine);
      Eigen::Vector3d iw[6];
      for (int a = 0; a < count; ++a) iw[a] = inertia * mine[a].w;
      for (int a = 0; a < count; ++a) {
        for (int k = 0; k <= a; ++k) {
          const double v = m * mine[a].v.dot(mine[k].v) + mine[k].w.dot(iw[a]);
          add_a(mine[a].u, mine[k].u, v);
          if (k != a) add_a(mine[k].u, mine[a].u, v);
        }
      }
      for (int k = bodies[b].parent; k >= 0; k = bodies[static_cast<std::size_t>(k)].parent) {
        const int other = columns_of(bodies[static_cast<std::size_t>(k)], c, theirs);
        for (int a = 0; a < count; ++a) {
          for (int o = 0; o < other; ++o) {
            const double v = m * mine[a].v.dot(theirs[o].v) + theirs[o].w.dot(iw[a]);
            add_a(mine[a].u, theirs[o].u, v);
            add_a(theirs[o].u, mine[a].u, v);
          }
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

  // The contacts of one body against the static world (the ground, static solids), summed
  // before they meet the body's chain: each adds Xᵀ S X to a 6×6 block and Xᵀ k to a
  // 6-vector, X(p) = [−[p − r]×, I] taking the body's twist about r (its origin) to the
  // point's velocity; then Sᵀ A S and −Sᵀ g over the chain's columns S, once per body.
  // The same terms as add_implicit_point's per contact, to rounding.
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  std::vector<Matrix6d> body_a6;
  std::vector<Vector6d> body_g6, body_twist;
  std::vector<char> body_touching;
  std::vector<int> touching_bodies;
  Eigen::Matrix<double, 6, Eigen::Dynamic> chain_s;

  // The chain's columns of `body` as twists about r (angular; linear at r), into chain_s
  // and cols.
  void chain_columns(int body, const Eigen::Vector3d& r) {
    cols.clear();
    col_vec.clear();
    for (int b = body; b >= 0; b = bodies[static_cast<std::size_t>(b)].parent) {
      const Body& link = bodies[static_cast<std::size_t>(b)];
      if (link.free) {
        for (int i = 0; i < 3; ++i) {
          cols.push_back(link.u0 + i);
          col_vec.push_back(Eigen::Vector3d::Unit(i));
        }
        for (int i = 0; i < 3; ++i) {
          cols.push_back(link.u0 + 3 + i);
          col_vec.push_back(Eigen::Vector3d::Zero());
        }
      } else {
        cols.push_back(link.u0);
        col_vec.push_back(link.axis_w);
      }
    }
    const auto m = static_cast<Eigen::Index>(cols.size());
    chain_s.resize(6, m);
    Eigen::Index c = 0;
    for (int b = body; b >= 0; b = bodies[static_cast<std::size_t>(b)].parent) {
      const Body& link = bodies[static_cast<std::size_t>(b)];
      const Eigen::Vector3d arm = r - link.x.translation();
      const int n = link.free ? 6 : 1;
      for (int i = 0; i < n; ++i, ++c) {
        const Eigen::Vector3d w = col_vec[static_cast<std::size_t>(c)];
        chain_s.col(c).head<3>() = w;
        chain_s.col(c).tail<3>() =
            link.free && i >= 3 ? Eigen::Vector3d::Unit(i - 3) : Eigen::Vector3d(w.cross(arm));
      }
    }
  }

  void begin_static_contacts() {
    const std::size_t n = bodies.size();
    if (body_a6.size() != n) {
      body_a6.resize(n);
      body_g6.resize(n);
      body_twist.resize(n);
      body_touching.assign(n, 0);
    }
    touching_bodies.clear();
  }

  void add_static_contact(int body, const Eigen::Vector3d& p_world, const Eigen::Matrix3d& k3,
                          const Eigen::Matrix3d& c3, double h) {
    const auto b = static_cast<std::size_t>(body);
    const Eigen::Vector3d r = bodies[b].x.translation();
    if (!body_touching[b]) {
      body_touching[b] = 1;
      touching_bodies.push_back(body);
      body_a6[b].setZero();
      body_g6[b].setZero();
      chain_columns(body, r);
      Vector6d twist = Vector6d::Zero();
      for (Eigen::Index c = 0; c < chain_s.cols(); ++c) {
        twist += chain_s.col(c) * u[cols[static_cast<std::size_t>(c)]];
      }
      body_twist[b] = twist;
    }
    const Eigen::Vector3d d = p_world - r;
    Eigen::Matrix3d px;
    px << 0, -d.z(), d.y(), d.z(), 0, -d.x(), -d.y(), d.x(), 0;
    const Eigen::Matrix3d s = h * c3 + h * h * k3;
    const Eigen::Matrix3d ps = px * s, sp = s * px;
    Matrix6d& a = body_a6[b];
    a.topLeftCorner<3, 3>() -= ps * px;
    a.topRightCorner<3, 3>() += ps;
    a.bottomLeftCorner<3, 3>() -= sp;
    a.bottomRightCorner<3, 3>() += s;
    const Eigen::Vector3d ju =
        body_twist[b].tail<3>() + body_twist[b].head<3>().cross(d);  // the point's velocity
    const Eigen::Vector3d k = (h * h) * (k3 * ju);
    body_g6[b].head<3>() += d.cross(k);
    body_g6[b].tail<3>() += k;
  }

  void end_static_contacts() {
    for (const int body : touching_bodies) {
      const auto b = static_cast<std::size_t>(body);
      body_touching[b] = 0;
      chain_columns(body, bodies[b].x.translation());
      const Eigen::Matrix<double, 6, Eigen::Dynamic> as = body_a6[b] * chain_s;
      for (Eigen::Index i = 0; i < chain_s.cols(); ++i) {
        const int ri = cols[static_cast<std::size_t>(i)];
        add_rhs(ri, -chain_s.col(i).dot(body_g6[b]));
        for (Eigen::Index j = 0; j < chain_s.cols(); ++j) {
          add_a(ri, cols[static_cast<std::size_t>(j)], chain_s.col(i).dot(as.col(j)));
        }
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
