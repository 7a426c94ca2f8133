#pragma once
/// @file
/// Demonstrations and skill models: what the learner consumes and produces, what the
/// store keeps and what a robot reproduces.

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

namespace rhr::sdk {

/// One demonstrated trajectory. Columns are samples.
struct Demonstration {
  int id = 0;
  Eigen::VectorXd time_s;    ///< N, increasing
  Eigen::MatrixXd position;  ///< D × N state (e.g. end-effector position in the target frame)
  Eigen::MatrixXd velocity;  ///< D × N, or empty when the learner must estimate it
};

/// A set of demonstrations of one task.
struct DemonstrationSet {
  std::vector<std::string> state_names;  ///< D names ("x", "y", "z", "sx", ...)
  std::string frame;                     ///< frame the states are expressed in
  std::vector<Demonstration> demos;
};

/// A learned skill: a Gaussian mixture over [state; velocity] (2D dimensions per
/// component) that defines the velocity field ẋ = f(x) by regression, with the
/// attractor `target` in `frame`. `method` names the learner's algorithm ("gmr", "seds").
struct SkillModel {
  std::string method;
  std::vector<std::string> state_names;      ///< D names
  std::string frame;                         ///< frame of the states
  Eigen::VectorXd target;                    ///< D, the attractor
  Eigen::VectorXd priors;                    ///< K, sum to 1
  std::vector<Eigen::VectorXd> means;        ///< K × (2D)
  std::vector<Eigen::MatrixXd> covariances;  ///< K × (2D × 2D)
  /// Stability certificate: per component, the largest eigenvalue of A_k + A_kᵀ
  /// (negative for a certified model). Empty when the method gives none.
  std::vector<double> stability_margins;
  std::map<std::string, std::string> metadata;  ///< training figures, provenance

  std::size_t dimension() const { return state_names.size(); }
  std::size_t components() const { return static_cast<std::size_t>(priors.size()); }
};

}  // namespace rhr::sdk
