#include "clik.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace rhr::dls {

Eigen::Vector3d orientation_error(const Eigen::Quaterniond& desired,
                                  const Eigen::Quaterniond& current) {
  Eigen::Quaterniond e = desired * current.conjugate();
  if (e.w() < 0) e.coeffs() = -e.coeffs();  // the shorter of the two ways round
  return 2.0 * e.vec();
}

ArmClik::ArmClik(const sdk::RobotModel& model, std::vector<std::size_t> joints, std::string tip,
                 ClikOptions options)
    : model_(&model), joints_(std::move(joints)), tip_(std::move(tip)), options_(options) {
  if (!model.has_link(tip_)) {
    throw std::invalid_argument("dls_arm: the model has no link '" + tip_ + "'");
  }
  for (std::size_t j : joints_) {
    if (j >= model.dof()) throw std::invalid_argument("dls_arm: joint index out of range");
    limits_.push_back(model.joint_limits()[j]);
  }
}

Eigen::Isometry3d ArmClik::tip_pose(const Eigen::VectorXd& q) const {
  return model_->link_pose(q, tip_);
}

Vector6d ArmClik::error_twist(const Eigen::Isometry3d& desired, const Eigen::Isometry3d& current,
                              double gain) {
  Vector6d t;
  t.head<3>() = gain * (desired.translation() - current.translation());
  t.tail<3>() = gain * orientation_error(Eigen::Quaterniond(desired.linear()),
                                         Eigen::Quaterniond(current.linear()));
  return t;
}

namespace {

// Jᵀ(JJᵀ + λ²I)⁻¹ with λ from the smallest singular value (Maciejewski & Klein's rule):
// none far from a singularity, growing to `max_damping` at one.
Eigen::MatrixXd damped_pinv(const Eigen::MatrixXd& a, double threshold, double max_damping,
                            double* min_singular, double* damping) {
  const Eigen::Index m = a.rows();
  const Eigen::MatrixXd aat = a * a.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(aat, Eigen::EigenvaluesOnly);
  const double sigma = std::sqrt(std::max(0.0, eig.eigenvalues().minCoeff()));
  double lambda2 = 0;
  if (sigma < threshold) {
    const double r = sigma / threshold;
    lambda2 = (1 - r * r) * max_damping * max_damping;
  }
  // A tiny floor keeps the solve defined for a task of more rows than joints.
  lambda2 = std::max(lambda2, 1e-10);
  if (min_singular) *min_singular = sigma;
  if (damping) *damping = std::sqrt(lambda2);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(aat + lambda2 * Eigen::MatrixXd::Identity(m, m));
  return a.transpose() * ldlt.solve(Eigen::MatrixXd::Identity(m, m));
}

}  // namespace

ClikStep ArmClik::solve(const Eigen::VectorXd& q, const Vector6d& twist, bool position_only,
                        bool avoid_limits) const {
  const auto n = static_cast<Eigen::Index>(joints_.size());
  const sdk::Jacobian full = model_->jacobian(q, tip_);
  Eigen::MatrixXd jp(3, n), jo(3, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto col = full.col(static_cast<Eigen::Index>(joints_[static_cast<std::size_t>(k)]));
    jp.col(k) = col.head<3>();
    jo.col(k) = col.tail<3>();
  }
  ClikStep out;
  // Position first; the orientation in what the position leaves free (task priority,
  // Nakamura et al. 1987): an arm of fewer than six joints then still puts its hand where
  // it is asked and turns it as near as it can, instead of trading position for
  // orientation. Each pseudo-inverse is damped near its own singularities.
  const Eigen::MatrixXd jp_pinv = damped_pinv(jp, options_.singular_threshold, options_.max_damping,
                                              &out.min_singular, &out.damping);
  const Eigen::MatrixXd eye = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd null = eye - jp_pinv * jp;
  out.qdot = jp_pinv * twist.head<3>();
  if (!position_only) {
    const double w = options_.orientation_weight_m;
    // In metres, like the position's: w·ω against w·J_o.
    const Eigen::MatrixXd jo_null = w * jo * null;
    const Eigen::MatrixXd jo_pinv =
        damped_pinv(jo_null, options_.singular_threshold, options_.max_damping, nullptr, nullptr);
    out.qdot += jo_pinv * (w * twist.tail<3>() - w * jo * out.qdot);
    null = null - jo_pinv * jo_null;
  }

  // Away from the limits, in what the tasks leave free.
  Eigen::VectorXd z = Eigen::VectorXd::Zero(n);
  const double margin = options_.limit_margin_rad;
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto& l = limits_[static_cast<std::size_t>(k)];
    const double v = q[static_cast<Eigen::Index>(joints_[static_cast<std::size_t>(k)])];
    if (v - l.lower < margin) z[k] = options_.limit_gain_per_s * (margin - (v - l.lower)) / margin;
    if (l.upper - v < margin) z[k] = -options_.limit_gain_per_s * (margin - (l.upper - v)) / margin;
  }
  if (avoid_limits && z.squaredNorm() > 0) out.qdot += null * z;

  double worst = 0;
  for (Eigen::Index k = 0; k < n; ++k) {
    worst = std::max(worst, std::abs(out.qdot[k]) / options_.max_joint_speed_rad_s);
  }
  if (worst > 1) {
    out.qdot /= worst;
    out.speed_limited = true;
  }
  return out;
}

void ArmClik::clamp(Eigen::VectorXd& q) const {
  for (std::size_t k = 0; k < joints_.size(); ++k) {
    auto& v = q[static_cast<Eigen::Index>(joints_[k])];
    v = std::clamp(v, limits_[k].lower, limits_[k].upper);
  }
}

int ArmClik::at_limit(const Eigen::VectorXd& q, double within) const {
  int best = -1;
  double nearest = within;
  for (std::size_t k = 0; k < joints_.size(); ++k) {
    const double v = q[static_cast<Eigen::Index>(joints_[k])];
    const double d = std::min(v - limits_[k].lower, limits_[k].upper - v);
    if (d <= nearest) {
      nearest = d;
      best = static_cast<int>(k);
    }
  }
  return best;
}

Eigen::VectorXd ArmClik::inverse(Eigen::VectorXd q, const Eigen::Isometry3d& target,
                                 bool position_only, int iterations) const {
  // From where the arm is, then, if that ends short (a stretched arm starts at a
  // singularity), from a few postures spread over the joint ranges; the best one wins.
  const auto miss = [&](const Eigen::VectorXd& at) {
    const Vector6d e = error_twist(target, tip_pose(at), 1.0);
    return e.head<3>().norm() +
           (position_only ? 0.0 : options_.orientation_weight_m * e.tail<3>().norm());
  };
  Eigen::VectorXd best = descend(q, target, position_only, iterations);
  double best_miss = miss(best);
  for (const double share : {0.5, 0.3, 0.7}) {
    if (best_miss < 1e-4) break;
    Eigen::VectorXd seed = q;
    for (std::size_t k = 0; k < joints_.size(); ++k) {
      seed[static_cast<Eigen::Index>(joints_[k])] =
          limits_[k].lower + share * (limits_[k].upper - limits_[k].lower);
    }
    Eigen::VectorXd got = descend(seed, target, position_only, iterations);
    const double m = miss(got);
    if (m < best_miss) {
      best = std::move(got);
      best_miss = m;
    }
  }
  return best;
}

Eigen::VectorXd ArmClik::descend(Eigen::VectorXd q, const Eigen::Isometry3d& target,
                                 bool position_only, int iterations) const {
  clamp(q);
  for (int i = 0; i < iterations; ++i) {
    const Vector6d e = error_twist(target, tip_pose(q), 1.0);
    const double err = e.head<3>().norm() +
                       (position_only ? 0.0 : options_.orientation_weight_m * e.tail<3>().norm());
    if (err < 1e-5) break;
    const ClikStep step = solve(q, e, position_only, false);
    // At most 0.2 rad per iteration: the linearisation holds.
    const double biggest = step.qdot.cwiseAbs().maxCoeff();
    const double scale = biggest > 0.2 ? 0.2 / biggest : 1.0;
    for (std::size_t k = 0; k < joints_.size(); ++k) {
      q[static_cast<Eigen::Index>(joints_[k])] += scale * step.qdot[static_cast<Eigen::Index>(k)];
    }
    clamp(q);
  }
  return q;
}

}  // namespace rhr::dls
