#include "gmm.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace rhr::learn {

namespace {

constexpr double kLog2Pi = 1.8378770664093454835606594728112;

void check_data(const Eigen::MatrixXd& X, int k) {
  if (X.cols() == 0 || X.rows() == 0) throw GmmError("no data points");
  if (!X.allFinite()) throw GmmError("data contain NaN or infinite values");
  if (k < 1) throw GmmError("the number of components must be at least 1");
  if (X.cols() < k) {
    throw GmmError(std::to_string(X.cols()) + " points cannot support " + std::to_string(k) +
                   " components");
  }
}

// out[i] = c - |Linv (x_i - mu)|^2 / 2 over the columns of X, with D known at compile time
// for the common small dimensions: the loops unroll and nothing is packed or allocated.
template <int D>
void log_gauss_kernel(const double* X, Eigen::Index n, const double* linv, const double* mu,
                      double c, double* out, Eigen::Index out_stride) {
  for (Eigen::Index i = 0; i < n; ++i) {
    const double* x = X + i * D;
    double diff[D];
    for (int r = 0; r < D; ++r) diff[r] = x[r] - mu[r];
    double q = 0;
    for (int r = 0; r < D; ++r) {
      double s = 0;
      for (int j = 0; j <= r; ++j) s += linv[r * D + j] * diff[j];
      q += s * s;
    }
    out[i * out_stride] = c - 0.5 * q;
  }
}

// log N(x; mu, Sigma) for every column of X, into `out`. Returns false when Sigma is not
// positive definite.
bool log_gauss_rows(const Eigen::MatrixXd& X, const Eigen::VectorXd& mu, const Eigen::MatrixXd& cov,
                    Eigen::MatrixXd& work,
                    Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> out) {
  Eigen::LLT<Eigen::MatrixXd> llt(cov);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd& L = llt.matrixLLT();
  const Eigen::Index d = L.rows();
  double log_det = 0;
  for (Eigen::Index i = 0; i < d; ++i) log_det += 2 * std::log(L(i, i));
  const double c = -0.5 * (static_cast<double>(d) * kLog2Pi + log_det);
  // Row-major inverse factor, for the kernels.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> linv =
      llt.matrixL().solve(Eigen::MatrixXd::Identity(d, d));
  const Eigen::Index n = X.cols(), stride = out.innerStride();
  switch (d) {
#define RHR_GMM_KERNEL(DIM)                                                            \
  case DIM:                                                                            \
    log_gauss_kernel<DIM>(X.data(), n, linv.data(), mu.data(), c, out.data(), stride); \
    return true;
    RHR_GMM_KERNEL(1)
    RHR_GMM_KERNEL(2)
    RHR_GMM_KERNEL(3)
    RHR_GMM_KERNEL(4)
    RHR_GMM_KERNEL(5)
    RHR_GMM_KERNEL(6)
    RHR_GMM_KERNEL(7)
    RHR_GMM_KERNEL(8)
    RHR_GMM_KERNEL(14)
#undef RHR_GMM_KERNEL
    default:
      break;
  }
  work.noalias() = linv * X;
  work.colwise() -= linv * mu;
  out = (c - 0.5 * work.colwise().squaredNorm().array()).matrix();
  return true;
}

// Weighted first and second moments of the columns of X: s1 = sum w x, s2 = sum w x x^T.
template <int D>
void moments_kernel(const double* X, Eigen::Index n, const double* w, double* s1, double* s2) {
  double a[D] = {};
  double b[D * D] = {};
  for (Eigen::Index i = 0; i < n; ++i) {
    const double* x = X + i * D;
    const double wi = w[i];
    for (int r = 0; r < D; ++r) {
      const double wx = wi * x[r];
      a[r] += wx;
      for (int j = 0; j <= r; ++j) b[r * D + j] += wx * x[j];
    }
  }
  for (int r = 0; r < D; ++r) {
    s1[r] = a[r];
    for (int j = 0; j <= r; ++j) s2[r * D + j] = s2[j * D + r] = b[r * D + j];
  }
}

void weighted_moments(const Eigen::MatrixXd& X, const double* w, Eigen::MatrixXd& weighted,
                      Eigen::VectorXd& s1, Eigen::MatrixXd& s2) {
  const Eigen::Index d = X.rows(), n = X.cols();
  s1.resize(d);
  s2.resize(d, d);
  switch (d) {
#define RHR_GMM_MOMENTS(DIM)                                   \
  case DIM:                                                    \
    moments_kernel<DIM>(X.data(), n, w, s1.data(), s2.data()); \
    return;
    RHR_GMM_MOMENTS(1)
    RHR_GMM_MOMENTS(2)
    RHR_GMM_MOMENTS(3)
    RHR_GMM_MOMENTS(4)
    RHR_GMM_MOMENTS(5)
    RHR_GMM_MOMENTS(6)
    RHR_GMM_MOMENTS(7)
    RHR_GMM_MOMENTS(8)
    RHR_GMM_MOMENTS(14)
#undef RHR_GMM_MOMENTS
    default:
      break;
  }
  weighted = X.array().rowwise() * Eigen::Map<const Eigen::RowVectorXd>(w, n).array();
  s1 = weighted.rowwise().sum();
  s2 = weighted * X.transpose();
}

}  // namespace

std::vector<int> kmeans(const Eigen::MatrixXd& X, int k, int max_iter, std::uint64_t seed) {
  check_data(X, k);
  const Eigen::Index n = X.cols();
  std::mt19937_64 rng(seed);
  // k-means++: each next centre drawn with probability proportional to D(x)^2.
  Eigen::MatrixXd centres(X.rows(), k);
  std::uniform_int_distribution<Eigen::Index> pick(0, n - 1);
  centres.col(0) = X.col(pick(rng));
  Eigen::VectorXd d2 = (X.colwise() - centres.col(0)).colwise().squaredNorm().transpose();
  for (int c = 1; c < k; ++c) {
    const double total = d2.sum();
    Eigen::Index chosen = 0;
    if (total <= 0) {
      chosen = pick(rng);  // every point is already a centre: any will do
    } else {
      double r = std::uniform_real_distribution<double>(0, total)(rng);
      for (chosen = 0; chosen < n - 1; ++chosen) {
        r -= d2[chosen];
        if (r <= 0) break;
      }
    }
    centres.col(c) = X.col(chosen);
    d2 = d2.cwiseMin((X.colwise() - centres.col(c)).colwise().squaredNorm().transpose());
  }
  std::vector<int> labels(static_cast<std::size_t>(n), -1);
  Eigen::MatrixXd sums(X.rows(), k);
  Eigen::VectorXi counts(k);
  for (int it = 0; it < max_iter; ++it) {
    bool changed = false;
    // ||x - c||^2 = ||x||^2 - 2 c.x + ||c||^2; ||x||^2 is common to all c.
    const Eigen::MatrixXd cross = centres.transpose() * X;  // K × N
    const Eigen::VectorXd cn = centres.colwise().squaredNorm().transpose();
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Index best = 0;
      (cn - 2 * cross.col(i)).minCoeff(&best);
      if (labels[static_cast<std::size_t>(i)] != best) {
        labels[static_cast<std::size_t>(i)] = static_cast<int>(best);
        changed = true;
      }
    }
    if (!changed) break;
    sums.setZero();
    counts.setZero();
    for (Eigen::Index i = 0; i < n; ++i) {
      sums.col(labels[static_cast<std::size_t>(i)]) += X.col(i);
      ++counts[labels[static_cast<std::size_t>(i)]];
    }
    for (int c = 0; c < k; ++c) {
      if (counts[c] > 0) {
        centres.col(c) = sums.col(c) / counts[c];
      } else {
        // An empty cluster takes the point farthest from its centre.
        Eigen::Index far = 0;
        Eigen::VectorXd dist(n);
        for (Eigen::Index i = 0; i < n; ++i) {
          dist[i] = (X.col(i) - centres.col(labels[static_cast<std::size_t>(i)])).squaredNorm();
        }
        dist.maxCoeff(&far);
        centres.col(c) = X.col(far);
      }
    }
  }
  return labels;
}

double mean_log_likelihood(const Gmm& g, const Eigen::MatrixXd& X) {
  const Eigen::Index K = static_cast<Eigen::Index>(g.k());
  Eigen::MatrixXd logp(K, X.cols()), work;
  for (Eigen::Index k = 0; k < K; ++k) {
    if (!log_gauss_rows(X, g.means.col(k), g.covs[static_cast<std::size_t>(k)], work,
                        logp.row(k))) {
      return -std::numeric_limits<double>::infinity();
    }
    logp.row(k).array() += std::log(g.priors[k]);
  }
  const Eigen::RowVectorXd mx = logp.colwise().maxCoeff();
  const Eigen::RowVectorXd lse =
      mx.array() + (logp.rowwise() - mx).array().exp().colwise().sum().log();
  return lse.mean();
}

EmResult fit_gmm(const Eigen::MatrixXd& X, const EmOptions& opt, const Eigen::VectorXd& phase,
                 const EmProgress& progress) {
  check_data(X, opt.k);
  if (!(opt.reg >= 0) || !std::isfinite(opt.reg)) throw GmmError("regularisation must be >= 0");
  if (opt.max_iter < 1) throw GmmError("the iteration cap must be at least 1");
  const Eigen::Index D = X.rows(), N = X.cols(), K = opt.k;

  // Initial responsibilities from hard labels.
  std::vector<int> labels(static_cast<std::size_t>(N));
  if (opt.init == GmmInit::TimeBins) {
    if (phase.size() != N) throw GmmError("time-binned start needs one phase value per point");
    for (Eigen::Index i = 0; i < N; ++i) {
      const double p = std::clamp(phase[i], 0.0, 1.0);
      labels[static_cast<std::size_t>(i)] =
          std::min<int>(opt.k - 1, static_cast<int>(p * static_cast<double>(opt.k)));
    }
  } else {
    labels = kmeans(X, opt.k, opt.kmeans_iter, opt.seed);
  }
  // Responsibilities and log-densities are K × N, row-major so that each component's
  // row is contiguous for the M-step's weighted sums.
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMajor resp = RowMajor::Zero(K, N);
  for (Eigen::Index i = 0; i < N; ++i) resp(labels[static_cast<std::size_t>(i)], i) = 1;

  // Centred once on the data's mean, so the one-pass weighted moments below stay accurate.
  const Eigen::VectorXd centre = X.rowwise().mean();
  const Eigen::MatrixXd Xc = X.colwise() - centre;
  const Eigen::VectorXd spread = Xc.rowwise().squaredNorm() / static_cast<double>(N);
  // Scale-aware floor, so constant columns and repeated points keep a usable covariance.
  const double floor = std::max(opt.reg, 1e-10 * std::max(spread.maxCoeff(), 1e-300));

  EmResult r;
  Gmm& g = r.gmm;
  g.priors.resize(K);
  g.means.resize(D, K);
  g.covs.assign(static_cast<std::size_t>(K), Eigen::MatrixXd::Identity(D, D));
  RowMajor logp(K, N);
  std::mt19937_64 rng(opt.seed ^ 0x9e3779b97f4a7c15ull);
  double previous = -std::numeric_limits<double>::infinity();

  std::vector<Eigen::VectorXd> s1(static_cast<std::size_t>(K));
  std::vector<Eigen::MatrixXd> s2(static_cast<std::size_t>(K)),
      scratch(static_cast<std::size_t>(K));
  std::vector<Eigen::MatrixXd> work(static_cast<std::size_t>(K));

  auto m_step = [&] {
    const Eigen::VectorXd nk = resp.rowwise().sum();
    for (Eigen::Index k = 0; k < K; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      if (nk[k] >= 1e-8 * static_cast<double>(N) + 1e-12) {
        weighted_moments(Xc, resp.row(k).data(), scratch[kk], s1[kk], s2[kk]);
      }
    }
    for (Eigen::Index k = 0; k < K; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      if (nk[k] < 1e-8 * static_cast<double>(N) + 1e-12) {
        // A collapsed component restarts on a random point with the data's spread.
        const Eigen::Index i = std::uniform_int_distribution<Eigen::Index>(0, N - 1)(rng);
        g.means.col(k) = X.col(i);
        g.covs[kk] = Eigen::MatrixXd((spread.array() + floor).matrix().asDiagonal());
        g.priors[k] = 1.0 / static_cast<double>(N);
        continue;
      }
      g.priors[k] = nk[k] / static_cast<double>(N);
      const Eigen::VectorXd m = s1[kk] / nk[k];
      Eigen::MatrixXd cov = s2[kk] / nk[k] - m * m.transpose();
      cov = 0.5 * (cov + cov.transpose());
      cov.diagonal().array() += floor;
      g.covs[kk] = cov;
      g.means.col(k) = m + centre;
    }
    g.priors /= g.priors.sum();
  };

  Eigen::RowVectorXd mx(N), total(N), inv_total(N);
  m_step();
  for (int it = 1; it <= opt.max_iter; ++it) {
    // E-step with log-sum-exp.
    for (Eigen::Index k = 0; k < K; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      auto& cov = g.covs[kk];
      const Eigen::VectorXd mk = g.means.col(k) - centre;
      if (!log_gauss_rows(Xc, mk, cov, work[kk], logp.row(k))) {
        cov.diagonal().array() += std::max(floor, 1e-6 * cov.diagonal().cwiseAbs().maxCoeff());
        if (!log_gauss_rows(Xc, mk, cov, work[kk], logp.row(k))) {
          cov = Eigen::MatrixXd((spread.array() + floor).matrix().asDiagonal());
          log_gauss_rows(Xc, mk, cov, work[kk], logp.row(k));
        }
      }
      logp.row(k).array() += std::log(g.priors[k]);
    }
    // Row by row: each row is contiguous, so every pass streams through memory.
    mx = logp.row(0);
    for (Eigen::Index k = 1; k < K; ++k) mx = mx.cwiseMax(logp.row(k));
    for (Eigen::Index k = 0; k < K; ++k) resp.row(k) = (logp.row(k) - mx).array().exp().matrix();
    total = resp.row(0);
    for (Eigen::Index k = 1; k < K; ++k) total += resp.row(k);
    const double ll = (mx.array() + total.array().log()).mean();
    inv_total = total.cwiseInverse();
    for (Eigen::Index k = 0; k < K; ++k) resp.row(k).array() *= inv_total.array();
    r.iterations = it;
    r.mean_log_likelihood = ll;
    if (progress && !progress(it, ll)) throw std::runtime_error("cancelled");
    if (std::abs(ll - previous) < opt.tol) {
      r.converged = true;
      break;
    }
    previous = ll;
    m_step();
  }
  r.mean_log_likelihood = mean_log_likelihood(g, X);
  return r;
}

double bic(const Gmm& g, const Eigen::MatrixXd& X) {
  const double D = static_cast<double>(g.dim()), K = static_cast<double>(g.k());
  const double params = (K - 1) + K * D + K * D * (D + 1) / 2;
  const double n = static_cast<double>(X.cols());
  return -2 * mean_log_likelihood(g, X) * n + params * std::log(n);
}

EmResult fit_gmm_bic(const Eigen::MatrixXd& X, int k_max, EmOptions options,
                     const Eigen::VectorXd& phase, const EmProgress& progress) {
  if (k_max < 1) throw GmmError("the largest K for BIC must be at least 1");
  EmResult best;
  double best_bic = std::numeric_limits<double>::infinity();
  for (int k = 1; k <= std::min<int>(k_max, static_cast<int>(X.cols())); ++k) {
    options.k = k;
    EmResult r = fit_gmm(X, options, phase, progress);
    const double b = bic(r.gmm, X);
    if (b < best_bic) {
      best_bic = b;
      best = std::move(r);
    }
  }
  return best;
}

}  // namespace rhr::learn
