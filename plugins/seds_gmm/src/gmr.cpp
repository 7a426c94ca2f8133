#include "gmr.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <limits>

namespace rhr::learn {

namespace {
constexpr double kLog2Pi = 1.8378770664093454835606594728112;
}

Gmr::Gmr(const Gmm& joint, std::size_t in_dim) {
  const std::size_t D = joint.dim();
  if (in_dim == 0 || in_dim >= D) throw GmmError("GMR needs 0 < input dimension < model dimension");
  d_ = in_dim;
  o_ = D - in_dim;
  k_ = joint.k();
  const auto d = static_cast<Eigen::Index>(d_), o = static_cast<Eigen::Index>(o_);
  mu_ = joint.means.topRows(d);
  b_.resize(o, static_cast<Eigen::Index>(k_));
  log_weight_.resize(static_cast<Eigen::Index>(k_));
  for (std::size_t k = 0; k < k_; ++k) {
    const Eigen::MatrixXd& S = joint.covs[k];
    const Eigen::MatrixXd Sxx = S.topLeftCorner(d, d);
    const Eigen::MatrixXd Syx = S.bottomLeftCorner(o, d);
    Eigen::LLT<Eigen::MatrixXd> llt(Sxx);
    if (llt.info() != Eigen::Success) throw GmmError("a state covariance is not positive definite");
    const Eigen::MatrixXd Sinv = llt.solve(Eigen::MatrixXd::Identity(d, d));
    A_.push_back(Syx * Sinv);
    b_.col(static_cast<Eigen::Index>(k)) = joint.means.col(static_cast<Eigen::Index>(k)).tail(o) -
                                           A_.back() * mu_.col(static_cast<Eigen::Index>(k));
    cond_cov_.push_back(S.bottomRightCorner(o, o) - A_.back() * Syx.transpose());
    const Eigen::MatrixXd L = llt.matrixL();
    linv_.push_back(L.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(d, d)));
    double log_det = 0;
    for (Eigen::Index i = 0; i < d; ++i) log_det += 2 * std::log(L(i, i));
    log_weight_[static_cast<Eigen::Index>(k)] =
        std::log(joint.priors[static_cast<Eigen::Index>(k)]) -
        0.5 * (static_cast<double>(d) * kLog2Pi + log_det);
  }
  finish();
}

Gmr::Gmr(const Eigen::VectorXd& priors, const Eigen::MatrixXd& mu_x,
         const std::vector<Eigen::MatrixXd>& sigma_x, const std::vector<Eigen::MatrixXd>& A,
         const Eigen::MatrixXd& b) {
  k_ = static_cast<std::size_t>(priors.size());
  d_ = static_cast<std::size_t>(mu_x.rows());
  o_ = static_cast<std::size_t>(b.rows());
  if (sigma_x.size() != k_ || A.size() != k_ || static_cast<std::size_t>(b.cols()) != k_ ||
      static_cast<std::size_t>(mu_x.cols()) != k_) {
    throw GmmError("linear-system mixture has inconsistent sizes");
  }
  const auto d = static_cast<Eigen::Index>(d_);
  mu_ = mu_x;
  b_ = b;
  A_ = A;
  log_weight_.resize(static_cast<Eigen::Index>(k_));
  for (std::size_t k = 0; k < k_; ++k) {
    Eigen::LLT<Eigen::MatrixXd> llt(sigma_x[k]);
    if (llt.info() != Eigen::Success) throw GmmError("a state covariance is not positive definite");
    const Eigen::MatrixXd L = llt.matrixL();
    linv_.push_back(L.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(d, d)));
    double log_det = 0;
    for (Eigen::Index i = 0; i < d; ++i) log_det += 2 * std::log(L(i, i));
    log_weight_[static_cast<Eigen::Index>(k)] = std::log(priors[static_cast<Eigen::Index>(k)]) -
                                                0.5 * (static_cast<double>(d) * kLog2Pi + log_det);
    cond_cov_.push_back(Eigen::MatrixXd::Zero(b.rows(), b.rows()));
  }
  finish();
}

void Gmr::finish() {
  // Per component: mu (d), lower-triangular Linv row-major (d*d), A row-major (o*d), b (o).
  packed_.clear();
  for (std::size_t k = 0; k < k_; ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    for (std::size_t i = 0; i < d_; ++i) packed_.push_back(mu_(static_cast<Eigen::Index>(i), kk));
    for (std::size_t i = 0; i < d_; ++i) {
      for (std::size_t j = 0; j < d_; ++j) {
        packed_.push_back(linv_[k](static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)));
      }
    }
    for (std::size_t i = 0; i < o_; ++i) {
      for (std::size_t j = 0; j < d_; ++j) {
        packed_.push_back(A_[k](static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)));
      }
    }
    for (std::size_t i = 0; i < o_; ++i) packed_.push_back(b_(static_cast<Eigen::Index>(i), kk));
  }
}

void Gmr::velocity(const double* x, double* out) const {
  // Two passes over the components: log-weights first (for a stable softmax), then the
  // weighted sum of the linear systems. At most 64 components and 32 dimensions per query.
  constexpr std::size_t kMaxK = 64, kMaxD = 32;
  double logw[kMaxK];
  double diff[kMaxD];
  const std::size_t stride = d_ + d_ * d_ + o_ * d_ + o_;
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < k_ && k < kMaxK; ++k) {
    const double* p = packed_.data() + k * stride;
    for (std::size_t i = 0; i < d_; ++i) diff[i] = x[i] - p[i];
    const double* linv = p + d_;
    double q = 0;
    for (std::size_t i = 0; i < d_; ++i) {
      double s = 0;
      for (std::size_t j = 0; j <= i; ++j) s += linv[i * d_ + j] * diff[j];
      q += s * s;
    }
    logw[k] = log_weight_[static_cast<Eigen::Index>(k)] - 0.5 * q;
    best = std::max(best, logw[k]);
  }
  for (std::size_t i = 0; i < o_; ++i) out[i] = 0;
  double total = 0;
  for (std::size_t k = 0; k < k_ && k < kMaxK; ++k) {
    const double w = std::exp(logw[k] - best);
    total += w;
    const double* p = packed_.data() + k * stride;
    const double* a = p + d_ + d_ * d_;
    const double* bk = a + o_ * d_;
    for (std::size_t i = 0; i < o_; ++i) {
      double s = bk[i];
      for (std::size_t j = 0; j < d_; ++j) s += a[i * d_ + j] * x[j];
      out[i] += w * s;
    }
  }
  for (std::size_t i = 0; i < o_; ++i) out[i] /= total;
}

Eigen::VectorXd Gmr::velocity(const Eigen::VectorXd& x) const {
  if (static_cast<std::size_t>(x.size()) != d_) {
    throw std::invalid_argument("state has " + std::to_string(x.size()) +
                                " entries; the model has " + std::to_string(d_));
  }
  Eigen::VectorXd out(static_cast<Eigen::Index>(o_));
  velocity(x.data(), out.data());
  return out;
}

Eigen::VectorXd Gmr::weights(const Eigen::VectorXd& x) const {
  Eigen::VectorXd lw(static_cast<Eigen::Index>(k_));
  for (std::size_t k = 0; k < k_; ++k) {
    const Eigen::VectorXd diff = linv_[k] * (x - mu_.col(static_cast<Eigen::Index>(k)));
    lw[static_cast<Eigen::Index>(k)] =
        log_weight_[static_cast<Eigen::Index>(k)] - 0.5 * diff.squaredNorm();
  }
  const double m = lw.maxCoeff();
  Eigen::VectorXd w = (lw.array() - m).exp();
  return w / w.sum();
}

Eigen::MatrixXd Gmr::covariance(const Eigen::VectorXd& x) const {
  const Eigen::VectorXd h = weights(x);
  const Eigen::VectorXd mean = velocity(x);
  Eigen::MatrixXd c =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(o_), static_cast<Eigen::Index>(o_));
  for (std::size_t k = 0; k < k_; ++k) {
    const Eigen::VectorXd mk = A_[k] * x + b_.col(static_cast<Eigen::Index>(k));
    c += h[static_cast<Eigen::Index>(k)] * (cond_cov_[k] + mk * mk.transpose());
  }
  return c - mean * mean.transpose();
}

}  // namespace rhr::learn
