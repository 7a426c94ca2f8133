#pragma once
// Stable Estimator of Dynamical Systems (Khansari-Zadeh & Billard, IEEE T-RO 2011): a
// mixture of linear systems xdot = sum_k h_k(x) A_k (x - x*), each A_k with a negative
// definite symmetric part, which makes x* globally asymptotically stable. The constraints
// hold by construction: A_k = -(B_k B_k^T + eps I) + (C_k - C_k^T).

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "gmm.hpp"
#include "lbfgs.hpp"

namespace rhr::learn {

enum class SedsObjective { Likelihood, Mse };

struct SedsOptions {
  SedsObjective objective = SedsObjective::Likelihood;
  int max_iter = 300;       ///< L-BFGS iterations
  double tolerance = 1e-9;  ///< relative objective decrease that ends the optimisation
};

/// A learned SEDS model in the frame of the data, with its attractor.
struct SedsModel {
  Eigen::VectorXd target;              ///< x*, D
  Eigen::VectorXd priors;              ///< K
  Eigen::MatrixXd mu;                  ///< D × K, state means (data frame)
  std::vector<Eigen::MatrixXd> sigma;  ///< K × (D × D), state covariances
  std::vector<Eigen::MatrixXd> A;      ///< K × (D × D), each with A + A^T negative definite
  std::vector<Eigen::MatrixXd> noise;  ///< K × (D × D), covariance of xdot given x
  double objective = 0;                ///< final objective value (per point)
  int iterations = 0;

  /// The largest eigenvalue of A_k + A_k^T, per component (the stability certificate).
  std::vector<double> stability_margins() const;
  /// The equivalent mixture over [x; xdot] (2D dimensions), for GMR and storage.
  Gmm joint() const;
};

using SedsProgress = std::function<bool(int iteration, double objective)>;

/// Optimises a SEDS model from an EM solution `init` over [x; xdot] (2D dimensions). X and
/// Xd are D × N states and velocities; `target` is the attractor x*.
SedsModel fit_seds(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Xd,
                   const Eigen::VectorXd& target, const Gmm& init, const SedsOptions& options,
                   const SedsProgress& progress = nullptr);

/// Velocity of a SEDS model at x.
Eigen::VectorXd seds_velocity(const SedsModel& m, const Eigen::VectorXd& x);

namespace detail {
/// Number of optimisation parameters of a SEDS model (for gradient checks).
Eigen::Index seds_parameter_count(Eigen::Index dim, Eigen::Index components,
                                  SedsObjective objective);
/// The objective and its analytic gradient at `theta`, on data already centred on the
/// target and scaled (what fit_seds optimises).
double seds_objective(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Xd, Eigen::Index components,
                      SedsObjective objective, const Eigen::VectorXd& theta, Eigen::VectorXd& grad);
}  // namespace detail

}  // namespace rhr::learn
