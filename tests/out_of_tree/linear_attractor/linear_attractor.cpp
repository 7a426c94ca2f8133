// A learner of the simplest stable skill: ẋ = A (x − x*), with x* where the
// demonstrations end and A fitted to their velocities by least squares, then made stable
// (the symmetric part of A negative definite, so |x − x*| shrinks everywhere). The model is
// one Gaussian over [x; ẋ] whose regression is exactly that system.
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <stdexcept>

#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/plugin.hpp"

namespace sdk = rhr::sdk;

namespace {

constexpr const char* kMethod = "linear_attractor";

void check(const sdk::DemonstrationSet& set) {
  if (set.demos.empty() || set.state_names.empty()) {
    throw std::invalid_argument("no demonstrations, or no state names");
  }
  const auto d = static_cast<Eigen::Index>(set.state_names.size());
  for (const auto& demo : set.demos) {
    const std::string which = "demonstration " + std::to_string(demo.id);
    const Eigen::Index n = demo.time_s.size();
    if (n < 2 || demo.position.rows() != d || demo.position.cols() != n) {
      throw std::invalid_argument(which + ": position must be D x N with N >= 2 time stamps");
    }
    if (demo.velocity.size() != 0 && (demo.velocity.rows() != d || demo.velocity.cols() != n)) {
      throw std::invalid_argument(which + ": velocity must be empty or the size of position");
    }
    if (!demo.time_s.allFinite() || !demo.position.allFinite() || !demo.velocity.allFinite()) {
      throw std::invalid_argument(which + ": a sample is not finite");
    }
    for (Eigen::Index i = 1; i < n; ++i) {
      if (!(demo.time_s[i] > demo.time_s[i - 1])) {
        throw std::invalid_argument(which + ": time stamps must increase");
      }
    }
  }
}

// The demonstration's velocities, or central differences of its positions.
Eigen::MatrixXd velocity_of(const sdk::Demonstration& demo) {
  if (demo.velocity.size() != 0) return demo.velocity;
  const Eigen::Index n = demo.time_s.size();
  Eigen::MatrixXd v(demo.position.rows(), n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index a = std::max<Eigen::Index>(i - 1, 0), b = std::min(i + 1, n - 1);
    v.col(i) = (demo.position.col(b) - demo.position.col(a)) / (demo.time_s[b] - demo.time_s[a]);
  }
  return v;
}

class LinearPolicy : public sdk::Policy {
 public:
  LinearPolicy(Eigen::MatrixXd a, Eigen::VectorXd target)
      : a_(std::move(a)), x_(std::move(target)) {}
  std::size_t dimension() const override { return static_cast<std::size_t>(x_.size()); }
  Eigen::VectorXd velocity(const Eigen::VectorXd& x) const override {
    if (x.size() != x_.size()) throw std::invalid_argument("state of the wrong size");
    return a_ * (x - x_);
  }

 private:
  Eigen::MatrixXd a_;
  Eigen::VectorXd x_;
};

}  // namespace

class LinearAttractorLearner : public sdk::Learner {
 public:
  static std::vector<sdk::ParamSpec> parameters() { return {}; }  // none

  std::vector<std::string> methods() const override { return {kMethod}; }

  sdk::SkillModel learn(const sdk::DemonstrationSet& set,
                        const sdk::ProgressCallback& progress) override {
    check(set);
    auto report = [&](const char* stage, double fraction, double objective) {
      if (progress && !progress({stage, 0, fraction, objective})) {
        throw std::runtime_error("cancelled");
      }
    };
    const auto d = static_cast<Eigen::Index>(set.state_names.size());
    Eigen::VectorXd target = Eigen::VectorXd::Zero(d);
    for (const auto& demo : set.demos) target += demo.position.rightCols(1);
    target /= static_cast<double>(set.demos.size());
    report("fit", 0.0, 0.0);

    // Least squares: A = (Σ v eᵀ)(Σ e eᵀ)⁻¹ with e = x − x*; also the moments of x.
    Eigen::MatrixXd ve = Eigen::MatrixXd::Zero(d, d), ee = Eigen::MatrixXd::Identity(d, d) * 1e-9;
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(d);
    Eigen::MatrixXd xx = Eigen::MatrixXd::Zero(d, d);
    double samples = 0;
    for (const auto& demo : set.demos) {
      const Eigen::MatrixXd v = velocity_of(demo);
      for (Eigen::Index i = 0; i < demo.position.cols(); ++i) {
        const Eigen::VectorXd e = demo.position.col(i) - target;
        ve += v.col(i) * e.transpose();
        ee += e * e.transpose();
        mean += demo.position.col(i);
        xx += demo.position.col(i) * demo.position.col(i).transpose();
        samples += 1;
      }
    }
    Eigen::MatrixXd a = ve * ee.inverse();
    report("stabilise", 0.5, 0.0);

    // Eigenvalues of the symmetric part above -0.05 are moved there; the rest of A stays.
    const Eigen::MatrixXd sym = 0.5 * (a + a.transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sym);
    const Eigen::VectorXd lambda = eig.eigenvalues().cwiseMin(-0.05);
    a = eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose() +
        0.5 * (a - a.transpose());

    // One Gaussian over [x; ẋ] whose regression E[ẋ | x] is A (x − x*).
    mean /= samples;
    const Eigen::MatrixXd sxx =
        xx / samples - mean * mean.transpose() + Eigen::MatrixXd::Identity(d, d) * 1e-6;
    sdk::SkillModel m;
    m.method = kMethod;
    m.state_names = set.state_names;
    m.frame = set.frame;
    m.target = target;
    m.priors = Eigen::VectorXd::Ones(1);
    Eigen::VectorXd mu(2 * d);
    mu << mean, a * (mean - target);
    m.means = {mu};
    Eigen::MatrixXd s(2 * d, 2 * d);
    s << sxx, sxx * a.transpose(), a * sxx,
        a * sxx * a.transpose() + Eigen::MatrixXd::Identity(d, d) * 1e-6;
    m.covariances = {0.5 * (s + s.transpose())};
    m.stability_margins = {2 * lambda.maxCoeff()};  // the largest eigenvalue of A + Aᵀ
    report("done", 1.0, 0.0);
    return m;
  }

  std::unique_ptr<sdk::Policy> policy(const sdk::SkillModel& m) const override {
    const auto d = static_cast<Eigen::Index>(m.dimension());
    if (m.method != kMethod || m.components() != 1 || m.target.size() != d ||
        m.covariances.size() != 1 || m.covariances[0].rows() != 2 * d) {
      throw std::invalid_argument("not a one-component " + std::string(kMethod) + " model");
    }
    // A = Σ_vx Σ_xx⁻¹, as the regression of the Gaussian gives it.
    const Eigen::MatrixXd& s = m.covariances[0];
    return std::make_unique<LinearPolicy>(
        s.bottomLeftCorner(d, d) * s.topLeftCorner(d, d).inverse(), m.target);
  }
};

RHR_REGISTER_COMPONENT(LinearAttractorLearner, linear_attractor, RHR_PLUGIN_VERSION)
