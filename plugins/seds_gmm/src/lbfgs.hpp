#pragma once
// Limited-memory BFGS for smooth unconstrained minimisation.

#include <Eigen/Core>
#include <functional>

namespace rhr::learn {

struct LbfgsOptions {
  int memory = 10;
  int max_iter = 500;
  double grad_tol = 1e-6;  ///< stop when |grad|_inf <= grad_tol * max(1, |f|)
  double f_tol = 1e-10;    ///< stop when the relative decrease of f is below this
  int max_line_search = 40;
};

struct LbfgsResult {
  double f = 0;
  int iterations = 0;
  int evaluations = 0;
  bool converged = false;
};

/// Value and gradient at theta; return +inf (or NaN) where the objective is undefined.
using Objective = std::function<double(const Eigen::VectorXd& theta, Eigen::VectorXd& grad)>;
/// Called after each iteration; return false to stop early.
using LbfgsProgress = std::function<bool(int iteration, double f)>;

/// Minimises from theta (updated in place).
LbfgsResult minimise_lbfgs(const Objective& f, Eigen::VectorXd& theta, const LbfgsOptions& options,
                           const LbfgsProgress& progress = nullptr);

}  // namespace rhr::learn
