#pragma once
// Gaussian mixture models with full covariances, fitted by EM (seed eqs. 4.2-4.5).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace rhr::learn {

/// A Gaussian mixture in D dimensions with K full-covariance components.
struct Gmm {
  Eigen::VectorXd priors;             ///< K, sum to 1
  Eigen::MatrixXd means;              ///< D × K
  std::vector<Eigen::MatrixXd> covs;  ///< K × (D × D), symmetric positive definite
  std::size_t dim() const { return static_cast<std::size_t>(means.rows()); }
  std::size_t k() const { return static_cast<std::size_t>(priors.size()); }
};

/// How EM starts.
enum class GmmInit {
  KMeansPlusPlus,  ///< k-means, seeded by k-means++
  TimeBins,        ///< the seed's start: points split into K equal bins of their phase
};

struct EmOptions {
  int k = 6;
  GmmInit init = GmmInit::KMeansPlusPlus;
  double tol = 1e-3;       ///< stop when the mean log-likelihood gains less than this
  int max_iter = 100;      ///< EM iteration cap
  double reg = 1e-6;       ///< added to every covariance's diagonal
  int kmeans_iter = 100;   ///< k-means iteration cap
  std::uint64_t seed = 0;  ///< for k-means++
};

struct EmResult {
  Gmm gmm;
  double mean_log_likelihood = 0;  ///< per point, on the training data
  int iterations = 0;
  bool converged = false;
};

/// Reported once per EM iteration; return false to cancel (fit_gmm throws).
using EmProgress = std::function<bool(int iteration, double mean_log_likelihood)>;

/// Thrown for data EM cannot work with; the message says why.
class GmmError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Fits a GMM to the columns of X (D × N). `phase` (N values, e.g. time within each
/// demonstration, in [0, 1]) is used by GmmInit::TimeBins. Repeated points, constant
/// columns and collapsing components are handled by the regularisation and by reseeding;
/// N < K, non-finite values or an empty X throw GmmError.
EmResult fit_gmm(const Eigen::MatrixXd& X, const EmOptions& options,
                 const Eigen::VectorXd& phase = Eigen::VectorXd(),
                 const EmProgress& progress = nullptr);

/// Mean per-point log-likelihood of X under g.
double mean_log_likelihood(const Gmm& g, const Eigen::MatrixXd& X);

/// Bayesian information criterion of g on X (lower is better).
double bic(const Gmm& g, const Eigen::MatrixXd& X);

/// Fits K = 1..k_max and keeps the model with the lowest BIC.
EmResult fit_gmm_bic(const Eigen::MatrixXd& X, int k_max, EmOptions options,
                     const Eigen::VectorXd& phase = Eigen::VectorXd(),
                     const EmProgress& progress = nullptr);

/// k-means labels (N values in [0, k)) of the columns of X, k-means++ seeded.
std::vector<int> kmeans(const Eigen::MatrixXd& X, int k, int max_iter, std::uint64_t seed);

}  // namespace rhr::learn
