#include "experiment_command.hpp"

#include <spdlog/spdlog.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "figure.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/experiment/self_exploration.hpp"
#include "rhr/experiment/teaching_experiment.hpp"

namespace rhr::apps {

namespace {

const char* const kHelp = R"(usage:
  rhr experiment spoon-in-cup|reach-grasp-spoon [--trials N] [--seed S]
                 [--controller coupled|decoupled|both] [--demonstrations N] [--k K]
                 [--plot DIR] [--json] [--path DIRS]
  rhr experiment spoon-in-cup|reach-grasp-spoon --refine [--cup-at X,Y] [--spoon-at X,Y]
                 [--trials N] [--refine-iterations I] [--refine-rollouts M] [--seed S]
                 [--controller coupled|decoupled] [--json]

Runs the seed's teaching experiment (§6.2.2) in the Simbody lab: scripted_teacher guides
the lab robot's passive arm through the demonstrations, seds_gmm learns a certified skill
(SEDS), and each of N trials builds the scene afresh and reproduces the skill with dls_arm
under a perturbation drawn from the seed (the target moved up to 5 cm and turned up to 30
degrees before the start, or moved once during the motion, or the hand held back for
0.5 s). Ground truth judges each trial.

--trials N        trials per controller (default 10)
--seed S          the seed of the demonstrations' variation and the perturbations (default 1)
--controller C    coupled (one 6-D policy), decoupled (3-D + 3-D) or both (default coupled)
--plot DIR        SVG figures: demonstrations, reproductions per perturbation, orientation
                  over time, coupled against decoupled (with --controller both)
--json            one JSON line per trial, then one summary line per controller
--path DIRS       plugin directories searched before the standard path
--scenes DIR      write (and keep) the trials' scene files there

--refine          refinement by self-exploration (seed §5.3): the skill taught in the lab is
                  tried in the robot's own world, where the cup (--cup-at, world x,y) or the
                  spoon (--spoon-at) stands elsewhere: N trials of the taught skill, then
                  PoWER (sdk::refine_by_exploration) over the skill's translation and means
                  for I iterations of M tries (default 6 x 8), then N trials of the refined
                  skill under the same perturbations
)";

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

long parse_int(const std::string& s, const std::string& what, long lo, long hi) {
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (end == s.c_str() || *end != '\0' || v < lo || v > hi) {
    throw UsageError(what + ": '" + s + "' is not a whole number in " + std::to_string(lo) +
                     " .. " + std::to_string(hi));
  }
  return v;
}

using experiment::PathSample;
using experiment::Perturbation;

// Two panels side by side in one figure: x–y (top view) and x–z (side view), in cm.
struct Panels {
  Figure fig;
  double gap = 0;
  Panels(const std::string& title, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi)
      : fig(1200, 560, title) {
    gap = (hi.x() - lo.x()) * 1.25;
    const double y0 = std::min(lo.y(), lo.z()), y1 = std::max(hi.y(), hi.z());
    fig.set_view(lo.x(), y0, hi.x() + gap, y1);
    fig.text({20, 50}, "top view (x, y)", 14, {60, 60, 60});
    fig.text({620, 50}, "side view (x, z)", 14, {60, 60, 60});
  }
  void path(const std::vector<PathSample>& p, Colour c, double width, double opacity) {
    std::vector<Eigen::Vector2d> top, side;
    for (const auto& s : p) {
      top.emplace_back(s.position.x(), s.position.y());
      side.emplace_back(s.position.x() + gap, s.position.z());
    }
    if (top.size() < 2) return;
    fig.polyline(top, c, width, opacity);
    fig.polyline(side, c, width, opacity);
    fig.marker(top.back(), c, 5);
    fig.marker(side.back(), c, 5);
  }
  void attractor(const Eigen::Vector3d& a) {
    fig.marker({a.x(), a.y()}, {0, 0, 0}, 9);
    fig.marker({a.x() + gap, a.z()}, {0, 0, 0}, 9);
  }
};

void bounds(const std::vector<PathSample>& p, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  for (const auto& s : p) {
    lo = lo.cwiseMin(s.position);
    hi = hi.cwiseMax(s.position);
  }
}

const Colour kKindColour[] = {{90, 90, 90}, {210, 40, 40}, {40, 110, 210}, {30, 150, 60}};

struct Run {
  experiment::Controller controller;
  experiment::ExperimentResult result;
};

void write_plots(const std::filesystem::path& dir, experiment::Task task,
                 const std::vector<Run>& runs) {
  std::filesystem::create_directories(dir);
  const std::string t = experiment::task_name(task);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const auto& r : runs) {
    for (const auto& d : r.result.taught.demonstrations) bounds(d, lo, hi);
    for (const auto& tr : r.result.trials) bounds(tr.path, lo, hi);
  }
  lo -= Eigen::Vector3d::Constant(0.01);
  hi += Eigen::Vector3d::Constant(0.01);
  const auto& first = runs.front().result;
  const Eigen::Vector3d goal = first.taught.models.front().target.head<3>();
  // Figure 6.9: the demonstrations in the target's frame.
  {
    Panels p(t + ": demonstrations in the " +
                 std::string(task == experiment::Task::SpoonInCup ? "cup" : "spoon") +
                 "'s frame (m)",
             lo, hi);
    for (const auto& d : first.taught.demonstrations) p.path(d, {60, 60, 60}, 1.5, 0.8);
    p.attractor(goal);
    p.fig.save(dir / (t + "-demonstrations.svg"));
  }
  // Figure 6.10: reproductions under each perturbation, beside the demonstrations.
  for (const auto& r : runs) {
    const std::string c = experiment::controller_name(r.controller);
    for (int k = Perturbation::MovedBefore; k <= Perturbation::HeldBack; ++k) {
      Panels p(t + ", " + c + ": reproductions, target " +
                   experiment::perturbation_name(static_cast<Perturbation::Kind>(k)) +
                   " (grey: demonstrations; thin: failed)",
               lo, hi);
      for (const auto& d : r.result.taught.demonstrations) p.path(d, {170, 170, 170}, 1.0, 0.6);
      for (const auto& tr : r.result.trials) {
        if (tr.perturbation.kind != k) continue;
        p.path(tr.path, kKindColour[k], tr.success ? 1.6 : 0.7, tr.success ? 0.9 : 0.6);
      }
      p.attractor(goal);
      p.fig.save(dir /
                 (t + "-" + c + "-" +
                  experiment::perturbation_name(static_cast<Perturbation::Kind>(k)) + ".svg"));
    }
  }
  // Figure 6.11: the orientation (rotation vector in the target's frame) over time.
  for (const auto& r : runs) {
    const std::string c = experiment::controller_name(r.controller);
    double tmax = 0, rmin = 1e9, rmax = -1e9;
    const auto span = [&](const std::vector<PathSample>& p) {
      for (const auto& s : p) {
        tmax = std::max(tmax, s.t_s);
        rmin = std::min(rmin, s.rotation.minCoeff());
        rmax = std::max(rmax, s.rotation.maxCoeff());
      }
    };
    for (const auto& d : r.result.taught.demonstrations) span(d);
    for (const auto& tr : r.result.trials) span(tr.path);
    // Time is drawn at one unit per `ts` seconds so that the panel is about square.
    const double ts = std::max(1e-6, tmax / std::max(1e-6, rmax - rmin));
    Figure fig(900, 600,
               t + ", " + c + ": orientation over time (rotation vector, rad; x: time " +
                   "in units of " + std::to_string(ts).substr(0, 5) + " s)");
    fig.set_view(0, rmin - 0.05, tmax / ts, rmax + 0.05);
    const Colour comp[3] = {{210, 40, 40}, {30, 150, 60}, {40, 110, 210}};
    for (int i = 0; i < 3; ++i) {
      for (const auto& d : r.result.taught.demonstrations) {
        std::vector<Eigen::Vector2d> line;
        for (const auto& s : d) line.emplace_back(s.t_s / ts, s.rotation[i]);
        if (line.size() > 1) fig.polyline(line, comp[i], 2.2, 0.35);
      }
      for (const auto& tr : r.result.trials) {
        std::vector<Eigen::Vector2d> line;
        for (const auto& s : tr.path) line.emplace_back(s.t_s / ts, s.rotation[i]);
        if (line.size() > 1) fig.polyline(line, comp[i], 0.8, 0.8);
      }
    }
    fig.text({20, 50}, "rx red, ry green, rz blue; wide: demonstrations, thin: reproductions", 13,
             {60, 60, 60});
    fig.save(dir / (t + "-" + c + "-orientation.svg"));
  }
  // Figure 6.12: coupled against decoupled, the same perturbations.
  if (runs.size() == 2) {
    Panels p(t + ": coupled (red) against decoupled (blue), the same perturbations", lo, hi);
    const Colour cc[2] = {{210, 40, 40}, {40, 110, 210}};
    for (std::size_t i = 0; i < 2; ++i) {
      for (const auto& tr : runs[i].result.trials)
        p.path(tr.path, cc[i], tr.success ? 1.3 : 0.6, 0.7);
    }
    p.attractor(goal);
    p.fig.save(dir / (t + "-coupled-vs-decoupled.svg"));
  }
}

}  // namespace

int run_experiment_command(const std::vector<std::string>& args) {
  try {
    if (args.empty() || args[0] == "--help" || args[0] == "-h") {
      std::fputs(kHelp, args.empty() ? stderr : stdout);
      return args.empty() ? 2 : 0;
    }
    experiment::ExperimentOptions o;
    o.task = experiment::task_from_name(args[0]);
    std::vector<experiment::Controller> controllers{experiment::Controller::Coupled};
    bool json = false, refine = false;
    std::string plot, paths;
    experiment::LabLayout world;
    experiment::RefinementExperimentOptions ro;
    for (std::size_t i = 1; i < args.size(); ++i) {
      const std::string& a = args[i];
      if (a == "--json") {
        json = true;
        continue;
      }
      if (a == "--refine") {
        refine = true;
        continue;
      }
      if (a == "--help") {
        std::fputs(kHelp, stdout);
        return 0;
      }
      if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
      const std::string& v = args[++i];
      if (a == "--trials") {
        o.trials = static_cast<int>(parse_int(v, a, 0, 100000));
      } else if (a == "--seed") {
        o.seed = static_cast<std::uint64_t>(parse_int(v, a, 0, 2147483647));
      } else if (a == "--demonstrations") {
        o.demonstrations = static_cast<int>(parse_int(v, a, 1, 50));
      } else if (a == "--k") {
        o.components = static_cast<int>(parse_int(v, a, 1, 64));
      } else if (a == "--controller") {
        if (v == "both") {
          controllers = {experiment::Controller::Coupled, experiment::Controller::Decoupled};
        } else {
          controllers = {experiment::controller_from_name(v)};
        }
      } else if (a == "--cup-at" || a == "--spoon-at") {
        const auto comma = v.find(',');
        if (comma == std::string::npos) throw UsageError(a + " needs X,Y (world, m)");
        const Eigen::Vector2d xy(std::stod(v.substr(0, comma)), std::stod(v.substr(comma + 1)));
        if (!xy.allFinite()) throw UsageError(a + ": not finite");
        (a == "--cup-at" ? world.cup_xy : world.spoon_xy) = xy;
      } else if (a == "--refine-iterations") {
        ro.search.iterations = static_cast<int>(parse_int(v, a, 1, 1000));
      } else if (a == "--refine-rollouts") {
        ro.search.rollouts = static_cast<int>(parse_int(v, a, 1, 1000));
      } else if (a == "--orientation-scale") {
        o.orientation_scale_m = std::stod(v);
      } else if (a == "--scenes") {
        o.work_dir = v;
      } else if (a == "--plot") {
        plot = v;
      } else if (a == "--path") {
        paths = v;
      } else {
        throw UsageError("unknown option '" + a + "'");
      }
    }
    o.record_paths = !plot.empty();
    core::SearchPath path;
    path.add_list(paths, "--path");
    const auto standard = core::SearchPath::standard({});
    path.dirs.insert(path.dirs.end(), standard.dirs.begin(), standard.dirs.end());
    core::PluginLoader loader(core::PluginCatalog::discover(path));

    if (refine) {
      o.controller = controllers.front();
      ro.world = world;
      ro.evaluation_trials = std::max(1, o.trials);
      experiment::TeachingLab lab(loader, o);
      const auto taught = lab.teach();
      const auto r = experiment::refine_in_world(lab, taught, ro);
      const auto rate = [](int k, std::size_t n) { return n ? static_cast<double>(k) / n : 0.0; };
      const auto& meta = r.refinement.model.metadata;
      if (json) {
        for (const auto& t : r.tries) {
          std::printf("{\"refine_try\":%d,\"reward\":%.4f,\"success\":%s}\n", t.trial - 1000,
                      t.score, t.success ? "true" : "false");
        }
        std::printf(
            "{\"refine\":true,\"task\":\"%s\",\"controller\":\"%s\",\"cup_world\":[%g,%g],"
            "\"spoon_world\":[%g,%g],\"trials\":%d,\"success_rate_before\":%g,"
            "\"success_rate_after\":%g,\"exploration_tries\":%zu,\"translation\":\"%s\","
            "\"mean_rewards\":\"%s\",\"wall_time_s\":%.1f}\n",
            experiment::task_name(o.task), experiment::controller_name(o.controller),
            world.cup_xy.x(), world.cup_xy.y(), world.spoon_xy.x(), world.spoon_xy.y(),
            ro.evaluation_trials, rate(r.successes_before, r.before.size()),
            rate(r.successes_after, r.after.size()), r.tries.size(),
            meta.at("refinement_translation").c_str(), meta.at("refinement_mean_rewards").c_str(),
            r.wall_time_s);
      } else {
        std::printf("taught skill in the robot's world: %d of %zu trials succeeded\n",
                    r.successes_before, r.before.size());
        std::printf("exploration: %zu tries, mean reward per iteration %s, translation %s\n",
                    r.tries.size(), meta.at("refinement_mean_rewards").c_str(),
                    meta.at("refinement_translation").c_str());
        std::printf("refined skill: %d of %zu trials succeeded (%.1f s wall)\n", r.successes_after,
                    r.after.size(), r.wall_time_s);
      }
      return 0;
    }

    std::vector<Run> runs;
    for (const auto c : controllers) {
      o.controller = c;
      o.on_trial = [&](const experiment::TrialResult& r) {
        if (json) {
          std::printf("%s\n", experiment::trial_json(r, o.task, c).c_str());
        } else {
          std::printf("trial %d (%s): %s, %s\n", r.trial,
                      experiment::perturbation_name(r.perturbation.kind),
                      r.success ? "success" : "FAILED", r.outcome.c_str());
        }
        std::fflush(stdout);
      };
      Run run{c, experiment::run_experiment(loader, o)};
      if (!json) {
        std::string ends;
        for (std::size_t d = 0; d < run.result.taught.demonstrations.size(); ++d) {
          const auto& last = run.result.taught.demonstrations[d].back().position;
          char b[96];
          std::snprintf(b, sizeof b, "%s(%.3f %.3f %.3f) %.3f", d ? ", " : "", last.x(), last.y(),
                        last.z(), run.result.taught.end_errors_m[d]);
          ends += b;
        }
        std::printf(
            "taught: %zu demonstrations ending at (target frame, m; distance from the "
            "teacher's goal): %s\n",
            run.result.taught.demonstrations.size(), ends.c_str());
      }
      if (json) {
        std::printf("%s\n", experiment::summary_json(run.result, o.task, c).c_str());
      } else {
        std::printf(
            "%s, %s: %d of %zu trials succeeded (%.1f %%) in %.1f s wall, %.1f s simulated\n",
            experiment::task_name(o.task), experiment::controller_name(c), run.result.successes,
            run.result.trials.size(),
            run.result.trials.empty()
                ? 0.0
                : 100.0 * run.result.successes / static_cast<double>(run.result.trials.size()),
            run.result.wall_time_s, run.result.sim_time_s);
      }
      std::fflush(stdout);
      runs.push_back(std::move(run));
    }
    if (!plot.empty()) write_plots(plot, o.task, runs);
    return 0;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "rhr experiment: %s\n%s", e.what(), kHelp);
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "rhr experiment: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rhr experiment: %s\n", e.what());
    return 1;
  }
}

}  // namespace rhr::apps
