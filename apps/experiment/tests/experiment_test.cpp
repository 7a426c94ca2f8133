// The teaching experiments on the real plugins (simbody, scripted_teacher, seds_gmm,
// dls_arm), a few trials each: every perturbation kind once per task and controller, judged
// by ground truth. The README's table holds the 100-trial runs of `rhr experiment`.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/experiment/self_exploration.hpp"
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

// Teaches, learns and runs one trial of each kind. What every trial must show: the
// ground-truth figures, a success that agrees with what ground truth says, a JSON line with
// the fields. With the target where it was taught (the hand held back) the
// decoupled skill succeeds; the rates over 100 trials are the README's table.
void run_few(Task task, Controller controller) {
  rhr::experiment::TeachingLab lab(loader(), options(task, controller));
  const auto taught = lab.teach();
  ASSERT_EQ(taught.demonstrations.size(), 5u);
  // The teacher's hand ends within 3 mm of its goal over the spoon; carrying the spoon, whose
  // bowl meets the cup's wall, within 4 cm of the one in the cup.
  for (double e : taught.end_errors_m) {
    EXPECT_LT(e, task == Task::ReachGraspSpoon ? 0.006 : 0.045)
        << "a demonstration ended off its goal";
  }
  ASSERT_EQ(taught.models.size(), controller == Controller::Coupled ? 1u : 2u);
  for (const auto& m : taught.models) {
    const auto c = rhr::sdk::certify(m);
    EXPECT_TRUE(c.certified) << m.dimension() << "-D: " << c.reason;
  }
  int i = 0;
  for (const auto& p : hard_perturbations()) {
    SCOPED_TRACE(rhr::experiment::perturbation_name(p.kind));
    const auto r = lab.trial(i++, taught.models, p);
    EXPECT_GT(r.duration_s, 0.3);
    EXPECT_FALSE(r.path.empty());
    EXPECT_TRUE(r.object_final_world.allFinite() && r.hand_final_world.allFinite());
    EXPECT_GE(r.score, 0.0);
    EXPECT_LE(r.score, 1.0);
    EXPECT_EQ(r.score == 1.0, r.success);
    const std::string line = rhr::experiment::trial_json(r, task, controller);
    for (const char* field :
         {"\"trial\":", "\"perturbation\":{\"kind\":", "\"success\":", "\"object_final_world\":[",
          "\"target_final_world\":[", "\"hand_final_world\":[", "\"duration_s\":"}) {
      EXPECT_NE(line.find(field), std::string::npos) << field << " in " << line;
    }
    if (task == Task::SpoonInCup) {
      // Success is the spoon's centre inside the cup: the spoon ended where the cup stands.
      const double off = std::hypot(r.object_final_world.x() - r.target_final_world.x(),
                                    r.object_final_world.y() - r.target_final_world.y());
      if (r.success) {
        EXPECT_LT(off, lab.options().layout.cup_inner_radius_m + 0.03);
      }
      EXPECT_EQ(r.outcome.rfind("inside", 0) == 0 && r.outcome.find("upright") != std::string::npos,
                r.success)
          << r.outcome;
    } else {
      if (r.success) {
        EXPECT_GT(r.object_final_world.z(), lab.options().layout.table_top_m + 0.025 + 0.03);
      }
      EXPECT_EQ(r.outcome.rfind("held", 0) == 0 && r.success, r.success) << r.outcome;
    }
    if (controller == Controller::Decoupled && p.kind == Perturbation::HeldBack) {
      EXPECT_TRUE(r.success) << r.outcome;
    }
  }
}

TEST(TeachingExperiment, SpoonInCupCoupledRunsUnderEachPerturbation) {
  run_few(Task::SpoonInCup, Controller::Coupled);
}
TEST(TeachingExperiment, SpoonInCupDecoupledRunsUnderEachPerturbation) {
  run_few(Task::SpoonInCup, Controller::Decoupled);
}
TEST(TeachingExperiment, ReachGraspSpoonCoupledRunsUnderEachPerturbation) {
  run_few(Task::ReachGraspSpoon, Controller::Coupled);
}
TEST(TeachingExperiment, ReachGraspSpoonDecoupledRunsUnderEachPerturbation) {
  run_few(Task::ReachGraspSpoon, Controller::Decoupled);
}

TEST(SelfExploration, RefinesInTheRobotsWorldAndKeepsTheCertificate) {
  // A short run: the cup stands 3 cm off where it was taught; two iterations of three tries.
  rhr::experiment::TeachingLab lab(loader(), options(Task::SpoonInCup, Controller::Decoupled));
  const auto taught = lab.teach();
  rhr::experiment::RefinementExperimentOptions o;
  o.world = lab.options().layout;
  o.world.cup_xy += Eigen::Vector2d(-0.01, 0.03);
  o.evaluation_trials = 2;
  o.search.iterations = 2;
  o.search.rollouts = 3;
  const auto r = rhr::experiment::refine_in_world(lab, taught, o);
  EXPECT_EQ(r.before.size(), 2u);
  EXPECT_EQ(r.after.size(), 2u);
  EXPECT_LE(r.tries.size(), 6u);
  EXPECT_GE(r.tries.size(), 3u);
  ASSERT_EQ(r.refined.size(), 2u);
  for (const auto& m : r.refined) EXPECT_TRUE(rhr::sdk::certify(m).certified);
  EXPECT_EQ(r.refined[1].target, taught.models[1].target) << "the orientation model is kept";
  const auto& meta = r.refined[0].metadata;
  EXPECT_EQ(meta.at("refinement_tries"), std::to_string(r.tries.size()));
  EXPECT_NE(meta.at("refinement").find("PoWER"), std::string::npos);
  // The refined attractor moved by the exploration's result, in the cup's frame.
  EXPECT_NEAR((r.refined[0].target - taught.models[0].target).norm(),
              r.refinement.offsets.translation.norm(), 1e-9);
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
