// The seds_gmm learner: GMM by EM over [x; xdot], then GMR (seed eqs. 4.2-4.7) or SEDS
// (a globally stable mixture of linear systems). See README.md.
#include <spdlog/spdlog.h>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <sstream>

#include "gmm.hpp"
#include "gmr.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/plugin.hpp"
#include "rhr/sdk/stability.hpp"
#include "seds.hpp"
#include "velocity_estimate.hpp"

namespace rhr::plugins {

namespace {

class GmrPolicy : public sdk::Policy {
 public:
  explicit GmrPolicy(learn::Gmr gmr) : gmr_(std::move(gmr)) {}
  std::size_t dimension() const override { return gmr_.in_dim(); }
  Eigen::VectorXd velocity(const Eigen::VectorXd& x) const override {
    if (static_cast<std::size_t>(x.size()) != gmr_.in_dim() || !x.allFinite()) {
      throw std::invalid_argument("policy state must have " + std::to_string(gmr_.in_dim()) +
                                  " finite entries");
    }
    return gmr_.velocity(x);
  }

 private:
  learn::Gmr gmr_;
};

std::string num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

learn::Gmm to_gmm(const sdk::SkillModel& m) {
  learn::Gmm g;
  g.priors = m.priors;
  const auto D2 = static_cast<Eigen::Index>(2 * m.dimension());
  g.means.resize(D2, static_cast<Eigen::Index>(m.components()));
  for (std::size_t k = 0; k < m.components(); ++k) {
    if (m.means[k].size() != D2 || m.covariances[k].rows() != D2 || m.covariances[k].cols() != D2) {
      throw std::invalid_argument("skill model component " + std::to_string(k) +
                                  " does not have 2D = " + std::to_string(D2) + " dimensions");
    }
    g.means.col(static_cast<Eigen::Index>(k)) = m.means[k];
  }
  g.covs = m.covariances;
  return g;
}

}  // namespace

class SedsGmmLearner : public sdk::Learner {
 public:
  static std::vector<sdk::ParamSpec> parameters() {
    using sdk::ParamSpec;
    return {
        ParamSpec::choice("method", {"seds", "gmr"}, "seds")
            .describe("seds: globally stable; gmr: plain regression of the EM mixture"),
        ParamSpec::choice("objective", {"mse", "likelihood"}, "mse")
            .describe("what SEDS optimises: velocity error or likelihood"),
        ParamSpec::integer("k", 6).range(1, 64).describe("number of Gaussians"),
        ParamSpec::integer("k_max", 0)
            .range(0, 64)
            .describe("when > 0, choose K in 1..k_max by BIC instead of using k"),
        ParamSpec::choice("init", {"kmeans++", "time"}, "kmeans++")
            .describe("EM start: k-means++ or the seed's time-binned start"),
        ParamSpec::real("em_tolerance", 1e-4).range(1e-12, 1).describe("EM stops below this gain"),
        ParamSpec::integer("em_iterations", 200).range(1, 100000).describe("EM iteration cap"),
        ParamSpec::real("regularisation", 1e-6)
            .range(0, 1)
            .describe("added to each covariance's diagonal (in the data's units squared)"),
        ParamSpec::integer("seds_iterations", 300).range(1, 100000).describe("SEDS L-BFGS cap"),
        ParamSpec::integer("seed", -1)
            .range(-1, 1e15)
            .describe("random seed for k-means++; -1: the graph's seed"),
        ParamSpec::boolean("allow_uncertified", false)
            .describe("let policy() accept models without a stability certificate (gmr)"),
    };
  }

  void configure(const sdk::ComponentContext& ctx, const sdk::Params& p) override {
    Learner::configure(ctx, p);
    method_ = p.get_string("method");
    objective_ = p.get_string("objective") == "mse" ? learn::SedsObjective::Mse
                                                    : learn::SedsObjective::Likelihood;
    em_.k = static_cast<int>(p.get_int("k"));
    k_max_ = static_cast<int>(p.get_int("k_max"));
    em_.init =
        p.get_string("init") == "time" ? learn::GmmInit::TimeBins : learn::GmmInit::KMeansPlusPlus;
    em_.tol = p.get_double("em_tolerance");
    em_.max_iter = static_cast<int>(p.get_int("em_iterations"));
    em_.reg = p.get_double("regularisation");
    const auto seed = p.get_int("seed");
    em_.seed = seed >= 0 ? static_cast<std::uint64_t>(seed) : ctx.seed;
    seds_.objective = objective_;
    seds_.max_iter = static_cast<int>(p.get_int("seds_iterations"));
    allow_uncertified_ = p.get_bool("allow_uncertified");
  }

  std::vector<std::string> methods() const override { return {"seds", "gmr"}; }

  sdk::SkillModel learn(const sdk::DemonstrationSet& set,
                        const sdk::ProgressCallback& progress) override {
    const auto t0 = std::chrono::steady_clock::now();
    const std::size_t D = set.state_names.size();
    if (set.demos.empty()) throw std::invalid_argument("no demonstrations to learn from");
    if (D == 0) throw std::invalid_argument("demonstrations have no state columns");
    Eigen::Index total = 0;
    for (const auto& d : set.demos) {
      const std::string which = "demonstration " + std::to_string(d.id);
      if (static_cast<std::size_t>(d.position.rows()) != D) {
        throw std::invalid_argument(which + " has " + std::to_string(d.position.rows()) +
                                    " state rows; the set names " + std::to_string(D));
      }
      if (d.position.cols() < 2 || d.time_s.size() != d.position.cols()) {
        throw std::invalid_argument(which + " needs at least 2 samples with one time each");
      }
      if (!d.position.allFinite() || !d.time_s.allFinite() ||
          (d.velocity.size() && !d.velocity.allFinite())) {
        throw std::invalid_argument(which + " contains NaN or infinite values");
      }
      if (d.velocity.size() &&
          (d.velocity.rows() != d.position.rows() || d.velocity.cols() != d.position.cols())) {
        throw std::invalid_argument(which + ": velocities do not match the positions' shape");
      }
      for (Eigen::Index i = 1; i < d.time_s.size(); ++i) {
        if (!(d.time_s[i] > d.time_s[i - 1])) {
          throw std::invalid_argument(which + ": time is not increasing at sample " +
                                      std::to_string(i));
        }
      }
      total += d.position.cols();
    }
    const auto d_ = static_cast<Eigen::Index>(D);
    Eigen::MatrixXd data(2 * d_, total);
    Eigen::VectorXd phase(total);
    Eigen::VectorXd target = Eigen::VectorXd::Zero(d_);
    Eigen::Index at = 0;
    for (const auto& d : set.demos) {
      const Eigen::Index n = d.position.cols();
      data.block(0, at, d_, n) = d.position;
      data.block(d_, at, d_, n) =
          d.velocity.size() ? d.velocity : learn::estimate_velocity(d.position, d.time_s);
      const double span = d.time_s[n - 1] - d.time_s[0];
      phase.segment(at, n) = ((d.time_s.array() - d.time_s[0]) / span).matrix();
      target += d.position.col(n - 1);
      at += n;
    }
    target /= static_cast<double>(set.demos.size());

    auto report = [&](const char* stage, int it, double fraction, double value) {
      if (progress && !progress({stage, it, fraction, value}))
        throw std::runtime_error("cancelled");
    };
    const learn::EmProgress em_progress = [&](int it, double ll) {
      report("em", it, 0.4 * std::min(1.0, it / static_cast<double>(em_.max_iter)), ll);
      return true;
    };
    learn::EmResult em = k_max_ > 0 ? learn::fit_gmm_bic(data, k_max_, em_, phase, em_progress)
                                    : learn::fit_gmm(data, em_, phase, em_progress);
    log().info("EM: K={} in {} iterations, mean log-likelihood {:.4f}", em.gmm.k(), em.iterations,
               em.mean_log_likelihood);

    sdk::SkillModel model;
    model.method = method_;
    model.state_names = set.state_names;
    model.frame = set.frame;
    model.target = target;
    learn::Gmm joint = em.gmm;
    if (method_ == "seds") {
      const learn::SedsProgress sp = [&](int it, double f) {
        report("seds", it, 0.4 + 0.6 * std::min(1.0, it / static_cast<double>(seds_.max_iter)), f);
        return true;
      };
      const learn::SedsModel seds =
          learn::fit_seds(data.topRows(d_), data.bottomRows(d_), target, em.gmm, seds_, sp);
      joint = seds.joint();
      model.stability_margins = seds.stability_margins();
      model.metadata["seds_objective"] =
          objective_ == learn::SedsObjective::Mse ? "mse" : "likelihood";
      model.metadata["seds_final_objective"] = num(seds.objective);
      model.metadata["seds_iterations"] = std::to_string(seds.iterations);
      log().info("SEDS: {} iterations, objective {:.6g}, largest margin {:.3g}", seds.iterations,
                 seds.objective,
                 *std::max_element(model.stability_margins.begin(), model.stability_margins.end()));
    }
    model.priors = joint.priors;
    for (std::size_t k = 0; k < joint.k(); ++k) {
      model.means.push_back(joint.means.col(static_cast<Eigen::Index>(k)));
      model.covariances.push_back(joint.covs[k]);
    }
    // Training figures: velocity RMSE of the learned field on the training points.
    const learn::Gmr gmr(joint, D);
    double se = 0;
    Eigen::VectorXd v(d_);
    for (Eigen::Index i = 0; i < total; ++i) {
      gmr.velocity(data.col(i).head(d_).data(), v.data());
      se += (v - data.col(i).tail(d_)).squaredNorm();
    }
    model.metadata["demonstrations"] = std::to_string(set.demos.size());
    model.metadata["points"] = std::to_string(total);
    model.metadata["components"] = std::to_string(joint.k());
    model.metadata["em_iterations"] = std::to_string(em.iterations);
    model.metadata["em_mean_log_likelihood"] = num(em.mean_log_likelihood);
    model.metadata["velocity_rmse"] = num(std::sqrt(se / static_cast<double>(total)));
    model.metadata["training_seconds"] =
        num(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (method_ == "gmr") {
      model.metadata["certificate"] = "none: plain GMR gives no stability guarantee";
    }
    report("done", 0, 1.0, 0);
    return model;
  }

  std::unique_ptr<sdk::Policy> policy(const sdk::SkillModel& model) const override {
    if (model.method != "seds" && model.method != "gmr") {
      throw std::invalid_argument("seds_gmm cannot reproduce a model of method '" + model.method +
                                  "' (it knows seds and gmr)");
    }
    if (model.dimension() == 0 || model.components() == 0 ||
        model.means.size() != model.components() ||
        model.covariances.size() != model.components()) {
      throw std::invalid_argument("skill model is incomplete (dimension or components missing)");
    }
    // The stored margins are a claim; the certificate is recomputed from the parameters.
    const sdk::StabilityCertificate cert = sdk::certify(model);
    if (!cert.certified && !allow_uncertified_) {
      throw std::invalid_argument("skill model (method '" + model.method +
                                  "') is not certified stable: " + cert.reason +
                                  "; refusing to reproduce it (set allow_uncertified to override)");
    }
    return std::make_unique<GmrPolicy>(learn::Gmr(to_gmm(model), model.dimension()));
  }

 private:
  std::string method_ = "seds";
  learn::SedsObjective objective_ = learn::SedsObjective::Mse;
  learn::EmOptions em_;
  int k_max_ = 0;
  learn::SedsOptions seds_;
  bool allow_uncertified_ = false;
};

}  // namespace rhr::plugins

RHR_REGISTER_COMPONENT(rhr::plugins::SedsGmmLearner, seds_gmm, RHR_PLUGIN_VERSION)
