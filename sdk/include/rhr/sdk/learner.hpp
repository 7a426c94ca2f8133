#pragma once
/// @file
/// Learners: demonstrations -> skill model; skill model -> policy (a velocity field).

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"
#include "rhr/sdk/skill.hpp"

namespace rhr::sdk {

/// A time-invariant policy ẋ = f(x), in the model's frame.
class Policy {
 public:
  virtual ~Policy();
  virtual std::size_t dimension() const = 0;
  /// Velocity at state x (size dimension(); otherwise std::invalid_argument).
  virtual Eigen::VectorXd velocity(const Eigen::VectorXd& x) const = 0;
};

/// Progress of a learning run, reported through the callback.
struct LearnProgress {
  std::string stage;  ///< "init", "em", "optimise", ...
  int iteration = 0;
  double fraction = 0;   ///< of the whole run, in [0, 1]
  double objective = 0;  ///< the stage's figure (log-likelihood, cost)
};

/// Return false to cancel the run (learn then throws std::runtime_error "cancelled").
/// An empty callback is allowed: the run reports to nobody.
using ProgressCallback = std::function<bool(const LearnProgress&)>;

/// Contract (checked by the learner contract suite): learning converging demonstrations
/// gives a model whose policy is ~0 at the target and whose integration from each
/// demonstration's start ends near the target; an empty set, mismatched dimensions or
/// non-finite samples throw std::invalid_argument; a model of a method the learner does
/// not know throws std::invalid_argument from policy().
class Learner : public Component {
 public:
  static constexpr Kind kind = Kind::Learner;
  static constexpr Version interface_version{1, 0};
  static constexpr const char* interface_name = "rhr.learner";
  ~Learner() override;

  /// Methods this learner implements; SkillModel::method is one of them.
  virtual std::vector<std::string> methods() const = 0;
  virtual SkillModel learn(const DemonstrationSet& demos, const ProgressCallback& progress) = 0;
  virtual std::unique_ptr<Policy> policy(const SkillModel& model) const = 0;
};

}  // namespace rhr::sdk
