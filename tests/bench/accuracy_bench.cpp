// Reproduction accuracy of learned skills, in this literature's standard figures:
// velocity RMSE on the training points, swept error area and DTW distance between each
// demonstration and the reproduction from its start, and the final distance to the target
// (relative to the motion's size; must be < 1e-3). SEDS is measured beside plain GMR of
// the same EM mixture.
//   rhr_bench_accuracy                    generated 2-D and 3-D sets
//   rhr_bench_accuracy FILE.csv [...]     the user's own sets, LASA layout demo,t,x,y,vx,vy
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "bench_report.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/demonstration_io.hpp"
#include "rhr/sdk/learner.hpp"

namespace fs = std::filesystem;
using rhr::sdk::DemonstrationSet;

namespace {

// A generated set: `shape(u, demo)` gives the position at progress u in [0, 1], ending at
// the origin; samples get small noise that fades towards the target.
template <class Shape>
DemonstrationSet generate(int dim, int demos, int points, double noise, std::uint64_t seed,
                          Shape shape) {
  DemonstrationSet set;
  const char* names[] = {"x", "y", "z"};
  for (int i = 0; i < dim; ++i) set.state_names.push_back(names[i]);
  set.frame = "target";
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, noise);
  for (int d = 0; d < demos; ++d) {
    rhr::sdk::Demonstration demo;
    demo.id = d;
    demo.time_s.resize(points);
    demo.position.resize(dim, points);
    for (int i = 0; i < points; ++i) {
      const double u = static_cast<double>(i) / (points - 1);
      demo.time_s[i] = 3.0 * u;
      Eigen::VectorXd p = shape(u, d);
      for (int k = 0; k < dim; ++k) p[k] += g(rng) * (1 - u);
      for (int k = 0; k < dim; ++k) demo.position(k, i) = p[k];
    }
    set.demos.push_back(demo);
  }
  return set;
}

std::vector<std::pair<std::string, DemonstrationSet>> generated_sets() {
  std::vector<std::pair<std::string, DemonstrationSet>> sets;
  auto ease = [](double u) { return 1 - (1 - u) * (1 - u) * (1 - u); };  // slows into the target
  sets.push_back({"angle_2d", generate(2, 5, 400, 0.2, 1, [&](double u, int d) {
                    const double s = 1 - ease(u), a = 1 + 0.06 * (d - 2);
                    Eigen::VectorXd p(2);
                    p << -20 * a * s * (s > 0.5 ? 1.0 : 2 * s),
                        20 * a * (s > 0.5 ? 2 * (s - 0.5) : 0);
                    return p;
                  })});
  sets.push_back({"s_shape_2d", generate(2, 7, 500, 0.3, 2, [&](double u, int d) {
                    const double s = 1 - ease(u), a = 1 + 0.05 * (d - 3);
                    Eigen::VectorXd p(2);
                    p << -30 * a * s, 15 * a * std::sin(2 * M_PI * s) * s;
                    return p;
                  })});
  sets.push_back({"spiral_2d", generate(2, 4, 500, 0.1, 3, [&](double u, int d) {
                    const double s = 1 - ease(u), r = 10 * (1 + 0.08 * d) * s;
                    Eigen::VectorXd p(2);
                    p << r * std::cos(5 * s + 0.2 * d), r * std::sin(5 * s + 0.2 * d);
                    return p;
                  })});
  sets.push_back({"reach_3d", generate(3, 5, 400, 0.002, 4, [&](double u, int d) {
                    const double s = 1 - ease(u), a = 1 + 0.05 * (d - 2);
                    Eigen::VectorXd p(3);  // a hand reaching over an obstacle, metres
                    p << -0.25 * a * s, 0.1 * a * s * s, 0.12 * std::sin(M_PI * s) * a;
                    return p;
                  })});
  sets.push_back({"helix_3d", generate(3, 4, 600, 0.002, 5, [&](double u, int d) {
                    const double s = 1 - ease(u), r = 0.1 * s * (1 + 0.05 * d);
                    Eigen::VectorXd p(3);
                    p << r * std::cos(8 * s), r * std::sin(8 * s), 0.2 * s;
                    return p;
                  })});
  return sets;
}

// Both curves resampled to n points by arc length.
std::vector<Eigen::VectorXd> by_arc_length(const std::vector<Eigen::VectorXd>& c, int n) {
  std::vector<double> len(c.size(), 0);
  for (std::size_t i = 1; i < c.size(); ++i) len[i] = len[i - 1] + (c[i] - c[i - 1]).norm();
  std::vector<Eigen::VectorXd> out;
  std::size_t j = 0;
  for (int k = 0; k < n; ++k) {
    const double target = len.back() * k / (n - 1);
    while (j + 2 < c.size() && len[j + 1] < target) ++j;
    const double seg = len[j + 1] - len[j];
    const double a = seg > 0 ? std::clamp((target - len[j]) / seg, 0.0, 1.0) : 0;
    out.push_back((1 - a) * c[j] + a * c[j + 1]);
  }
  return out;
}

double triangle_area(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const Eigen::VectorXd& c) {
  // 2-D curves are embedded in the plane z = 0.
  Eigen::Vector3d u = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < std::min<Eigen::Index>(3, a.size()); ++i) {
    u[i] = b[i] - a[i];
    v[i] = c[i] - a[i];
  }
  return 0.5 * u.cross(v).norm();
}

// Area swept between two curves: quadrilaterals between corresponding points.
double swept_area(const std::vector<Eigen::VectorXd>& p, const std::vector<Eigen::VectorXd>& q) {
  const auto a = by_arc_length(p, 500), b = by_arc_length(q, 500);
  double area = 0;
  for (std::size_t i = 0; i + 1 < a.size(); ++i) {
    area += triangle_area(a[i], a[i + 1], b[i]) + triangle_area(a[i + 1], b[i + 1], b[i]);
  }
  return area;
}

// Dynamic time warping distance (sum of matched point distances), on curves resampled to
// 300 points so that sampling density does not decide the figure.
double dtw(const std::vector<Eigen::VectorXd>& p, const std::vector<Eigen::VectorXd>& q) {
  const auto a = by_arc_length(p, 300), b = by_arc_length(q, 300);
  const std::size_t n = a.size(), m = b.size();
  std::vector<double> prev(m + 1, INFINITY), cur(m + 1, INFINITY);
  prev[0] = 0;
  for (std::size_t i = 1; i <= n; ++i) {
    cur[0] = INFINITY;
    for (std::size_t j = 1; j <= m; ++j) {
      cur[j] = (a[i - 1] - b[j - 1]).norm() + std::min({prev[j], cur[j - 1], prev[j - 1]});
    }
    std::swap(prev, cur);
  }
  return prev[m] / static_cast<double>(n);
}

struct Figures {
  double rmse = 0, area = 0, dtw = 0, final_rel = 0;
};

Figures evaluate(rhr::sdk::Learner& learner, const DemonstrationSet& set) {
  const auto model = learner.learn(set, nullptr);
  const auto policy = learner.policy(model);
  Figures f;
  double se = 0;
  long count = 0;
  double size = 0;
  for (const auto& d : set.demos) size = std::max(size, (d.position.col(0) - model.target).norm());
  for (const auto& d : set.demos) {
    // Velocity error against the finite-difference velocity of the data.
    for (Eigen::Index i = 0; i + 1 < d.position.cols(); ++i) {
      const Eigen::VectorXd v =
          (d.position.col(i + 1) - d.position.col(i)) / (d.time_s[i + 1] - d.time_s[i]);
      se += (policy->velocity(d.position.col(i)) - v).squaredNorm();
      ++count;
    }
    std::vector<Eigen::VectorXd> demo, rep;
    for (Eigen::Index i = 0; i < d.position.cols(); ++i) demo.push_back(d.position.col(i));
    Eigen::VectorXd x = d.position.col(0);
    const double dt = (d.time_s[d.time_s.size() - 1] - d.time_s[0]) / 1000;
    rep.push_back(x);
    for (int i = 0; i < 200000; ++i) {
      const Eigen::VectorXd k1 = policy->velocity(x);
      x += dt * policy->velocity(x + 0.5 * dt * k1);
      rep.push_back(x);
      if ((x - model.target).norm() < 1e-6 * size) break;
    }
    f.area += swept_area(demo, rep) / static_cast<double>(set.demos.size());
    f.dtw += dtw(demo, rep) / static_cast<double>(set.demos.size());
    f.final_rel = std::max(f.final_rel, (rep.back() - model.target).norm() / size);
  }
  f.rmse = std::sqrt(se / static_cast<double>(count));
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);
  std::vector<std::pair<std::string, DemonstrationSet>> sets;
  if (argc > 1) {
    for (int i = 1; i < argc; ++i) {
      sets.push_back({fs::path(argv[i]).stem().string(),
                      rhr::sdk::read_demonstrations(argv[i], {"x", "y"}, {"vx", "vy"})});
    }
  } else {
    sets = generated_sets();
  }
  rhr::core::SearchPath path;
  path.add(RHR_PLUGIN_DIR, "bench");
  rhr::core::PluginLoader loader(rhr::core::PluginCatalog::discover(path));
  auto make = [&](const std::string& method) {
    auto h = loader.create("seds_gmm", rhr::sdk::Kind::Learner);
    rhr::sdk::Params p;
    p.set("method", method);
    p.set("allow_uncertified", true);  // the GMR peer has no certificate
    p.apply_defaults(h.info().parameters);
    h->configure({}, p);
    return h;
  };
  auto seds = make("seds");
  auto gmr = make("gmr");
  bool all_converged = true;
  for (const auto& [name, set] : sets) {
    const Figures s = evaluate(*seds.as<rhr::sdk::Learner>(), set);
    const Figures g = evaluate(*gmr.as<rhr::sdk::Learner>(), set);
    const std::string bench = "accuracy_" + name;
    rhr::bench::emit(bench, "velocity_rmse", s.rmse, "units/s", "GMR of the same mixture", g.rmse);
    rhr::bench::emit(bench, "swept_error_area", s.area, "units^2", "GMR of the same mixture",
                     g.area);
    rhr::bench::emit(bench, "dtw_distance", s.dtw, "units", "GMR of the same mixture", g.dtw);
    rhr::bench::emit(bench, "final_distance_relative", s.final_rel, "1", "GMR of the same mixture",
                     g.final_rel);
    all_converged = all_converged && s.final_rel < 1e-3;
  }
  // Every SEDS reproduction must end within 1e-3 of the motion's size from the target.
  return all_converged ? 0 : 1;
}
