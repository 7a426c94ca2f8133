#include "skill_command.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "figure.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/demonstration_io.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "rhr/sdk/stability.hpp"

namespace rhr::apps {

namespace {

const char* const kHelp = R"(usage:
  rhr skill learn --demos FILE.csv --state x,y[,...] [--velocity vx,vy,...]
                  [--method seds|gmr] [--objective likelihood|mse] [--k K] [--k-max N]
                  [--learner PLUGIN] [--path DIRS] --out MODEL.yaml
  rhr skill reproduce --model MODEL.yaml --from x0,y0[,...] [--dt S] [--steps N]
                  [--allow-uncertified] [--learner PLUGIN] [--path DIRS] --out TRAJ.csv
  rhr skill plot --model MODEL.yaml --demos FILE.csv [--allow-uncertified]
                  [--learner PLUGIN] [--path DIRS] --out FIGURE.svg|.png

learn     fits a skill model to demonstrations (CSV with demo, t and state columns;
          velocities are estimated when no --velocity columns are named)
reproduce integrates the model's velocity field from a start state
plot      draws demonstrations, Gaussians, streamlines of the field and reproductions
          from each demonstration's start (the figures of seed §4.3)
)";

struct Options {
  std::map<std::string, std::string> values;
  bool allow_uncertified = false;
  std::string get(const std::string& k, const std::string& def = "") const {
    auto it = values.find(k);
    return it == values.end() ? def : it->second;
  }
  bool has(const std::string& k) const { return values.count(k) != 0; }
};

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream is(s);
  while (std::getline(is, cur, sep)) {
    if (!cur.empty()) out.push_back(cur);
  }
  return out;
}

Options parse(const std::vector<std::string>& args, std::size_t from,
              const std::vector<std::string>& allowed) {
  Options o;
  for (std::size_t i = from; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--allow-uncertified") {
      o.allow_uncertified = true;
      continue;
    }
    if (std::find(allowed.begin(), allowed.end(), a) == allowed.end()) {
      throw UsageError("unknown option '" + a + "'");
    }
    if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
    o.values[a] = args[++i];
  }
  return o;
}

double parse_number(const std::string& s, const std::string& what) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || !std::isfinite(v)) {
    throw UsageError(what + ": '" + s + "' is not a number");
  }
  return v;
}

// Runs a call into the learner plugin, turning its exceptions into std::runtime_error: an
// exception type the plugin defines must not outlive the library, which is unloaded when
// the handle goes out of scope during unwinding.
template <class F>
auto in_plugin(F&& call) {
  try {
    return call();
  } catch (const UsageError&) {
    throw;
  } catch (const std::exception& e) {
    throw std::runtime_error(e.what());
  }
}

// The learner component, loaded by name through the runtime and configured.
struct LearnerHandle {
  std::unique_ptr<core::PluginLoader> loader;
  core::ComponentHandle handle;
  sdk::Learner* learner = nullptr;
};

LearnerHandle make_learner(const Options& o, const sdk::Params& overrides) {
  core::SearchPath path;
  path.add_list(o.get("--path"), "--path");
  auto standard = core::SearchPath::standard({});
  path.dirs.insert(path.dirs.end(), standard.dirs.begin(), standard.dirs.end());
  LearnerHandle h;
  h.loader = std::make_unique<core::PluginLoader>(core::PluginCatalog::discover(path));
  h.handle = h.loader->create(o.get("--learner", "seds_gmm"), sdk::Kind::Learner);
  h.learner = h.handle.as<sdk::Learner>();
  sdk::Params p;
  for (const auto& spec : h.handle.info().parameters) {
    auto it = overrides.values().find(spec.name);
    if (it == overrides.values().end()) continue;
    const std::string problem = spec.check(it->second);
    if (!problem.empty()) throw UsageError(spec.name + ": " + problem);
    p.set(spec.name, it->second);
  }
  for (const auto& [name, value] : overrides.values()) {
    if (!p.has(name)) {
      throw UsageError("learner '" + h.handle.info().name + "' has no parameter '" + name + "'");
    }
  }
  p.apply_defaults(h.handle.info().parameters);
  sdk::ComponentContext ctx;
  ctx.role = "skill";
  ctx.name = "learner";
  ctx.logger = spdlog::default_logger();
  in_plugin([&] { h.learner->configure(ctx, p); });
  return h;
}

// Terminal progress: a bar redrawn in place on a terminal, a line per 10 % otherwise.
sdk::ProgressCallback progress_printer() {
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  auto last = std::make_shared<int>(-1);
  return [tty, last](const sdk::LearnProgress& p) {
    const int pct = static_cast<int>(std::lround(p.fraction * 100));
    if (tty) {
      const int filled = pct / 5;
      std::fprintf(stderr, "\r%-8s [%.*s%*s] %3d%%  %s %d  %.6g ", p.stage.c_str(), filled,
                   "####################", 20 - filled, "", pct,
                   p.stage == "em" ? "iteration" : "step", p.iteration, p.objective);
      if (p.stage == "done") std::fprintf(stderr, "\n");
    } else if (pct / 10 != *last / 10 || p.stage == "done") {
      std::fprintf(stderr, "%s: %d%% (iteration %d, %.6g)\n", p.stage.c_str(), pct, p.iteration,
                   p.objective);
    }
    *last = pct;
    return true;
  };
}

int learn(const Options& o) {
  for (const char* k : {"--demos", "--state", "--out"}) {
    if (!o.has(k)) throw UsageError(std::string("learn needs ") + k);
  }
  const auto state = split(o.get("--state"), ',');
  const auto velocity = split(o.get("--velocity"), ',');
  if (!velocity.empty() && velocity.size() != state.size()) {
    throw UsageError("--velocity names " + std::to_string(velocity.size()) + " columns for " +
                     std::to_string(state.size()) + " state columns");
  }
  const sdk::DemonstrationSet demos = sdk::read_demonstrations(o.get("--demos"), state, velocity);
  sdk::Params p;
  if (o.has("--method")) p.set("method", o.get("--method"));
  if (o.has("--objective")) p.set("objective", o.get("--objective"));
  if (o.has("--k")) p.set("k", static_cast<std::int64_t>(parse_number(o.get("--k"), "--k")));
  if (o.has("--k-max")) {
    p.set("k_max", static_cast<std::int64_t>(parse_number(o.get("--k-max"), "--k-max")));
  }
  auto h = make_learner(o, p);
  const auto t0 = std::chrono::steady_clock::now();
  sdk::SkillModel model = in_plugin([&] { return h.learner->learn(demos, progress_printer()); });
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  model.metadata["source"] = o.get("--demos");
  model.metadata["learner"] = h.handle.info().name + " " + h.handle.info().plugin_version;
  sdk::save_skill(model, o.get("--out"));
  const sdk::StabilityCertificate cert = sdk::certify(model);
  const double worst = *std::max_element(cert.max_eigenvalues.begin(), cert.max_eigenvalues.end());
  std::printf(
      "%s: %s, %zu-D, K=%zu, from %zu demonstrations in %.2f s; %s\n", o.get("--out").c_str(),
      model.method.c_str(), model.dimension(), model.components(), demos.demos.size(), secs,
      cert.certified
          ? ("certified stable (largest eigenvalue of A+A^T: " + std::to_string(worst) + ")")
                .c_str()
          : ("NOT certified stable: " + cert.reason).c_str());
  return 0;
}

std::vector<Eigen::VectorXd> rollout(const sdk::Policy& policy, Eigen::VectorXd x,
                                     const Eigen::VectorXd& target, double dt, long steps) {
  std::vector<Eigen::VectorXd> path{x};
  const double start = std::max(1e-12, (x - target).norm());
  for (long i = 0; i < steps; ++i) {
    // Midpoint rule: second order, and as cheap as it gets for a field this smooth.
    const Eigen::VectorXd k1 = policy.velocity(x);
    x += dt * policy.velocity(x + 0.5 * dt * k1);
    if (!x.allFinite()) throw std::runtime_error("the reproduction diverged (non-finite state)");
    path.push_back(x);
    if ((x - target).norm() < 1e-6 * start) break;
  }
  return path;
}

// The CLI executes a model only when the certificate recomputed from its parameters holds,
// whatever the document or the learner claims.
void require_certified(const sdk::SkillModel& model, const Options& o) {
  if (o.allow_uncertified) return;
  const sdk::StabilityCertificate cert = sdk::certify(model);
  if (!cert.certified) {
    throw std::runtime_error(o.get("--model") + ": not certified stable (" + cert.reason +
                             "); pass --allow-uncertified to reproduce it anyway");
  }
}

int reproduce(const Options& o) {
  for (const char* k : {"--model", "--from", "--out"}) {
    if (!o.has(k)) throw UsageError(std::string("reproduce needs ") + k);
  }
  const sdk::SkillModel model = sdk::load_skill(o.get("--model"));
  const auto from = split(o.get("--from"), ',');
  if (from.size() != model.dimension()) {
    throw UsageError("--from has " + std::to_string(from.size()) +
                     " values; the model's state is " + std::to_string(model.dimension()) + "-D");
  }
  Eigen::VectorXd x0(static_cast<Eigen::Index>(from.size()));
  for (std::size_t i = 0; i < from.size(); ++i) {
    x0[static_cast<Eigen::Index>(i)] = parse_number(from[i], "--from");
  }
  const double dt = parse_number(o.get("--dt", "0.01"), "--dt");
  const double steps = parse_number(o.get("--steps", "100000"), "--steps");
  if (!(dt > 0) || !(steps >= 1)) throw UsageError("--dt and --steps must be positive");
  require_certified(model, o);
  sdk::Params p;
  if (o.allow_uncertified) p.set("allow_uncertified", true);
  auto h = make_learner(o, p);
  auto policy = in_plugin([&] { return h.learner->policy(model); });
  const auto path = rollout(*policy, x0, model.target, dt, static_cast<long>(steps));
  sdk::DemonstrationSet out;
  out.state_names = model.state_names;
  out.frame = model.frame;
  sdk::Demonstration d;
  d.id = 0;
  const auto n = static_cast<Eigen::Index>(path.size());
  d.time_s.resize(n);
  d.position.resize(x0.size(), n);
  d.velocity.resize(x0.size(), n);
  for (Eigen::Index i = 0; i < n; ++i) {
    d.time_s[i] = static_cast<double>(i) * dt;
    d.position.col(i) = path[static_cast<std::size_t>(i)];
    d.velocity.col(i) = policy->velocity(path[static_cast<std::size_t>(i)]);
  }
  out.demos.push_back(d);
  sdk::write_demonstrations(out, o.get("--out"));
  std::printf("%s: %lld samples over %.3f s, ends %.3g from the target\n", o.get("--out").c_str(),
              static_cast<long long>(n), static_cast<double>(n - 1) * dt,
              (path.back() - model.target).norm());
  return 0;
}

int plot(const Options& o) {
  for (const char* k : {"--model", "--demos", "--out"}) {
    if (!o.has(k)) throw UsageError(std::string("plot needs ") + k);
  }
  const sdk::SkillModel model = sdk::load_skill(o.get("--model"));
  const sdk::DemonstrationSet demos = sdk::read_demonstrations(o.get("--demos"), model.state_names);
  require_certified(model, o);
  sdk::Params p;
  if (o.allow_uncertified) p.set("allow_uncertified", true);
  auto h = make_learner(o, p);
  auto policy = in_plugin([&] { return h.learner->policy(model); });

  // The first two state dimensions; further ones are held at the target.
  Eigen::Vector2d lo = model.target.head<2>(), hi = lo;
  for (const auto& d : demos.demos) {
    lo = lo.cwiseMin(d.position.topRows(2).rowwise().minCoeff());
    hi = hi.cwiseMax(d.position.topRows(2).rowwise().maxCoeff());
  }
  const Eigen::Vector2d pad = 0.15 * (hi - lo).cwiseMax(1e-9);
  lo -= pad;
  hi += pad;
  Figure fig(900, 720, "rhr skill: " + o.get("--model"));
  fig.set_view(lo.x(), lo.y(), hi.x(), hi.y());

  const double span = (hi - lo).norm();
  double speed = 0;
  for (const auto& d : demos.demos) {
    for (Eigen::Index i = 0; i + 1 < d.position.cols(); ++i) {
      speed = std::max(speed, (d.position.col(i + 1) - d.position.col(i)).norm() /
                                  (d.time_s[i + 1] - d.time_s[i]));
    }
  }
  const double dt = span / std::max(speed, 1e-12) / 400;  // ~400 steps to cross the view
  auto lift = [&](const Eigen::Vector2d& q) {
    Eigen::VectorXd x = model.target;
    x.head<2>() = q;
    return x;
  };
  // Streamlines from a grid.
  for (int i = 0; i < 14; ++i) {
    for (int j = 0; j < 11; ++j) {
      const Eigen::Vector2d q(lo.x() + (hi.x() - lo.x()) * (i + 0.5) / 14,
                              lo.y() + (hi.y() - lo.y()) * (j + 0.5) / 11);
      std::vector<Eigen::Vector2d> line;
      for (const auto& x : rollout(*policy, lift(q), model.target, dt, 300))
        line.push_back(x.head<2>());
      fig.polyline(line, {110, 140, 200}, 0.8, 0.55);
    }
  }
  // Gaussians: the state marginal of each component, 1 and 2 standard deviations.
  for (std::size_t k = 0; k < model.components(); ++k) {
    const Eigen::Matrix2d S = model.covariances[k].topLeftCorner<2, 2>();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
    const Eigen::Vector2d ev = es.eigenvalues().cwiseMax(0).cwiseSqrt();
    const Eigen::Vector2d axis = es.eigenvectors().col(1);
    const double angle = std::atan2(axis.y(), axis.x());
    for (double n : {2.0, 1.0}) {
      fig.ellipse(model.means[k].head<2>(), n * ev[1], n * ev[0], angle, {240, 170, 60},
                  n == 1.0 ? 0.35 : 0.15, {200, 120, 20});
    }
  }
  for (const auto& d : demos.demos) {
    std::vector<Eigen::Vector2d> line;
    for (Eigen::Index i = 0; i < d.position.cols(); ++i)
      line.push_back(d.position.col(i).head<2>());
    fig.polyline(line, {60, 60, 60}, 2.0, 0.9);
  }
  // Reproductions from each demonstration's start.
  for (const auto& d : demos.demos) {
    Eigen::VectorXd start = model.target;
    start.head(std::min<Eigen::Index>(d.position.rows(), start.size())) = d.position.col(0);
    std::vector<Eigen::Vector2d> line;
    for (const auto& x : rollout(*policy, start, model.target, dt, 20000))
      line.push_back(x.head<2>());
    fig.polyline(line, {210, 30, 40}, 2.0, 1.0);
    fig.marker(d.position.col(0).head<2>(), {60, 60, 60}, 7);
  }
  fig.marker(model.target.head<2>(), {0, 0, 0}, 10);
  fig.text({16, 28},
           model.method + " model, K=" + std::to_string(model.components()) +
               (sdk::certify(model).certified ? ", certified stable" : ", NOT certified"),
           18, {20, 20, 20});
  fig.text({16, 52},
           "grey: demonstrations  red: reproductions  blue: streamlines  orange: Gaussians", 14,
           {80, 80, 80});
  fig.save(o.get("--out"));
  std::printf("%s: %zu demonstrations, %zu Gaussians, %d streamlines\n", o.get("--out").c_str(),
              demos.demos.size(), model.components(), 14 * 11);
  return 0;
}

}  // namespace

int run_skill_command(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::printf("%s", kHelp);
    return args.empty() ? 2 : 0;
  }
  try {
    const std::string& verb = args[0];
    if (std::find(args.begin(), args.end(), "--help") != args.end()) {
      std::printf("%s", kHelp);
      return 0;
    }
    const std::vector<std::string> common = {"--learner", "--path", "--out"};
    auto with = [&](std::vector<std::string> extra) {
      extra.insert(extra.end(), common.begin(), common.end());
      return extra;
    };
    if (verb == "learn") {
      return learn(parse(
          args, 1,
          with({"--demos", "--state", "--velocity", "--method", "--objective", "--k", "--k-max"})));
    }
    if (verb == "reproduce") {
      return reproduce(parse(args, 1, with({"--model", "--from", "--dt", "--steps"})));
    }
    if (verb == "plot") return plot(parse(args, 1, with({"--model", "--demos"})));
    throw UsageError("unknown skill command '" + verb + "' (learn, reproduce, plot)");
  } catch (const UsageError& e) {
    std::fprintf(stderr, "rhr skill: %s\n%s", e.what(), kHelp);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rhr skill %s: %s\n", args[0].c_str(), e.what());
    return 1;
  }
}

}  // namespace rhr::apps
