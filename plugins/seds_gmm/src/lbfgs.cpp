#include "lbfgs.hpp"

#include <cmath>
#include <deque>

namespace rhr::learn {

LbfgsResult minimise_lbfgs(const Objective& f, Eigen::VectorXd& theta, const LbfgsOptions& opt,
                           const LbfgsProgress& progress) {
  LbfgsResult r;
  const Eigen::Index n = theta.size();
  Eigen::VectorXd g(n), g_new(n), x_new(n), dir(n);
  double fx = f(theta, g);
  ++r.evaluations;
  if (!std::isfinite(fx)) {
    r.f = fx;
    return r;
  }
  std::deque<Eigen::VectorXd> S, Y;
  std::deque<double> rho;
  for (int it = 1; it <= opt.max_iter; ++it) {
    if (g.lpNorm<Eigen::Infinity>() <= opt.grad_tol * std::max(1.0, std::abs(fx))) {
      r.converged = true;
      break;
    }
    // Two-loop recursion for the quasi-Newton direction.
    dir = -g;
    std::vector<double> alpha(S.size());
    for (std::size_t i = S.size(); i-- > 0;) {
      alpha[i] = rho[i] * S[i].dot(dir);
      dir -= alpha[i] * Y[i];
    }
    if (!S.empty()) dir *= S.back().dot(Y.back()) / Y.back().squaredNorm();
    for (std::size_t i = 0; i < S.size(); ++i) {
      const double beta = rho[i] * Y[i].dot(dir);
      dir += (alpha[i] - beta) * S[i];
    }
    double slope = g.dot(dir);
    if (!(slope < 0)) {  // not a descent direction: restart from steepest descent
      S.clear();
      Y.clear();
      rho.clear();
      dir = -g;
      slope = -g.squaredNorm();
    }
    // Backtracking line search (Armijo), first step scaled on the first iteration.
    double step =
        S.empty() ? std::min(1.0, 1.0 / std::max(1e-12, g.lpNorm<Eigen::Infinity>())) : 1.0;
    double f_new = 0;
    bool accepted = false;
    for (int ls = 0; ls < opt.max_line_search; ++ls) {
      x_new = theta + step * dir;
      f_new = f(x_new, g_new);
      ++r.evaluations;
      if (std::isfinite(f_new) && f_new <= fx + 1e-4 * step * slope) {
        accepted = true;
        break;
      }
      step *= 0.5;
    }
    if (!accepted) break;  // no progress possible along any tried step
    const Eigen::VectorXd s = x_new - theta, y = g_new - g;
    const double sy = s.dot(y);
    if (sy > 1e-12 * s.norm() * y.norm()) {  // keep the curvature pairs that keep H positive
      S.push_back(s);
      Y.push_back(y);
      rho.push_back(1.0 / sy);
      if (static_cast<int>(S.size()) > opt.memory) {
        S.pop_front();
        Y.pop_front();
        rho.pop_front();
      }
    }
    const double decrease = fx - f_new;
    theta = x_new;
    g = g_new;
    fx = f_new;
    r.iterations = it;
    if (progress && !progress(it, fx)) break;
    if (decrease <= opt.f_tol * std::max(1.0, std::abs(fx))) {
      r.converged = true;
      break;
    }
  }
  r.f = fx;
  return r;
}

}  // namespace rhr::learn
