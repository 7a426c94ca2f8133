#include "rhr/sdk/task_space.hpp"

#include <cmath>
#include <stdexcept>

namespace rhr::sdk {

namespace {

using rhr::sdk::kPi;
constexpr double kSmallAngle = 1e-6;

// Principal axis-angle, angle in [0, pi].
AxisAngle principal(const Eigen::Matrix3d& R) {
  AxisAngle a;
  const double c = std::clamp((R.trace() - 1) / 2, -1.0, 1.0);
  a.angle = std::acos(c);
  const Eigen::Vector3d w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  if (a.angle < kSmallAngle) {
    a.axis = Eigen::Vector3d::UnitZ();
  } else if (kPi - a.angle < 1e-4) {
    // Near pi the skew part vanishes; the axis comes from R + I = 2 s s^T (+ small terms).
    const Eigen::Matrix3d S = (R + Eigen::Matrix3d::Identity()) / 2;
    Eigen::Index i = 0;
    S.diagonal().maxCoeff(&i);
    a.axis = S.col(i) / std::sqrt(std::max(S(i, i), 1e-300));
    a.axis.normalize();
    if (w.dot(a.axis) < 0) a.axis = -a.axis;
  } else {
    a.axis = w / (2 * std::sin(a.angle));
    a.axis.normalize();
  }
  return a;
}

double distance(const AxisAngle& a, const AxisAngle& b) {
  return (a.axis - b.axis).squaredNorm() + (a.angle - b.angle) * (a.angle - b.angle);
}

}  // namespace

AxisAngle continuous_axis_angle(const Eigen::Matrix3d& R, const AxisAngle* previous) {
  AxisAngle p = principal(R);
  if (!previous) return p;
  if (p.angle < kSmallAngle) {
    // The identity: any axis will do, so keep the previous one and the angle's branch.
    AxisAngle keep = *previous;
    keep.angle = std::round(previous->angle / (2 * kPi)) * 2 * kPi;
    return keep;
  }
  // The same rotation, written the ways a continuous motion may need, including the
  // previous angle's turn count.
  const double turns = std::round((previous->angle - p.angle) / (2 * kPi));
  AxisAngle best = p;
  double best_d = INFINITY;
  for (int k = -1; k <= 1; ++k) {
    const double shift = 2 * kPi * (turns + k);
    const AxisAngle candidates[2] = {{p.axis, p.angle + shift}, {-p.axis, -p.angle + shift}};
    for (const auto& c : candidates) {
      const double d = distance(c, *previous);
      if (d < best_d) {
        best_d = d;
        best = c;
      }
    }
  }
  return best;
}

std::vector<std::string> task_space_names(TaskSpaceParts parts, OrientationCoordinates coords) {
  std::vector<std::string> names;
  if (parts != TaskSpaceParts::Orientation) names = {"x", "y", "z"};
  if (parts != TaskSpaceParts::Position) {
    if (coords == OrientationCoordinates::AxisAngle) {
      names.insert(names.end(), {"sx", "sy", "sz", "phi"});
    } else {
      names.insert(names.end(), {"rx", "ry", "rz"});
    }
  }
  return names;
}

void JointRecorder::sample(const Plant& plant) {
  const JointState s = plant.joint_state();
  if (!times_.empty() && !(s.time_s > times_.back())) return;  // one sample per instant
  times_.push_back(s.time_s);
  samples_.push_back(s.position);
  const auto n = static_cast<Eigen::Index>(times_.size());
  trajectory_.time_s = Eigen::Map<const Eigen::VectorXd>(times_.data(), n);
  trajectory_.q.resize(s.position.size(), n);
  for (Eigen::Index i = 0; i < n; ++i) trajectory_.q.col(i) = samples_[static_cast<std::size_t>(i)];
}

DemonstrationSet to_task_space(const RobotModel& model, const std::string& link,
                               const std::vector<JointTrajectory>& trajectories,
                               const Eigen::Isometry3d& target, TaskSpaceParts parts,
                               OrientationCoordinates coords) {
  if (!model.has_link(link)) throw std::out_of_range("robot has no link '" + link + "'");
  DemonstrationSet set;
  set.state_names = task_space_names(parts, coords);
  set.frame = "target";
  const Eigen::Isometry3d to_target = target.inverse();
  const auto D = static_cast<Eigen::Index>(set.state_names.size());
  for (const auto& tr : trajectories) {
    if (static_cast<std::size_t>(tr.q.rows()) != model.dof() || tr.q.cols() != tr.time_s.size()) {
      throw std::invalid_argument("trajectory " + std::to_string(tr.id) + " has " +
                                  std::to_string(tr.q.rows()) + " joints and " +
                                  std::to_string(tr.q.cols()) + " samples for " +
                                  std::to_string(tr.time_s.size()) + " times; the robot has " +
                                  std::to_string(model.dof()) + " joints");
    }
    Demonstration d;
    d.id = tr.id;
    d.time_s = tr.time_s;
    d.position.resize(D, tr.q.cols());
    AxisAngle prev;
    bool have_prev = false;
    for (Eigen::Index i = 0; i < tr.q.cols(); ++i) {
      const Eigen::Isometry3d pose = to_target * model.link_pose(tr.q.col(i), link);
      Eigen::Index r = 0;
      if (parts != TaskSpaceParts::Orientation) {
        d.position.block<3, 1>(0, i) = pose.translation();
        r = 3;
      }
      if (parts != TaskSpaceParts::Position) {
        const AxisAngle a = continuous_axis_angle(pose.linear(), have_prev ? &prev : nullptr);
        prev = a;
        have_prev = true;
        if (coords == OrientationCoordinates::AxisAngle) {
          d.position.block<3, 1>(r, i) = a.axis;
          d.position(r + 3, i) = a.angle;
        } else {
          d.position.block<3, 1>(r, i) = a.angle * a.axis;
        }
      }
    }
    set.demos.push_back(std::move(d));
  }
  return set;
}

Eigen::Isometry3d task_space_pose(const Eigen::VectorXd& state, const Eigen::Isometry3d& target,
                                  TaskSpaceParts parts, OrientationCoordinates coords,
                                  const Eigen::Isometry3d& rest) {
  const auto expected = static_cast<Eigen::Index>(task_space_names(parts, coords).size());
  if (state.size() != expected) {
    throw std::invalid_argument("task-space state has " + std::to_string(state.size()) +
                                " entries; expected " + std::to_string(expected));
  }
  Eigen::Isometry3d local = target.inverse() * rest;
  Eigen::Index r = 0;
  if (parts != TaskSpaceParts::Orientation) {
    local.translation() = state.head<3>();
    r = 3;
  }
  if (parts != TaskSpaceParts::Position) {
    Eigen::Vector3d axis;
    double angle;
    if (coords == OrientationCoordinates::AxisAngle) {
      axis = state.segment<3>(r);
      angle = state[r + 3];
    } else {
      const Eigen::Vector3d rv = state.segment<3>(r);
      angle = rv.norm();
      axis = angle > 0 ? Eigen::Vector3d(rv / angle) : Eigen::Vector3d::UnitZ();
    }
    // A learned axis drifts off unit length; only its direction carries meaning.
    const double n = axis.norm();
    local.linear() = n > 1e-12 ? Eigen::AngleAxisd(angle, axis / n).toRotationMatrix()
                               : Eigen::Matrix3d::Identity();
  }
  return target * local;
}

DecoupledPolicy::DecoupledPolicy(std::shared_ptr<const Policy> position,
                                 std::shared_ptr<const Policy> orientation)
    : position_(std::move(position)), orientation_(std::move(orientation)) {
  if (!position_ || !orientation_)
    throw std::invalid_argument("decoupled policy needs two policies");
}

std::size_t DecoupledPolicy::dimension() const {
  return position_->dimension() + orientation_->dimension();
}

Eigen::VectorXd DecoupledPolicy::velocity(const Eigen::VectorXd& x) const {
  const auto p = static_cast<Eigen::Index>(position_->dimension());
  const auto o = static_cast<Eigen::Index>(orientation_->dimension());
  if (x.size() != p + o) {
    throw std::invalid_argument("decoupled state has " + std::to_string(x.size()) +
                                " entries; expected " + std::to_string(p + o));
  }
  Eigen::VectorXd v(p + o);
  v.head(p) = position_->velocity(x.head(p));
  v.tail(o) = orientation_->velocity(x.tail(o));
  return v;
}

}  // namespace rhr::sdk
