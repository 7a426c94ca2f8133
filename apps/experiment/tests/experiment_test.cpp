// The teaching experiments on the real plugins (simbody, scripted_teacher, seds_gmm,
// dls_arm), a few trials each: every perturbation kind once per task and controller, judged
// by ground truth. The README's table holds the 100-trial runs of `rhr experiment`.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/experiment/teaching_experiment.hpp"
#include "rhr/sdk/stability.hpp"

namespace {

using rhr::experiment::Controller;
using rhr::experiment::Perturbation;
using rhr::experiment::Task;

const rhr::core::PluginLoader& loader() {
  static rhr::core::PluginLoader l = [] {
    rhr::core::SearchPath path;
    path.add(RHR_PLUGIN_DIR, "test");
    return rhr::core::PluginLoader(rhr::core::PluginCatalog::discover(path));
  }();
  return l;
}

rhr::experiment::ExperimentOptions options(Task task, Controller controller) {
  rhr::experiment::ExperimentOptions o;
  o.task = task;
  o.controller = controller;
  o.seed = 3;
  o.models_dir = RHR_SOURCE_DIR "/models";
  o.record_paths = true;
  return o;
}

// One trial of each kind, the moves and turns at the ends of their ranges.
std::vector<Perturbation> hard_perturbations() {
  Perturbation before;
  before.kind = Perturbation::MovedBefore;
  before.shift_m = {0.04, -0.04};
  before.turn_rad = 25 * 3.14159265358979 / 180;
  Perturbation during = before;
  during.kind = Perturbation::MovedDuring;
  during.shift_m = {-0.04, 0.04};
  during.turn_rad = -25 * 3.14159265358979 / 180;
  during.at_s = 0.5;
  Perturbation held;
  held.kind = Perturbation::HeldBack;
  held.at_s = 0.3;
  held.hold_s = 0.5;
  held.hold_force_n = {-3.5, 0, -3.5};
  return {before, during, held};
}

void run_few(Task task, Controller controller) {
  rhr::experiment::TeachingLab lab(loader(), options(task, controller));
  const auto taught = lab.teach();
  ASSERT_EQ(taught.demonstrations.size(), 5u);
  for (double e : taught.end_errors_m) EXPECT_LT(e, 0.02) << "a demonstration ended off its goal";
  ASSERT_EQ(taught.models.size(), controller == Controller::Coupled ? 1u : 2u);
  for (const auto& m : taught.models) {
    const auto c = rhr::sdk::certify(m);
    EXPECT_TRUE(c.certified) << m.dimension() << "-D: " << c.reason;
  }
  int i = 0;
  for (const auto& p : hard_perturbations()) {
    SCOPED_TRACE(rhr::experiment::perturbation_name(p.kind));
    const auto r = lab.trial(i++, taught.models, p);
    EXPECT_TRUE(r.success) << r.outcome;
    EXPECT_EQ(r.arm_status, "completed");
    EXPECT_GT(r.duration_s, 0.3);
    EXPECT_FALSE(r.path.empty());
    const std::string line = rhr::experiment::trial_json(r, task, controller);
    EXPECT_NE(line.find("\"success\":true"), std::string::npos) << line;
    EXPECT_NE(line.find("\"object_final_world\":["), std::string::npos) << line;
    if (task == Task::SpoonInCup) {
      // The spoon ended where the cup stands, not where it was picked up.
      EXPECT_LT(std::hypot(r.object_final_world.x() - r.target_final_world.x(),
                           r.object_final_world.y() - r.target_final_world.y()),
                0.045);
    } else {
      EXPECT_GT(r.object_final_world.z(), lab.options().layout.table_top_m + 0.03);
    }
  }
}

TEST(TeachingExperiment, SpoonInCupCoupledSucceedsUnderEachPerturbation) {
  run_few(Task::SpoonInCup, Controller::Coupled);
}
TEST(TeachingExperiment, SpoonInCupDecoupledSucceedsUnderEachPerturbation) {
  run_few(Task::SpoonInCup, Controller::Decoupled);
}
TEST(TeachingExperiment, ReachGraspSpoonCoupledSucceedsUnderEachPerturbation) {
  run_few(Task::ReachGraspSpoon, Controller::Coupled);
}
TEST(TeachingExperiment, ReachGraspSpoonDecoupledSucceedsUnderEachPerturbation) {
  run_few(Task::ReachGraspSpoon, Controller::Decoupled);
}

TEST(TeachingExperiment, PerturbationsAreDrawnFromTheSeedWithinTheirRanges) {
  int kinds[4] = {0, 0, 0, 0};
  for (int i = 0; i < 300; ++i) {
    const auto p = rhr::experiment::draw_perturbation(5, i);
    ++kinds[p.kind];
    EXPECT_LE(p.shift_m.cwiseAbs().maxCoeff(), 0.05);
    EXPECT_LE(std::abs(p.turn_rad), 30 * 3.14159265358979 / 180 + 1e-12);
    if (p.kind == Perturbation::HeldBack) {
      EXPECT_DOUBLE_EQ(p.hold_s, 0.5);
    }
    const auto again = rhr::experiment::draw_perturbation(5, i);
    EXPECT_EQ(again.kind, p.kind);
    EXPECT_EQ(again.shift_m, p.shift_m);
  }
  EXPECT_EQ(kinds[Perturbation::None], 0);
  for (int k = 1; k <= 3; ++k) EXPECT_GT(kinds[k], 70) << "kind " << k;
  EXPECT_NE(rhr::experiment::draw_perturbation(6, 0).shift_m,
            rhr::experiment::draw_perturbation(5, 0).shift_m);
}

TEST(TeachingExperiment, UnknownNamesAreRefusedWithTheKnownOnes) {
  try {
    rhr::experiment::task_from_name("spoon-in-mug");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("spoon-in-cup"), std::string::npos) << e.what();
  }
  EXPECT_THROW(rhr::experiment::controller_from_name("both"), std::invalid_argument);
  auto o = options(Task::SpoonInCup, Controller::Coupled);
  o.trials = -1;
  EXPECT_THROW(rhr::experiment::TeachingLab(loader(), o), std::invalid_argument);
}

}  // namespace
