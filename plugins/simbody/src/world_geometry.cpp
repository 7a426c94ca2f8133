// The solids' geometry: URDF shapes and poses, inertias, distances and contact points,
// and the visualizer's decorations.
#include "world_internal.hpp"

#include <algorithm>
#include <cmath>

namespace rhr::plugins::simbody {

using Eigen::Isometry3d;
using Eigen::Vector3d;

Isometry3d urdf_pose(const urdf::Pose& p) {
  Isometry3d x = Isometry3d::Identity();
  x.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  x.translation() = Vector3d(p.position.x, p.position.y, p.position.z);
  return x;
}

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

Eigen::AlignedBox3d world_bounds(const Shape& s, const Isometry3d& x) {
  Vector3d extent;
  switch (s.type) {
    case ShapeType::Box:
      extent = x.linear().cwiseAbs() * s.half;
      break;
    case ShapeType::Sphere:
      extent.setConstant(s.half.x());
      break;
    case ShapeType::Cylinder: {
      const Vector3d axis = x.linear().col(2);
      for (int i = 0; i < 3; ++i) {
        extent[i] = std::abs(axis[i]) * s.half.z() +
                    s.half.x() * std::sqrt(std::max(0.0, 1 - axis[i] * axis[i]));
      }
      break;
    }
  }
  return {x.translation() - extent, x.translation() + extent};
}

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

}  // namespace rhr::plugins::simbody
