#pragma once
/// @file
/// The stability certificate of a skill model, recomputed from the model's own
/// parameters. A model's stored `stability_margins` are what its learner (or a document)
/// claims; whoever executes a model checks it with certify() instead of trusting them.
///
/// A mixture read by GMR, ẋ = Σ_k h_k(x) (A_k x + b_k) with A_k = Σ_k^{ẋx} (Σ_k^{x})⁻¹ and
/// b_k = μ_k^{ẋ} − A_k μ_k^{x}, has the target x* as its globally asymptotically stable
/// attractor when, for every component (Khansari-Zadeh & Billard 2011, Theorem 1):
///   - A_k + A_kᵀ is negative definite, and
///   - b_k = −A_k x*, i.e. every component's own field vanishes at the target.

#include <cstddef>
#include <string>
#include <vector>

#include "rhr/sdk/skill.hpp"

namespace rhr::sdk {

/// What certify() found, per component and as a verdict.
struct StabilityCertificate {
  /// Per component, the largest eigenvalue of A_k + A_kᵀ (must be negative).
  std::vector<double> max_eigenvalues;
  /// Per component, the distance from the target to the point where the component's own
  /// field vanishes, in the state's units (0 for an exact SEDS model; NaN when A_k is not
  /// negative definite, where that point is not defined).
  std::vector<double> attractor_offsets;
  /// The largest attractor offset that still counts as "at the target": 1e-6 times the
  /// task's scale (the largest distance of a component's state mean from the target, or
  /// of a component's state standard deviation, sqrt(trace Σ_k^{x})).
  double attractor_tolerance = 0;
  /// Both conditions hold for every component.
  bool certified = false;
  /// Empty when certified; otherwise the first failing component and why, e.g.
  /// `component 2: the largest eigenvalue of A_2 + A_2ᵀ is 0.31, not negative`.
  std::string reason;
};

/// Recomputes the stability conditions from `model`'s priors, means and covariances and
/// its `target`; the model's `stability_margins` and metadata are not consulted. The
/// model must be well-formed (as from_document() leaves it): K components of 2D means
/// and 2D × 2D positive definite covariances. Throws std::invalid_argument otherwise.
StabilityCertificate certify(const SkillModel& model);

}  // namespace rhr::sdk
