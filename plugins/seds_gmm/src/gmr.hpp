#pragma once
// Gaussian mixture regression (seed eqs. 4.6-4.7): the velocity field of a GMM over
// [x; xdot] as a state-weighted sum of linear systems, with its conditional covariance.

#include <Eigen/Core>
#include <vector>

#include "gmm.hpp"

namespace rhr::learn {

/// Precomputes everything a query needs, so that velocity() allocates nothing.
class Gmr {
 public:
  /// `joint` is over [x; xdot] (2D dimensions); the first `in_dim` are the inputs.
  Gmr(const Gmm& joint, std::size_t in_dim);
  /// From linear systems directly: xdot = sum_k h_k(x) (A_k x + b_k), h from the state
  /// marginal N(x; mu_k, Sigma_k) and priors (SEDS models are stored this way).
  Gmr(const Eigen::VectorXd& priors, const Eigen::MatrixXd& mu_x,
      const std::vector<Eigen::MatrixXd>& sigma_x, const std::vector<Eigen::MatrixXd>& A,
      const Eigen::MatrixXd& b);

  std::size_t in_dim() const { return d_; }
  std::size_t out_dim() const { return o_; }
  std::size_t components() const { return k_; }

  /// E[xdot | x]; x must have in_dim() entries, out must have out_dim() (no check).
  void velocity(const double* x, double* out) const;
  Eigen::VectorXd velocity(const Eigen::VectorXd& x) const;
  /// Conditional covariance of xdot given x (the joint form only; zero otherwise).
  Eigen::MatrixXd covariance(const Eigen::VectorXd& x) const;
  /// The weights h_k(x).
  Eigen::VectorXd weights(const Eigen::VectorXd& x) const;

  /// A_k of component k (out × in), and b_k (out).
  const Eigen::MatrixXd& A(std::size_t k) const { return A_[k]; }
  Eigen::VectorXd b(std::size_t k) const { return b_.col(static_cast<Eigen::Index>(k)); }

 private:
  void finish();
  std::size_t d_ = 0, o_ = 0, k_ = 0;
  Eigen::VectorXd log_weight_;             // log prior - log normaliser, per component
  Eigen::MatrixXd mu_;                     // d × K
  std::vector<Eigen::MatrixXd> linv_;      // inverse Cholesky factors of Sigma_x (d × d)
  std::vector<Eigen::MatrixXd> A_;         // o × d
  Eigen::MatrixXd b_;                      // o × K
  std::vector<Eigen::MatrixXd> cond_cov_;  // o × o, Sigma_yy - Sigma_yx Sigma_x^-1 Sigma_xy
  std::vector<double> packed_;             // row-major linv, A and b, for the hot loop
};

}  // namespace rhr::learn
