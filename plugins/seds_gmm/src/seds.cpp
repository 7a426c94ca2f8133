#include "seds.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

namespace rhr::learn {

namespace {

constexpr double kLog2Pi = 1.8378770664093454835606594728112;
// The smallest contraction rate, in scaled units (sv/sx, about one over the motion's
// duration): large enough that reproductions arrive within a few motion durations even
// where the demonstrations slow to a stop, small enough not to bias the fit.
constexpr double kMargin = 0.05;
// The smallest variance of a state covariance, in scaled units (a standard deviation of 1 %
// of the motion's size). Demonstrations that hardly vary in some direction (the axis of an
// axis-angle orientation is a unit vector, so it does not vary along itself; a wrist that
// turns about one steady axis) leave Σ_k nearly singular. Whoever reads the model recomputes
// A_k = Σ_ẋx Σ_x⁻¹ from the stored mixture (GMR, certify()), and the rounding of that solve
// grows with cond(Σ_k): at cond ~1e9 the recomputed field's zero moved 1e-6 of the task's
// size off the target, which certify() rightly refuses. The floor bounds cond(Σ_k) by ~1e4
// times the data's spread; A_k, and with it the stability, is untouched: only the
// responsibilities h_k(x) get a little wider in those directions.
constexpr double kVarianceFloor = 1e-4;

Eigen::MatrixXd floored(const Eigen::MatrixXd& sigma) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (sigma + sigma.transpose()));
  const Eigen::VectorXd lam = es.eigenvalues().cwiseMax(kVarianceFloor);
  const Eigen::MatrixXd out = es.eigenvectors() * lam.asDiagonal() * es.eigenvectors().transpose();
  return 0.5 * (out + out.transpose());
}

// Lower-triangular matrices packed row by row; `log_diag` stores the diagonal as logs so
// the factor stays a valid Cholesky factor for any parameter value.
void unpack_lower(const double* p, Eigen::Index d, bool log_diag, Eigen::MatrixXd& L) {
  L.setZero(d, d);
  for (Eigen::Index i = 0; i < d; ++i) {
    for (Eigen::Index j = 0; j <= i; ++j) {
      const double v = *p++;
      L(i, j) = (i == j && log_diag) ? std::exp(v) : v;
    }
  }
}

void pack_lower(const Eigen::MatrixXd& L, bool log_diag, double* p) {
  for (Eigen::Index i = 0; i < L.rows(); ++i) {
    for (Eigen::Index j = 0; j <= i; ++j) *p++ = (i == j && log_diag) ? std::log(L(i, j)) : L(i, j);
  }
}

// Gradient with respect to the packed lower factor, given G = dJ/dL (full matrix).
void pack_lower_grad(const Eigen::MatrixXd& G, const Eigen::MatrixXd& L, bool log_diag, double* p) {
  for (Eigen::Index i = 0; i < L.rows(); ++i) {
    for (Eigen::Index j = 0; j <= i; ++j) *p++ = (i == j && log_diag) ? G(i, j) * L(i, j) : G(i, j);
  }
}

struct Layout {
  Eigen::Index d = 0, k = 0;
  bool with_noise = false;
  Eigen::Index tri() const { return d * (d + 1) / 2; }
  Eigen::Index strict() const { return d * (d - 1) / 2; }
  Eigen::Index per() const { return 1 + d + tri() + tri() + strict() + (with_noise ? tri() : 0); }
  Eigen::Index size() const { return per() * k; }
  Eigen::Index alpha(Eigen::Index c) const { return c * per(); }
  Eigen::Index mu(Eigen::Index c) const { return alpha(c) + 1; }
  Eigen::Index L(Eigen::Index c) const { return mu(c) + d; }
  Eigen::Index B(Eigen::Index c) const { return L(c) + tri(); }
  Eigen::Index C(Eigen::Index c) const { return B(c) + tri(); }
  Eigen::Index S(Eigen::Index c) const { return C(c) + strict(); }
};

struct Unpacked {
  Eigen::VectorXd log_prior;
  std::vector<Eigen::MatrixXd> L, B, A, Ls;
  Eigen::MatrixXd mu;
};

Unpacked unpack(const Eigen::VectorXd& th, const Layout& lay, double eps) {
  Unpacked u;
  const Eigen::Index d = lay.d, K = lay.k;
  Eigen::VectorXd a(K);
  for (Eigen::Index c = 0; c < K; ++c) a[c] = th[lay.alpha(c)];
  const double m = a.maxCoeff();
  u.log_prior = (a.array() - m - std::log((a.array() - m).exp().sum())).matrix();
  u.mu.resize(d, K);
  u.L.resize(static_cast<std::size_t>(K));
  u.B.resize(static_cast<std::size_t>(K));
  u.A.resize(static_cast<std::size_t>(K));
  u.Ls.resize(static_cast<std::size_t>(K));
  for (Eigen::Index c = 0; c < K; ++c) {
    const auto cc = static_cast<std::size_t>(c);
    u.mu.col(c) = th.segment(lay.mu(c), d);
    unpack_lower(th.data() + lay.L(c), d, true, u.L[cc]);
    unpack_lower(th.data() + lay.B(c), d, false, u.B[cc]);
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(d, d);
    const double* p = th.data() + lay.C(c);
    for (Eigen::Index i = 1; i < d; ++i) {
      for (Eigen::Index j = 0; j < i; ++j) {
        W(i, j) = *p;
        W(j, i) = -*p;
        ++p;
      }
    }
    u.A[cc] = -(u.B[cc] * u.B[cc].transpose()) + W;
    u.A[cc].diagonal().array() -= eps;
    if (lay.with_noise) unpack_lower(th.data() + lay.S(c), d, true, u.Ls[cc]);
  }
  return u;
}

// dJ/dA -> gradients of B (lower) and C (strictly lower).
void a_gradient(const Eigen::MatrixXd& GA, const Eigen::MatrixXd& B, const Layout& lay,
                Eigen::Index c, Eigen::VectorXd& grad) {
  const Eigen::MatrixXd GB = -(GA + GA.transpose()) * B;
  pack_lower_grad(GB, B, false, grad.data() + lay.B(c));
  double* p = grad.data() + lay.C(c);
  for (Eigen::Index i = 1; i < lay.d; ++i) {
    for (Eigen::Index j = 0; j < i; ++j) *p++ = GA(i, j) - GA(j, i);
  }
}

class SedsCost {
 public:
  SedsCost(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Xd, Layout lay, double eps,
           SedsObjective kind)
      : X_(X), Xd_(Xd), lay_(lay), eps_(eps), kind_(kind) {}

  double operator()(const Eigen::VectorXd& th, Eigen::VectorXd& grad) const {
    // Fixed-size kernels for the dimensions models have (a point, a pose, a coupled pose):
    // the per-point products are then a few unrolled instructions instead of calls on
    // heap-sized matrices, two to three times faster.
    switch (lay_.d) {
      case 1:
        return evaluate<1>(th, grad);
      case 2:
        return evaluate<2>(th, grad);
      case 3:
        return evaluate<3>(th, grad);
      case 4:
        return evaluate<4>(th, grad);
      case 6:
        return evaluate<6>(th, grad);
      case 7:
        return evaluate<7>(th, grad);
      default:
        return evaluate<Eigen::Dynamic>(th, grad);
    }
  }

 private:
  template <int D>
  double evaluate(const Eigen::VectorXd& th, Eigen::VectorXd& grad) const {
    using Vec = Eigen::Matrix<double, D, 1>;
    using Mat = Eigen::Matrix<double, D, D>;
    using Cols = Eigen::Matrix<double, D, Eigen::Dynamic>;
    // One pass over the points, all per-point work in small fixed buffers: no temporaries
    // of the data's size, no packing for tiny matrix products.
    const Eigen::Index d = lay_.d, K = lay_.k, N = X_.cols();
    const double n = static_cast<double>(N);
    const bool lik = kind_ == SedsObjective::Likelihood;
    const Unpacked u = unpack(th, lay_, eps_);
    grad.setZero(th.size());
    const auto ks = static_cast<std::size_t>(K);
    std::vector<Mat> linv(ks), lsinv(ks), A(ks);
    std::vector<Vec> mu(ks);
    std::vector<double> cst(ks);
    for (Eigen::Index c = 0; c < K; ++c) {
      const auto cc = static_cast<std::size_t>(c);
      const Eigen::MatrixXd& L = u.L[cc];
      linv[cc] = L.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(d, d));
      A[cc] = u.A[cc];
      mu[cc] = u.mu.col(c);
      double ld = 0;
      for (Eigen::Index i = 0; i < d; ++i) ld += 2 * std::log(L(i, i));
      cst[cc] = u.log_prior[c] - 0.5 * (static_cast<double>(d) * kLog2Pi + ld);
      if (lik) {
        const Eigen::MatrixXd& Ls = u.Ls[cc];
        lsinv[cc] = Ls.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(d, d));
        double lds = 0;
        for (Eigen::Index i = 0; i < d; ++i) lds += 2 * std::log(Ls(i, i));
        cst[cc] += -0.5 * (static_cast<double>(d) * kLog2Pi + lds);
      }
    }
    // Accumulated per component: dJ/dA, dJ/dmu, the Sigma and S gradient sums, sum of w.
    std::vector<Mat> GA(ks, Mat::Zero(d, d)), VV(ks, Mat::Zero(d, d)), SS(ks, Mat::Zero(d, d));
    std::vector<Vec> Gmu(ks, Vec::Zero(d));
    Eigen::VectorXd W = Eigen::VectorXd::Zero(K), Wh = Eigen::VectorXd::Zero(K);
    Cols V(d, K), Y(d, K), Vs(d, K);
    Eigen::VectorXd lg(K), h(K);
    // Zeroed: GCC cannot see that f and e are set before use on the MSE path only.
    Vec x = Vec::Zero(d), xd = Vec::Zero(d), f = Vec::Zero(d), e = Vec::Zero(d);
    Vec diff = Vec::Zero(d), z = Vec::Zero(d), r = Vec::Zero(d);
    double J = 0;
    for (Eigen::Index i = 0; i < N; ++i) {
      x = X_.col(i);
      xd = Xd_.col(i);
      for (Eigen::Index c = 0; c < K; ++c) {
        const auto cc = static_cast<std::size_t>(c);
        diff = x - mu[cc];
        z.noalias() = linv[cc] * diff;  // the zeros above the diagonal cost less than a branch
        lg[c] = cst[cc] - 0.5 * z.squaredNorm();
        V.col(c).noalias() = linv[cc].transpose() * z;
        Y.col(c).noalias() = A[cc] * x;
        if (lik) {
          r = xd - Y.col(c);
          z.noalias() = lsinv[cc] * r;
          lg[c] -= 0.5 * z.squaredNorm();
          Vs.col(c).noalias() = lsinv[cc].transpose() * z;
        }
      }
      const double mx = lg.maxCoeff();
      h = (lg.array() - mx).exp();
      const double total = h.sum();
      h /= total;
      if (!lik) {
        f.noalias() = Y * h;
        e = f - xd;
        J += 0.5 * e.squaredNorm();
      } else {
        J -= mx + std::log(total);
      }
      for (Eigen::Index c = 0; c < K; ++c) {
        const auto cc = static_cast<std::size_t>(c);
        double w;
        if (!lik) {
          w = h[c] * e.dot(Y.col(c) - f);
          GA[cc].noalias() += (h[c] * e) * x.transpose();
        } else {
          w = -h[c];
          GA[cc].noalias() -= (h[c] * Vs.col(c)) * x.transpose();
          SS[cc].noalias() += h[c] * Vs.col(c) * Vs.col(c).transpose();
          Wh[c] += h[c];
        }
        W[c] += w;
        Gmu[cc] += w * V.col(c);
        VV[cc].noalias() += w * V.col(c) * V.col(c).transpose();
      }
    }
    J /= n;
    W /= n;
    const Eigen::VectorXd prior = u.log_prior.array().exp();
    for (Eigen::Index c = 0; c < K; ++c) {
      const auto cc = static_cast<std::size_t>(c);
      grad[lay_.alpha(c)] = W[c] - prior[c] * W.sum();
      grad.segment(lay_.mu(c), d) = Gmu[cc] / n;
      const Eigen::MatrixXd Sinv = linv[cc].transpose() * linv[cc];
      const Eigen::MatrixXd GSigma = 0.5 / n * Eigen::MatrixXd(VV[cc]) - 0.5 * W[c] * Sinv;
      pack_lower_grad(2 * GSigma * u.L[cc], u.L[cc], true, grad.data() + lay_.L(c));
      a_gradient(Eigen::MatrixXd(GA[cc] / n), u.B[cc], lay_, c, grad);
      if (lik) {
        // dJ/dS = -1/(2N) [ sum h Vs Vs^T - (sum h) S^-1 ].
        const Eigen::MatrixXd Sninv = lsinv[cc].transpose() * lsinv[cc];
        const Eigen::MatrixXd GS = -0.5 / n * (Eigen::MatrixXd(SS[cc]) - Wh[c] * Sninv);
        pack_lower_grad(2 * GS * u.Ls[cc], u.Ls[cc], true, grad.data() + lay_.S(c));
      }
    }
    return J;
  }

  const Eigen::MatrixXd& X_;
  const Eigen::MatrixXd& Xd_;
  Layout lay_;
  double eps_;
  SedsObjective kind_;
};

}  // namespace

std::vector<double> SedsModel::stability_margins() const {
  std::vector<double> out;
  for (const auto& a : A) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(a + a.transpose(), Eigen::EigenvaluesOnly);
    out.push_back(es.eigenvalues().maxCoeff());
  }
  return out;
}

Gmm SedsModel::joint() const {
  const Eigen::Index d = target.size(), K = priors.size();
  Gmm g;
  g.priors = priors;
  g.means.resize(2 * d, K);
  g.covs.resize(static_cast<std::size_t>(K));
  for (Eigen::Index c = 0; c < K; ++c) {
    const auto cc = static_cast<std::size_t>(c);
    g.means.col(c).head(d) = mu.col(c);
    g.means.col(c).tail(d) = A[cc] * (mu.col(c) - target);
    Eigen::MatrixXd S(2 * d, 2 * d);
    S.topLeftCorner(d, d) = sigma[cc];
    S.bottomLeftCorner(d, d) = A[cc] * sigma[cc];
    S.topRightCorner(d, d) = S.bottomLeftCorner(d, d).transpose();
    S.bottomRightCorner(d, d) = A[cc] * sigma[cc] * A[cc].transpose() + noise[cc];
    g.covs[cc] = 0.5 * (S + S.transpose());
  }
  return g;
}

Eigen::VectorXd seds_velocity(const SedsModel& m, const Eigen::VectorXd& x) {
  const Eigen::Index d = x.size(), K = m.priors.size();
  Eigen::VectorXd lw(K);
  for (Eigen::Index c = 0; c < K; ++c) {
    Eigen::LLT<Eigen::MatrixXd> llt(m.sigma[static_cast<std::size_t>(c)]);
    const Eigen::MatrixXd L = llt.matrixL();
    const Eigen::VectorXd z = L.triangularView<Eigen::Lower>().solve(x - m.mu.col(c));
    double ld = 0;
    for (Eigen::Index i = 0; i < d; ++i) ld += 2 * std::log(L(i, i));
    lw[c] = std::log(m.priors[c]) - 0.5 * ld - 0.5 * z.squaredNorm();
  }
  const Eigen::VectorXd h = (lw.array() - lw.maxCoeff()).exp();
  Eigen::VectorXd v = Eigen::VectorXd::Zero(d);
  for (Eigen::Index c = 0; c < K; ++c)
    v += h[c] * (m.A[static_cast<std::size_t>(c)] * (x - m.target));
  return v / h.sum();
}

namespace detail {
Eigen::Index seds_parameter_count(Eigen::Index dim, Eigen::Index components,
                                  SedsObjective objective) {
  Layout lay;
  lay.d = dim;
  lay.k = components;
  lay.with_noise = objective == SedsObjective::Likelihood;
  return lay.size();
}

double seds_objective(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Xd, Eigen::Index components,
                      SedsObjective objective, const Eigen::VectorXd& theta,
                      Eigen::VectorXd& grad) {
  Layout lay;
  lay.d = X.rows();
  lay.k = components;
  lay.with_noise = objective == SedsObjective::Likelihood;
  return SedsCost(X, Xd, lay, kMargin, objective)(theta, grad);
}
}  // namespace detail

SedsModel fit_seds(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Xd,
                   const Eigen::VectorXd& target, const Gmm& init, const SedsOptions& options,
                   const SedsProgress& progress) {
  const Eigen::Index d = X.rows(), N = X.cols(), K = static_cast<Eigen::Index>(init.k());
  if (Xd.rows() != d || Xd.cols() != N || target.size() != d) {
    throw GmmError("SEDS needs states, velocities and target of one dimension");
  }
  if (static_cast<Eigen::Index>(init.dim()) != 2 * d) {
    throw GmmError("SEDS starts from a mixture over [x; xdot]");
  }
  if (!X.allFinite() || !Xd.allFinite() || !target.allFinite()) {
    throw GmmError("SEDS data contain NaN or infinite values");
  }
  // Work in scaled units centred on the target: the optimiser then sees O(1) numbers.
  const Eigen::MatrixXd Xc = X.colwise() - target;
  const double sx = std::max(1e-12, std::sqrt(Xc.squaredNorm() / static_cast<double>(N * d)));
  const double sv = std::max(1e-12, std::sqrt(Xd.squaredNorm() / static_cast<double>(N * d)));
  const Eigen::MatrixXd Xs = Xc / sx, Xds = Xd / sv;
  const double eps = kMargin;

  Layout lay;
  lay.d = d;
  lay.k = K;
  lay.with_noise = options.objective == SedsObjective::Likelihood;
  Eigen::VectorXd th = Eigen::VectorXd::Zero(lay.size());
  for (Eigen::Index c = 0; c < K; ++c) {
    const auto cc = static_cast<std::size_t>(c);
    const Eigen::MatrixXd& S = init.covs[cc];
    Eigen::MatrixXd Sxx = S.topLeftCorner(d, d) / (sx * sx);
    const Eigen::MatrixXd Syx = S.bottomLeftCorner(d, d) / (sx * sv);
    Sxx.diagonal().array() += 1e-9;
    th[lay.alpha(c)] = std::log(std::max(init.priors[c], 1e-12));
    th.segment(lay.mu(c), d) = (init.means.col(c).head(d) - target) / sx;
    Eigen::LLT<Eigen::MatrixXd> llt(Sxx);
    pack_lower(llt.matrixL(), true, th.data() + lay.L(c));
    // The regression's A, made stable: clamp the symmetric part's eigenvalues below -2 eps.
    const Eigen::MatrixXd A0 = llt.solve(Syx.transpose()).transpose();
    const Eigen::MatrixXd sym = 0.5 * (A0 + A0.transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(sym);
    const Eigen::VectorXd lam = es.eigenvalues().cwiseMin(-2 * eps);
    const Eigen::MatrixXd P =
        -(es.eigenvectors() * lam.asDiagonal() * es.eigenvectors().transpose()) -
        eps * Eigen::MatrixXd::Identity(d, d);
    Eigen::LLT<Eigen::MatrixXd> pl(0.5 * (P + P.transpose()));
    pack_lower(pl.matrixL(), false, th.data() + lay.B(c));
    const Eigen::MatrixXd W = 0.5 * (A0 - A0.transpose());
    double* p = th.data() + lay.C(c);
    for (Eigen::Index i = 1; i < d; ++i) {
      for (Eigen::Index j = 0; j < i; ++j) *p++ = W(i, j);
    }
    if (lay.with_noise) {
      Eigen::MatrixXd cond =
          S.bottomRightCorner(d, d) / (sv * sv) - Syx * llt.solve(Syx.transpose());
      cond = 0.5 * (cond + cond.transpose());
      cond.diagonal().array() += 1e-6;
      Eigen::LLT<Eigen::MatrixXd> cl(cond);
      if (cl.info() != Eigen::Success) cl.compute(Eigen::MatrixXd::Identity(d, d));
      pack_lower(cl.matrixL(), true, th.data() + lay.S(c));
    }
  }

  SedsCost objective(Xs, Xds, lay, eps, options.objective);
  LbfgsOptions lo;
  lo.max_iter = options.max_iter;
  lo.f_tol = options.tolerance;
  const LbfgsResult r = minimise_lbfgs(
      [&](const Eigen::VectorXd& t, Eigen::VectorXd& g) { return objective(t, g); }, th, lo,
      progress ? LbfgsProgress([&](int it, double f) { return progress(it, f); }) : nullptr);

  const Unpacked u = unpack(th, lay, eps);
  SedsModel m;
  m.target = target;
  m.priors = u.log_prior.array().exp();
  m.mu = (u.mu * sx).colwise() + target;
  m.objective = r.f;
  m.iterations = r.iterations;
  for (Eigen::Index c = 0; c < K; ++c) {
    const auto cc = static_cast<std::size_t>(c);
    m.sigma.push_back(floored(u.L[cc] * u.L[cc].transpose()) * sx * sx);
    m.A.push_back(u.A[cc] * (sv / sx));
    Eigen::MatrixXd noise;
    if (lay.with_noise) {
      noise = u.Ls[cc] * u.Ls[cc].transpose() * sv * sv;
    } else {
      // The MSE objective does not fit the spread around the field; take the
      // initial mixture's conditional covariance, kept positive definite.
      const Eigen::MatrixXd& S = init.covs[cc];
      Eigen::MatrixXd Sxx = S.topLeftCorner(d, d);
      Sxx.diagonal().array() += 1e-12;
      noise = S.bottomRightCorner(d, d) -
              S.bottomLeftCorner(d, d) * Sxx.ldlt().solve(S.topRightCorner(d, d));
      noise = 0.5 * (noise + noise.transpose());
      noise.diagonal().array() += 1e-6 * sv * sv;
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(noise);
      noise = es.eigenvectors() * es.eigenvalues().cwiseMax(1e-6 * sv * sv).asDiagonal() *
              es.eigenvectors().transpose();
    }
    m.noise.push_back(noise);
  }
  return m;
}

}  // namespace rhr::learn
