#include "gmm.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <vector>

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

// ---------------------------------------------------------------------------------------
// The E-step works on points in a structure-of-arrays layout (one contiguous row per
// dimension) so that every operation below runs on W points at once, with GCC/Clang
// vectors of W doubles. The kernels are templates on W, always inlined into one entry
// point per instruction set: W = 2 (SSE2 on x86-64, NEON on arm64) everywhere, and on
// x86-64 also W = 4 (AVX2 + FMA) and W = 8 (AVX-512F), picked at run time.

#if defined(__GNUC__)
// Only always-inlined helpers take or return the wide vectors, so no call ever crosses an
// ABI boundary with them; GCC and Clang warn about the signatures all the same.
#pragma GCC diagnostic ignored "-Wpsabi"
#endif
#define RHR_GMM_INLINE inline __attribute__((always_inline))

template <int W>
struct Simd;
template <>
struct Simd<2> {
  using D = double __attribute__((vector_size(16)));
  using U = unsigned long long __attribute__((vector_size(16)));
};
template <>
struct Simd<4> {
  using D = double __attribute__((vector_size(32)));
  using U = unsigned long long __attribute__((vector_size(32)));
};
template <>
struct Simd<8> {
  using D = double __attribute__((vector_size(64)));
  using U = unsigned long long __attribute__((vector_size(64)));
};
constexpr int kMaxW = 8;              // the point count is padded to a multiple of this
constexpr Eigen::Index kBlock = 256;  // points per block: a block's work stays in L1

template <int W>
RHR_GMM_INLINE typename Simd<W>::D load(const double* p) {
  typename Simd<W>::D v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <int W>
RHR_GMM_INLINE void store(double* p, const typename Simd<W>::D& v) {
  std::memcpy(p, &v, sizeof v);
}
template <int W>
RHR_GMM_INLINE typename Simd<W>::D splat(double x) {
  const typename Simd<W>::D zero = {};
  return zero + x;
}

// e^x, within 2 ulp for x in [-708, 709]; below that range it returns e^-708 (~3e-308)
// instead of a denormal or 0, which no sum of responsibilities can notice. Cody-Waite
// reduction x = n ln2 + r, |r| <= ln2/2, then a degree-12 Taylor polynomial (its
// truncation error is below 2e-16) and 2^n built in the exponent bits.
template <int W>
RHR_GMM_INLINE typename Simd<W>::D vexp(const typename Simd<W>::D& arg) {
  using V = typename Simd<W>::D;
  const V lo = splat<W>(-708.0), hi = splat<W>(709.0);
  V x = arg < lo ? lo : arg;
  x = x > hi ? hi : x;
  const V shifter = splat<W>(0x1.8p52);  // adding it rounds to an integer in the low bits
  const V t = x * 1.4426950408889634074 + shifter;
  const V n = t - shifter;
  const V r = (x - n * 6.93147180369123816490e-01) - n * 1.90821492927058770002e-10;
  V p = splat<W>(1.0 / 479001600.0);
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  // t's low mantissa bits hold n (two's complement, offset by 2^51, a multiple of 4096):
  // adding the bias and shifting leaves exactly (n + 1023) in the exponent field.
  typename Simd<W>::U bits;
  std::memcpy(&bits, &t, sizeof bits);
  bits = (bits + 1023u) << 52;
  V scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

// Points minus the data's centre, D rows of `stride` (N rounded up to whole vectors)
// values; the padding is zero.
struct Soa {
  Eigen::Index d = 0, n = 0, stride = 0;
  std::vector<double> x;
  double at(Eigen::Index row, Eigen::Index i) const {
    return x[static_cast<std::size_t>(row * stride + i)];
  }
};

Soa make_soa(const Eigen::MatrixXd& X, const Eigen::VectorXd& centre) {
  Soa s;
  s.d = X.rows();
  s.n = X.cols();
  s.stride = (s.n + kMaxW - 1) / kMaxW * kMaxW;
  s.x.assign(static_cast<std::size_t>(s.d * s.stride), 0.0);
  for (Eigen::Index i = 0; i < s.n; ++i) {
    for (Eigen::Index r = 0; r < s.d; ++r) {
      s.x[static_cast<std::size_t>(r * s.stride + i)] = X(r, i) - centre[r];
    }
  }
  return s;
}

// What the E-step needs of each component: the lower triangle of the inverse Cholesky
// factor row by row (T = D(D+1)/2 values), the mean relative to the data's centre, and
// log prior - (D log 2 pi + log det Sigma) / 2.
struct Params {
  Eigen::Index d = 0, k = 0, t = 0;
  std::vector<double> linv, mu, c;
  Params(Eigen::Index dim, Eigen::Index comps)
      : d(dim),
        k(comps),
        t(dim * (dim + 1) / 2),
        linv(static_cast<std::size_t>(comps * t)),
        mu(static_cast<std::size_t>(comps * dim)),
        c(static_cast<std::size_t>(comps)) {}
};

// Sets component `k` of p; false when `cov` is not positive definite.
bool set_component(Params& p, Eigen::Index k, const Eigen::VectorXd& mu, const Eigen::MatrixXd& cov,
                   double prior) {
  const Eigen::LLT<Eigen::MatrixXd> llt(cov);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Index d = p.d;
  const Eigen::MatrixXd& L = llt.matrixLLT();
  double log_det = 0;
  for (Eigen::Index i = 0; i < d; ++i) log_det += 2 * std::log(L(i, i));
  const Eigen::MatrixXd linv = llt.matrixL().solve(Eigen::MatrixXd::Identity(d, d));
  double* l = p.linv.data() + k * p.t;
  for (Eigen::Index r = 0; r < d; ++r) {
    for (Eigen::Index j = 0; j <= r; ++j) *l++ = linv(r, j);
  }
  for (Eigen::Index r = 0; r < d; ++r) p.mu[static_cast<std::size_t>(k * d + r)] = mu[r];
  p.c[static_cast<std::size_t>(k)] =
      std::log(prior) - 0.5 * (static_cast<double>(d) * kLog2Pi + log_det);
  return true;
}

// Scratch for the E-step, reused across iterations.
struct Workspace {
  std::vector<double> lp;   // K × kBlock log-densities, then responsibilities
  std::vector<double> acc;  // K × M moment sums, M = 1 + D + T (see accumulate_moments)
  Workspace(Eigen::Index d, Eigen::Index k)
      : lp(static_cast<std::size_t>(k * kBlock)),
        acc(static_cast<std::size_t>(k * (1 + d + d * (d + 1) / 2))) {}
};

// out[i] = c - |Linv (x_i - mu)|^2 / 2 for the nb points from b0. DT is D when known at
// compile time (the loops unroll and the temporaries live in registers), 0 otherwise, when
// `scratch` holds D vectors.
template <int W, int DT>
RHR_GMM_INLINE void log_density(const Soa& s, Eigen::Index b0, Eigen::Index nb, const double* linv,
                                const double* mu, double c, double* out,
                                typename Simd<W>::D* scratch) {
  using V = typename Simd<W>::D;
  const Eigen::Index D = DT > 0 ? DT : s.d;
  V local[DT > 0 ? DT : 1];
  V* diff = DT > 0 ? local : scratch;
  const double* x0 = s.x.data() + b0;
  for (Eigen::Index i = 0; i < nb; i += W) {
    for (Eigen::Index j = 0; j < D; ++j) diff[j] = load<W>(x0 + j * s.stride + i) - mu[j];
    V q = {};
    const double* l = linv;
    for (Eigen::Index r = 0; r < D; ++r) {
      V sum = l[0] * diff[0];
      for (Eigen::Index j = 1; j <= r; ++j) sum += l[j] * diff[j];
      l += r + 1;
      q += sum * sum;
    }
    store<W>(out + i, c - 0.5 * q);
  }
}

// Responsibility-weighted moments of the nb points from b0 about mu, added to acc:
// acc[0] += sum w, acc[1 + r] += sum w d_r, then the lower triangle of sum w d d^T row by
// row (d = x - mu). `scratch` holds D + M vectors when DT is 0.
template <int W, int DT>
RHR_GMM_INLINE void accumulate_moments(const Soa& s, Eigen::Index b0, Eigen::Index nb,
                                       const double* w, const double* mu, double* acc,
                                       typename Simd<W>::D* scratch) {
  using V = typename Simd<W>::D;
  const Eigen::Index D = DT > 0 ? DT : s.d;
  constexpr int kM = DT > 0 ? 1 + DT + DT * (DT + 1) / 2 : 1;
  const Eigen::Index M = 1 + D + D * (D + 1) / 2;
  V local_diff[DT > 0 ? DT : 1];
  V local_acc[kM] = {};
  V* diff = DT > 0 ? local_diff : scratch;
  V* a = DT > 0 ? local_acc : scratch + D;
  if (DT == 0) {
    for (Eigen::Index m = 0; m < M; ++m) a[m] = V{};
  }
  const double* x0 = s.x.data() + b0;
  for (Eigen::Index i = 0; i < nb; i += W) {
    const V wv = load<W>(w + i);
    for (Eigen::Index j = 0; j < D; ++j) diff[j] = load<W>(x0 + j * s.stride + i) - mu[j];
    a[0] += wv;
    V* a2 = a + 1 + D;
    for (Eigen::Index r = 0; r < D; ++r) {
      const V wd = wv * diff[r];
      a[1 + r] += wd;
      for (Eigen::Index j = 0; j <= r; ++j) a2[j] += wd * diff[j];
      a2 += r + 1;
    }
  }
  for (Eigen::Index m = 0; m < M; ++m) {
    double v = 0;
    for (int l = 0; l < W; ++l) v += a[m][l];
    acc[m] += v;
  }
}

// One E-step over all points: returns the sum of the log-likelihoods and, when
// `moments`, leaves each component's weighted moments about its mean in ws.acc. Per
// block: log-densities, then one exp per (component, point) for the responsibilities,
// then the moments while the block is still in L1.
template <int W, int DT>
RHR_GMM_INLINE double e_step(const Soa& s, const Params& p, Workspace& ws, bool moments) {
  using V = typename Simd<W>::D;
  const Eigen::Index K = p.k, D = p.d, M = 1 + D + p.t;
  // The scratch vectors of the dimensions without a fixed-size kernel, aligned by hand: a
  // std::vector<V> drops V's alignment (GCC ignores attributes on template arguments), and
  // the aligned stores of the AVX-512 kernel then fault on a heap block 16-byte aligned.
  const std::size_t lanes = static_cast<std::size_t>(DT > 0 ? 0 : D + M);
  std::vector<double> scratch_buffer(lanes * W + W);
  void* scratch_at = scratch_buffer.data();
  std::size_t room = scratch_buffer.size() * sizeof(double);
  V* const scratch_data =
      lanes ? static_cast<V*>(std::align(sizeof(V), lanes * sizeof(V), scratch_at, room)) : nullptr;
  double* lp = ws.lp.data();
  if (moments) std::fill(ws.acc.begin(), ws.acc.end(), 0.0);
  V lane;
  for (int l = 0; l < W; ++l) lane[l] = l;
  const double n_valid = static_cast<double>(s.n);
  double ll = 0;
  for (Eigen::Index b0 = 0; b0 < s.stride; b0 += kBlock) {
    const Eigen::Index nb = std::min(kBlock, s.stride - b0);
    for (Eigen::Index k = 0; k < K; ++k) {
      log_density<W, DT>(s, b0, nb, p.linv.data() + k * p.t, p.mu.data() + k * D,
                         p.c[static_cast<std::size_t>(k)], lp + k * kBlock, scratch_data);
    }
    // log-sum-exp across components. The log of each point's total is taken 16 vectors
    // at a time through their product (totals lie in [1, K], so it cannot overflow).
    V sum_max = {}, product = splat<W>(1.0);
    int in_product = 0;
    for (Eigen::Index i = 0; i < nb; i += W) {
      V mx = load<W>(lp + i);
      for (Eigen::Index k = 1; k < K; ++k) {
        const V v = load<W>(lp + k * kBlock + i);
        mx = v > mx ? v : mx;
      }
      V total = {};
      for (Eigen::Index k = 0; k < K; ++k) {
        const V e = vexp<W>(load<W>(lp + k * kBlock + i) - mx);
        store<W>(lp + k * kBlock + i, e);
        total += e;
      }
      V inv = 1.0 / total;
      if (b0 + i + W > s.n) {  // padding: no weight, no likelihood
        const auto valid = lane + static_cast<double>(b0 + i) < n_valid;
        inv = valid ? inv : V{};
        mx = valid ? mx : V{};
        total = valid ? total : splat<W>(1.0);
      }
      for (Eigen::Index k = 0; k < K; ++k) {
        store<W>(lp + k * kBlock + i, load<W>(lp + k * kBlock + i) * inv);
      }
      sum_max += mx;
      product *= total;
      if (++in_product == 16) {
        for (int l = 0; l < W; ++l) ll += std::log(product[l]);
        product = splat<W>(1.0);
        in_product = 0;
      }
    }
    for (int l = 0; l < W; ++l) ll += sum_max[l] + std::log(product[l]);
    if (moments) {
      for (Eigen::Index k = 0; k < K; ++k) {
        accumulate_moments<W, DT>(s, b0, nb, lp + k * kBlock, p.mu.data() + k * D,
                                  ws.acc.data() + k * M, scratch_data);
      }
    }
  }
  return ll;
}

template <int W>
RHR_GMM_INLINE double e_step_any_d(const Soa& s, const Params& p, Workspace& ws, bool moments) {
  switch (s.d) {
#define RHR_GMM_DIM(DIM) \
  case DIM:              \
    return e_step<W, DIM>(s, p, ws, moments);
    RHR_GMM_DIM(1)
    RHR_GMM_DIM(2)
    RHR_GMM_DIM(3)
    RHR_GMM_DIM(4)
    RHR_GMM_DIM(5)
    RHR_GMM_DIM(6)
    RHR_GMM_DIM(7)
    RHR_GMM_DIM(8)
    RHR_GMM_DIM(14)
#undef RHR_GMM_DIM
    default:
      return e_step<W, 0>(s, p, ws, moments);
  }
}

double e_step_w2(const Soa& s, const Params& p, Workspace& ws, bool moments) {
  return e_step_any_d<2>(s, p, ws, moments);
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2,fma"))) double e_step_w4(const Soa& s, const Params& p, Workspace& ws,
                                                     bool moments) {
  return e_step_any_d<4>(s, p, ws, moments);
}
__attribute__((target("avx512f"))) double e_step_w8(const Soa& s, const Params& p, Workspace& ws,
                                                    bool moments) {
  return e_step_any_d<8>(s, p, ws, moments);
}
#endif

using EStep = double (*)(const Soa&, const Params&, Workspace&, bool);

EStep pick_e_step() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (__builtin_cpu_supports("avx512f")) return e_step_w8;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return e_step_w4;
#endif
  return e_step_w2;
}

// The widest E-step this CPU runs.
double run_e_step(const Soa& s, const Params& p, Workspace& ws, bool moments) {
  static const EStep e_step_for_cpu = pick_e_step();
  return e_step_for_cpu(s, p, ws, moments);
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
  const Eigen::Index K = static_cast<Eigen::Index>(g.k()), D = X.rows();
  const Eigen::VectorXd centre = X.rowwise().mean();
  const Soa s = make_soa(X, centre);
  Params p(D, K);
  for (Eigen::Index k = 0; k < K; ++k) {
    if (!set_component(p, k, g.means.col(k) - centre, g.covs[static_cast<std::size_t>(k)],
                       g.priors[k])) {
      return -std::numeric_limits<double>::infinity();
    }
  }
  Workspace ws(D, K);
  return run_e_step(s, p, ws, false) / static_cast<double>(X.cols());
}

EmResult fit_gmm(const Eigen::MatrixXd& X, const EmOptions& opt, const Eigen::VectorXd& phase,
                 const EmProgress& progress) {
  check_data(X, opt.k);
  if (!(opt.reg >= 0) || !std::isfinite(opt.reg)) throw GmmError("regularisation must be >= 0");
  if (opt.max_iter < 1) throw GmmError("the iteration cap must be at least 1");
  const Eigen::Index D = X.rows(), N = X.cols(), K = opt.k;
  const double n = static_cast<double>(N);

  // Initial hard labels.
  std::vector<int> labels(static_cast<std::size_t>(N));
  if (opt.init == GmmInit::TimeBins) {
    if (phase.size() != N) throw GmmError("time-binned start needs one phase value per point");
    for (Eigen::Index i = 0; i < N; ++i) {
      const double ph = std::clamp(phase[i], 0.0, 1.0);
      labels[static_cast<std::size_t>(i)] =
          std::min<int>(opt.k - 1, static_cast<int>(ph * static_cast<double>(opt.k)));
    }
  } else {
    labels = kmeans(X, opt.k, opt.kmeans_iter, opt.seed);
  }

  // Centred once on the data's mean; the moments are then taken about each component's
  // current mean, so they stay accurate however far a component is from the centre.
  const Eigen::VectorXd centre = X.rowwise().mean();
  const Soa s = make_soa(X, centre);
  Eigen::VectorXd spread(D);
  for (Eigen::Index r = 0; r < D; ++r) {
    double q = 0;
    for (Eigen::Index i = 0; i < N; ++i) q += s.at(r, i) * s.at(r, i);
    spread[r] = q / n;
  }
  // Scale-aware floor, so constant columns and repeated points keep a usable covariance.
  const double floor = std::max(opt.reg, 1e-10 * std::max(spread.maxCoeff(), 1e-300));
  const double collapsed = 1e-8 * n + 1e-12;  // a component with less weight restarts

  EmResult r;
  Gmm& g = r.gmm;
  g.priors.resize(K);
  g.means.resize(D, K);
  g.covs.assign(static_cast<std::size_t>(K), Eigen::MatrixXd::Identity(D, D));
  std::mt19937_64 rng(opt.seed ^ 0x9e3779b97f4a7c15ull);
  const auto restart = [&](Eigen::Index k) {
    // A collapsed component restarts on a random point with the data's spread.
    const Eigen::Index i = std::uniform_int_distribution<Eigen::Index>(0, N - 1)(rng);
    g.means.col(k) = X.col(i);
    g.covs[static_cast<std::size_t>(k)] =
        Eigen::MatrixXd((spread.array() + floor).matrix().asDiagonal());
    g.priors[k] = 1.0 / n;
  };

  // First M-step, from the labels: means, then covariances about them.
  {
    Eigen::VectorXd count = Eigen::VectorXd::Zero(K);
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(D, K);
    for (Eigen::Index i = 0; i < N; ++i) {
      const int l = labels[static_cast<std::size_t>(i)];
      count[l] += 1;
      for (Eigen::Index q = 0; q < D; ++q) sum(q, l) += s.at(q, i);
    }
    std::vector<Eigen::MatrixXd> sq(static_cast<std::size_t>(K), Eigen::MatrixXd::Zero(D, D));
    for (Eigen::Index k = 0; k < K; ++k) {
      if (count[k] > 0) sum.col(k) /= count[k];
    }
    std::vector<double> dv(static_cast<std::size_t>(D));
    for (Eigen::Index i = 0; i < N; ++i) {
      const int l = labels[static_cast<std::size_t>(i)];
      Eigen::MatrixXd& c = sq[static_cast<std::size_t>(l)];
      for (Eigen::Index q = 0; q < D; ++q) dv[static_cast<std::size_t>(q)] = s.at(q, i) - sum(q, l);
      for (Eigen::Index q = 0; q < D; ++q) {
        for (Eigen::Index j = 0; j <= q; ++j) {
          c(q, j) += dv[static_cast<std::size_t>(q)] * dv[static_cast<std::size_t>(j)];
        }
      }
    }
    for (Eigen::Index k = 0; k < K; ++k) {
      if (count[k] < collapsed) {
        restart(k);
        continue;
      }
      Eigen::MatrixXd& cov = g.covs[static_cast<std::size_t>(k)];
      const Eigen::MatrixXd& c = sq[static_cast<std::size_t>(k)];
      for (Eigen::Index q = 0; q < D; ++q) {
        for (Eigen::Index j = 0; j <= q; ++j) cov(q, j) = cov(j, q) = c(q, j) / count[k];
        cov(q, q) += floor;
      }
      g.means.col(k) = sum.col(k) + centre;
      g.priors[k] = count[k] / n;
    }
    g.priors /= g.priors.sum();
  }

  Params p(D, K);
  Workspace ws(D, K);
  const Eigen::Index M = 1 + D + p.t;
  const auto m_step = [&] {
    for (Eigen::Index k = 0; k < K; ++k) {
      const double* a = ws.acc.data() + k * M;
      const auto sum = [&](Eigen::Index m) { return a[m]; };
      const double nk = sum(0);
      if (nk < collapsed) {
        restart(k);
        continue;
      }
      // Moments about the E-step's mean mu: mean = mu + delta, cov = S2/nk - delta delta^T.
      Eigen::VectorXd delta(D);
      for (Eigen::Index q = 0; q < D; ++q) delta[q] = sum(1 + q) / nk;
      Eigen::MatrixXd& cov = g.covs[static_cast<std::size_t>(k)];
      Eigen::Index m = 1 + D;
      for (Eigen::Index q = 0; q < D; ++q) {
        for (Eigen::Index j = 0; j <= q; ++j) {
          cov(q, j) = cov(j, q) = sum(m++) / nk - delta[q] * delta[j];
        }
        cov(q, q) += floor;
        g.means(q, k) = p.mu[static_cast<std::size_t>(k * D + q)] + delta[q] + centre[q];
      }
      g.priors[k] = nk / n;
    }
    g.priors /= g.priors.sum();
  };

  double previous = -std::numeric_limits<double>::infinity();
  for (int it = 1; it <= opt.max_iter; ++it) {
    for (Eigen::Index k = 0; k < K; ++k) {
      auto& cov = g.covs[static_cast<std::size_t>(k)];
      const Eigen::VectorXd mk = g.means.col(k) - centre;
      if (!set_component(p, k, mk, cov, g.priors[k])) {
        cov.diagonal().array() += std::max(floor, 1e-6 * cov.diagonal().cwiseAbs().maxCoeff());
        if (!set_component(p, k, mk, cov, g.priors[k])) {
          cov = Eigen::MatrixXd((spread.array() + floor).matrix().asDiagonal());
          set_component(p, k, mk, cov, g.priors[k]);
        }
      }
    }
    const double ll = run_e_step(s, p, ws, true) / n;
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
