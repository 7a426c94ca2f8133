#pragma once
// A scripted march in place for HOAP-3: sway the pelvis over one foot with the hip and
// ankle rolls, lift the other foot by flexing its hip, knee and ankle, and swap. Used by
// the stepping test and the plant benchmark.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace rhr_sim_test {

/// The standing posture the plugin uses by default (crouch 0.25).
inline Eigen::VectorXd standing(const std::vector<std::string>& joints, double c = 0.25) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(joints.size()));
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const auto& n = joints[j];
    const auto ends = [&](const std::string& s) {
      return n.size() >= s.size() && n.compare(n.size() - s.size(), s.size(), s) == 0;
    };
    if (ends("hip_pitch") || ends("ankle_pitch")) q[static_cast<Eigen::Index>(j)] = -c;
    if (ends("knee")) q[static_cast<Eigen::Index>(j)] = 2 * c;
  }
  return q;
}

class SteppingInPlace {
 public:
  /// `names`: the plant's joints; `standing`: the posture to march from.
  SteppingInPlace(const std::vector<std::string>& names, Eigen::VectorXd standing)
      : base_(std::move(standing)) {
    const auto at = [&](const std::string& n) {
      return static_cast<Eigen::Index>(std::find(names.begin(), names.end(), n) - names.begin());
    };
    for (int s = 0; s < 2; ++s) {
      const std::string p = s == 0 ? "r_" : "l_";
      hip_roll_[s] = at(p + "hip_roll");
      ankle_roll_[s] = at(p + "ankle_roll");
      hip_pitch_[s] = at(p + "hip_pitch");
      knee_[s] = at(p + "knee");
      ankle_pitch_[s] = at(p + "ankle_pitch");
    }
  }

  double period_s = 3.0;  ///< one left-right cycle
  double sway_rad = 0.14;
  double lift_rad = 0.2;  ///< extra knee flexion of the lifted leg

  /// Joint targets at time t (s); the first cycle starts from standing.
  Eigen::VectorXd targets(double t) const {
    Eigen::VectorXd q = base_;
    const double ramp = std::min(1.0, t / period_s);
    const double s = ramp * std::sin(2 * 3.14159265358979323846 * t / period_s);
    for (int leg = 0; leg < 2; ++leg) {
      // Both rolls turn about +x: hip +a, ankle -a moves the pelvis towards -y (the right).
      q[hip_roll_[leg]] += sway_rad * s;
      q[ankle_roll_[leg]] -= sway_rad * s;
    }
    // Pelvis over the right foot (s > 0): lift the left, and the other way round.
    const int lifted = s > 0 ? 1 : 0;
    const double amount = std::max(0.0, (std::abs(s) - 0.75) / 0.25);
    q[knee_[lifted]] += lift_rad * amount;
    q[hip_pitch_[lifted]] -= 0.5 * lift_rad * amount;
    q[ankle_pitch_[lifted]] -= 0.5 * lift_rad * amount;
    return q;
  }

 private:
  Eigen::VectorXd base_;
  Eigen::Index hip_roll_[2], ankle_roll_[2], hip_pitch_[2], knee_[2], ankle_pitch_[2];
};

}  // namespace rhr_sim_test
