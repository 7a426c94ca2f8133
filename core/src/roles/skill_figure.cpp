#include "skill_figure.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace rhr::core {
namespace {

std::string f1(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", std::isfinite(v) ? v : 0.0);
  return buf;
}

// The policy's path from `x0`: explicit Euler at 10 ms, ending within 1 mm of the
// attractor, after 60 s, or at the first state that is not finite.
std::vector<Eigen::VectorXd> stream(const sdk::Policy& policy, const Eigen::VectorXd& x0,
                                    const Eigen::VectorXd& target) {
  std::vector<Eigen::VectorXd> path{x0};
  Eigen::VectorXd x = x0;
  const double dt = 0.01;
  for (int i = 0; i < 6000; ++i) {
    Eigen::VectorXd v;
    try {
      v = policy.velocity(x);
    } catch (const std::exception&) {
      break;
    }
    if (v.size() != x.size() || !v.allFinite()) break;
    x += dt * v;
    if (i % 5 == 0) path.push_back(x);
    if ((x.head(std::min<Eigen::Index>(3, x.size())) -
         target.head(std::min<Eigen::Index>(3, x.size())))
            .norm() < 1e-3)
      break;
  }
  path.push_back(x);
  return path;
}

}  // namespace

std::string skill_svg(const sdk::SkillModel& model, const sdk::Policy& policy) {
  const auto d = static_cast<Eigen::Index>(model.dimension());
  if (d < 2 || model.target.size() != d || policy.dimension() != model.dimension()) return "";
  const int planes = d >= 3 ? 2 : 1;  // x–y, and x–z when there is a z
  // Start points: every centre, and the attractor moved along each axis.
  std::vector<Eigen::VectorXd> starts;
  for (const auto& m : model.means) {
    if (m.size() == 2 * d) starts.push_back(m.head(d));
  }
  double reach = 0.05;
  for (const auto& s : starts) {
    reach = std::max(reach, (s.head(std::min<Eigen::Index>(3, d)) -
                             model.target.head(std::min<Eigen::Index>(3, d)))
                                .norm());
  }
  for (Eigen::Index axis = 0; axis < std::min<Eigen::Index>(3, d); ++axis) {
    for (double sign : {-1.0, 1.0}) {
      Eigen::VectorXd s = model.target;
      s[axis] += sign * reach;
      starts.push_back(s);
    }
  }
  std::vector<std::vector<Eigen::VectorXd>> paths;
  for (const auto& s : starts) paths.push_back(stream(policy, s, model.target));

  const double panel = 300, pad = 36;
  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" role=\"img\" aria-label=\"Skill " +
                    std::string("model and policy\" width=\"") + f1(planes * (panel + 2 * pad)) +
                    "\" height=\"" + f1(panel + 2 * pad) + "\">\n";
  for (int plane = 0; plane < planes; ++plane) {
    const Eigen::Index a = 0, b = plane == 0 ? 1 : 2;
    double lo_a = model.target[a], hi_a = lo_a, lo_b = model.target[b], hi_b = lo_b;
    for (const auto& p : paths) {
      for (const auto& x : p) {
        lo_a = std::min(lo_a, x[a]);
        hi_a = std::max(hi_a, x[a]);
        lo_b = std::min(lo_b, x[b]);
        hi_b = std::max(hi_b, x[b]);
      }
    }
    const double span = std::max({hi_a - lo_a, hi_b - lo_b, 1e-3}) * 1.2;
    const double ca = (lo_a + hi_a) / 2, cb = (lo_b + hi_b) / 2, k = panel / span;
    const double ox = plane * (panel + 2 * pad) + pad;
    const auto px = [&](double v) { return ox + panel / 2 + (v - ca) * k; };
    const auto py = [&](double v) { return pad + panel / 2 - (v - cb) * k; };
    const std::string clip = "skill-panel-" + std::to_string(plane);
    svg += "<clipPath id=\"" + clip + "\"><rect x=\"" + f1(ox) + "\" y=\"" + f1(pad) +
           "\" width=\"" + f1(panel) + "\" height=\"" + f1(panel) + "\"/></clipPath>\n";
    svg += "<rect x=\"" + f1(ox) + "\" y=\"" + f1(pad) + "\" width=\"" + f1(panel) +
           "\" height=\"" + f1(panel) + "\" fill=\"#fafafa\" stroke=\"#bbb\"/>\n";
    svg += "<g clip-path=\"url(#" + clip + ")\">\n";
    const std::string na = model.state_names.size() > 0 ? model.state_names[0] : "x";
    const std::string nb = model.state_names.size() > static_cast<std::size_t>(b)
                               ? model.state_names[static_cast<std::size_t>(b)]
                               : "y";
    svg += "<text x=\"" + f1(ox + panel / 2) + "\" y=\"" + f1(pad + panel + 24) +
           "\" font-size=\"11\" text-anchor=\"middle\">" + na + " (m, " +
           (model.frame.empty() ? std::string("skill frame") : model.frame) + ")</text><text x=\"" +
           f1(ox - 6) + "\" y=\"" + f1(pad - 8) + "\" font-size=\"11\">" + nb + "</text>\n";
    // One-sigma ellipses of the position part of each Gaussian, in this plane.
    for (std::size_t c = 0; c < model.means.size() && c < model.covariances.size(); ++c) {
      const Eigen::VectorXd& m = model.means[c];
      const Eigen::MatrixXd& cov = model.covariances[c];
      if (m.size() != 2 * d || cov.rows() != 2 * d) continue;
      Eigen::Matrix2d s;
      s << cov(a, a), cov(a, b), cov(b, a), cov(b, b);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(s);
      const Eigen::Vector2d ev = es.eigenvalues().cwiseMax(0);
      const Eigen::Vector2d axis = es.eigenvectors().col(1);
      const double angle = -std::atan2(axis.y(), axis.x()) * 180 / 3.14159265358979;
      svg += "<ellipse cx=\"" + f1(px(m[a])) + "\" cy=\"" + f1(py(m[b])) + "\" rx=\"" +
             f1(std::sqrt(ev[1]) * k) + "\" ry=\"" + f1(std::sqrt(ev[0]) * k) +
             "\" transform=\"rotate(" + f1(angle) + " " + f1(px(m[a])) + " " + f1(py(m[b])) +
             ")\" fill=\"#90caf9\" fill-opacity=\"0.35\" stroke=\"#1565c0\"/>\n";
    }
    for (const auto& p : paths) {
      svg += "<polyline fill=\"none\" stroke=\"#6a1b9a\" stroke-width=\"1.3\" points=\"";
      for (const auto& x : p) svg += f1(px(x[a])) + "," + f1(py(x[b])) + " ";
      svg += "\"/><circle cx=\"" + f1(px(p.front()[a])) + "\" cy=\"" + f1(py(p.front()[b])) +
             "\" r=\"2.5\" fill=\"#6a1b9a\"/>\n";
    }
    svg += "<circle cx=\"" + f1(px(model.target[a])) + "\" cy=\"" + f1(py(model.target[b])) +
           "\" r=\"5\" fill=\"#c62828\"><title>attractor</title></circle>\n</g>\n";
  }
  return svg + "</svg>\n";
}

}  // namespace rhr::core
