#include "renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "rhr/sdk/types.hpp"

namespace rhr::plugins::simbody {
namespace {

using Eigen::Vector3f;
constexpr float kNear = 0.005f;
constexpr float kPi = static_cast<float>(sdk::kPi);

void add_quad(std::vector<std::array<Vector3f, 3>>& out, const Vector3f& a, const Vector3f& b,
              const Vector3f& c, const Vector3f& d) {
  out.push_back({a, b, c});
  out.push_back({a, c, d});
}

// Shades a face whose world normal is n: ambient plus light from above and in front.
cv::Vec3b shade(const Colour& c, const Eigen::Vector3d& n) {
  static const Eigen::Vector3d light = Eigen::Vector3d(0.3, 0.2, 1.0).normalized();
  const double k = 0.45 + 0.55 * std::max(0.0, n.dot(light));
  return {static_cast<std::uint8_t>(std::min(255.0, c.b * k)),
          static_cast<std::uint8_t>(std::min(255.0, c.g * k)),
          static_cast<std::uint8_t>(std::min(255.0, c.r * k))};
}

}  // namespace

Renderer::Renderer(const Scene& scene) : scene_(scene) {
  auto finish = [](const std::vector<std::array<Vector3f, 3>>& tris, std::vector<Triangle>& out) {
    for (const auto& t : tris) {
      Vector3f n = (t[1] - t[0]).cross(t[2] - t[0]);
      if (n.norm() < 1e-12f) continue;
      // The solids are convex around their origin: outward is away from it.
      if (n.dot(t[0] + t[1] + t[2]) < 0) n = -n;
      out.push_back(Triangle{t[0], t[1], t[2], n.normalized()});
    }
  };
  {  // unit box, outward counter-clockwise faces
    std::vector<std::array<Vector3f, 3>> t;
    const auto v = [](int x, int y, int z) {
      return Vector3f(x ? 1.f : -1.f, y ? 1.f : -1.f, z ? 1.f : -1.f);
    };
    add_quad(t, v(1, 0, 0), v(1, 1, 0), v(1, 1, 1), v(1, 0, 1));
    add_quad(t, v(0, 0, 0), v(0, 0, 1), v(0, 1, 1), v(0, 1, 0));
    add_quad(t, v(0, 1, 0), v(0, 1, 1), v(1, 1, 1), v(1, 1, 0));
    add_quad(t, v(0, 0, 0), v(1, 0, 0), v(1, 0, 1), v(0, 0, 1));
    add_quad(t, v(0, 0, 1), v(1, 0, 1), v(1, 1, 1), v(0, 1, 1));
    add_quad(t, v(0, 0, 0), v(0, 1, 0), v(1, 1, 0), v(1, 0, 0));
    finish(t, box_);
  }
  {  // unit cylinder along z, 16 sides
    std::vector<std::array<Vector3f, 3>> t;
    const int n = 16;
    for (int i = 0; i < n; ++i) {
      const float a0 = 2 * kPi * static_cast<float>(i) / n;
      const float a1 = 2 * kPi * static_cast<float>(i + 1) / n;
      const Vector3f p0(std::cos(a0), std::sin(a0), 0), p1(std::cos(a1), std::sin(a1), 0);
      const Vector3f up(0, 0, 1);
      add_quad(t, p0 - up, p1 - up, p1 + up, p0 + up);
      t.push_back({up, p0 + up, p1 + up});
      t.push_back({-up, p1 - up, p0 - up});
    }
    finish(t, cylinder_);
  }
  {  // unit sphere, latitude-longitude
    std::vector<std::array<Vector3f, 3>> t;
    const int rings = 8, sectors = 14;
    const auto at = [&](int r, int s) {
      const float th = kPi * static_cast<float>(r) / rings;
      const float ph = 2 * kPi * static_cast<float>(s) / sectors;
      return Vector3f(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    };
    for (int r = 0; r < rings; ++r) {
      for (int s = 0; s < sectors; ++s) {
        add_quad(t, at(r, s), at(r + 1, s), at(r + 1, s + 1), at(r, s + 1));
      }
    }
    finish(t, sphere_);
  }
}

const std::vector<Renderer::Triangle>& Renderer::mesh(const Shape& shape) {
  switch (shape.type) {
    case ShapeType::Box:
      return box_;
    case ShapeType::Sphere:
      return sphere_;
    case ShapeType::Cylinder:
      return cylinder_;
  }
  return box_;
}

void Renderer::draw_ground(const sdk::CameraInfo& cam, const Eigen::Isometry3d& x, cv::Mat& out) {
  const cv::Vec3b sky(18, 14, 12);
  const Colour& gc = scene_.ground.colour;
  const cv::Vec3b floor(gc.b, gc.g, gc.r);
  const cv::Vec3b crater_floor(static_cast<std::uint8_t>(gc.b * 0.55),
                               static_cast<std::uint8_t>(gc.g * 0.55),
                               static_cast<std::uint8_t>(gc.r * 0.55));
  const cv::Vec3b crater_wall(static_cast<std::uint8_t>(gc.b * 0.35),
                              static_cast<std::uint8_t>(gc.g * 0.35),
                              static_cast<std::uint8_t>(gc.r * 0.35));
  const Eigen::Vector3d o = x.translation();
  const Eigen::Matrix3d r = x.linear();
  const Eigen::Vector3d right = -r.col(1) / cam.fx;  // per pixel of u
  const Eigen::Vector3d down = -r.col(2) / cam.fy;   // per pixel of v
  const Eigen::Vector3d ahead = r.col(0) - cam.cx * right - cam.cy * down;
  for (int v = 0; v < cam.height; ++v) {
    auto* row = out.ptr<cv::Vec3b>(v);
    float* zrow =
        inv_depth_.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(cam.width);
    const Eigen::Vector3d d0 = ahead + v * down;
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d d = d0 + u * right;  // ray with unit depth along the axis
      if (!scene_.ground.present || d.z() > -1e-9) {
        row[u] = sky;
        zrow[u] = 0;
        continue;
      }
      const double t = -o.z() / d.z();
      if (t <= 0) {
        row[u] = sky;
        zrow[u] = 0;
        continue;
      }
      const double px = o.x() + t * d.x(), py = o.y() + t * d.y();
      cv::Vec3b c = floor;
      double depth = t;
      for (const auto& cr : scene_.ground.craters) {
        const double dx = px - cr.centre.x(), dy = py - cr.centre.y();
        if (dx * dx + dy * dy < cr.radius * cr.radius) {
          const double t2 = (-cr.depth - o.z()) / d.z();
          const double qx = o.x() + t2 * d.x() - cr.centre.x(),
                       qy = o.y() + t2 * d.y() - cr.centre.y();
          c = qx * qx + qy * qy < cr.radius * cr.radius ? crater_floor : crater_wall;
          depth = t2;
          break;
        }
      }
      row[u] = c;
      zrow[u] = static_cast<float>(1.0 / depth);
    }
  }
}

void Renderer::render(const std::vector<Item>& items, const sdk::CameraInfo& cam,
                      const Eigen::Isometry3d& x_camera, cv::Mat& out) {
  out.create(cam.height, cam.width, CV_8UC3);
  inv_depth_.assign(static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height),
                    0.f);
  draw_ground(cam, x_camera, out);
  const Eigen::Isometry3d world_to_cam = x_camera.inverse();
  const float fx = static_cast<float>(cam.fx), fy = static_cast<float>(cam.fy);
  const float cx = static_cast<float>(cam.cx), cy = static_cast<float>(cam.cy);

  struct V {
    float u, v, w;  // pixel coordinates and 1/depth
  };
  const auto project = [&](const Vector3f& c) {
    return V{cx + fx * (-c.y() / c.x()), cy + fy * (-c.z() / c.x()), 1.f / c.x()};
  };
  const auto raster = [&](const V& a, const V& b, const V& c, const cv::Vec3b& colour) {
    const float area = (b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u);
    if (std::abs(area) < 1e-9f) return;
    const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({a.u, b.u, c.u}))));
    const int u1 = std::min(cam.width - 1, static_cast<int>(std::floor(std::max({a.u, b.u, c.u}))));
    const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({a.v, b.v, c.v}))));
    const int v1 =
        std::min(cam.height - 1, static_cast<int>(std::floor(std::max({a.v, b.v, c.v}))));
    const float inv = 1.f / area;
    for (int v = v0; v <= v1; ++v) {
      auto* row = out.ptr<cv::Vec3b>(v);
      float* zrow =
          inv_depth_.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(cam.width);
      const float pv = static_cast<float>(v);
      for (int u = u0; u <= u1; ++u) {
        const float pu = static_cast<float>(u);
        const float w0 = ((b.u - pu) * (c.v - pv) - (b.v - pv) * (c.u - pu)) * inv;
        const float w1 = ((c.u - pu) * (a.v - pv) - (c.v - pv) * (a.u - pu)) * inv;
        const float w2 = 1.f - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float z = w0 * a.w + w1 * b.w + w2 * c.w;
        if (z > zrow[u]) {
          zrow[u] = z;
          row[u] = colour;
        }
      }
    }
  };

  for (const auto& item : items) {
    const Eigen::Isometry3d to_cam = world_to_cam * item.pose;
    // Cull whole solids behind the camera or outside the view.
    const Eigen::Vector3d centre = to_cam.translation();
    const double reach = item.shape->half.norm();
    if (centre.x() + reach < kNear) continue;
    const Eigen::Matrix3f rot = to_cam.linear().cast<float>();
    const Vector3f t = to_cam.translation().cast<float>();
    const Vector3f scale = item.shape->half.cast<float>();
    const Eigen::Matrix3d world_rot = item.pose.linear();
    for (const auto& tri : mesh(*item.shape)) {
      const Vector3f a = rot * tri.a.cwiseProduct(scale) + t;
      const Vector3f b = rot * tri.b.cwiseProduct(scale) + t;
      const Vector3f c = rot * tri.c.cwiseProduct(scale) + t;
      // Normals of a scaled solid: scale by the inverse.
      const Vector3f n_local = tri.normal.cwiseQuotient(scale).normalized();
      const Vector3f n_cam = rot * n_local;
      if (n_cam.dot(a) >= 0) continue;  // facing away
      const cv::Vec3b colour = shade(item.shape->colour, world_rot * n_local.cast<double>());
      std::array<Vector3f, 4> poly;
      int count = 0;
      const std::array<Vector3f, 3> in{a, b, c};
      for (int i = 0; i < 3; ++i) {
        const Vector3f& p = in[static_cast<std::size_t>(i)];
        const Vector3f& q = in[static_cast<std::size_t>((i + 1) % 3)];
        const bool p_in = p.x() >= kNear, q_in = q.x() >= kNear;
        if (p_in) poly[static_cast<std::size_t>(count++)] = p;
        if (p_in != q_in && count < 4) {
          const float s = (kNear - p.x()) / (q.x() - p.x());
          poly[static_cast<std::size_t>(count++)] = p + s * (q - p);
        }
      }
      if (count < 3) continue;
      const V p0 = project(poly[0]);
      for (int i = 1; i + 1 < count; ++i) {
        raster(p0, project(poly[static_cast<std::size_t>(i)]),
               project(poly[static_cast<std::size_t>(i + 1)]), colour);
      }
    }
  }
}

}  // namespace rhr::plugins::simbody
