// Learning benchmarks: EM against scikit-learn and OpenCV on one handwriting-sized set
// (7,000 points × 4 dimensions, K = 6), SEDS training time, GMR query time, and the time
// to read and write one skill document (K = 6, 7-D) beside bare yaml-cpp.
//   rhr_bench_learning [--sklearn PEER.py] [--opencv-em PEER_BINARY]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include <yaml-cpp/yaml.h>

#include "bench_report.hpp"
#include "gmm.hpp"
#include "gmr.hpp"
#include "rhr/sdk/skill_io.hpp"
#include "seds.hpp"

namespace fs = std::filesystem;

namespace {

// Seven demonstrations of an S-shaped stroke ending at the origin, 1,000 samples each,
// with small noise: the shape and size of one LASA handwriting set.
void make_set(Eigen::MatrixXd& X, Eigen::MatrixXd& Xd, const fs::path& csv) {
  const int demos = 7, n = 1000;
  X.resize(2, demos * n);
  Xd.resize(2, demos * n);
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0, 0.3);
  std::ofstream out(csv);
  out << "demo,t,x,y,vx,vy\n";
  out.precision(10);
  for (int d = 0; d < demos; ++d) {
    const double scale = 1 + 0.05 * (d - 3), tilt = 0.05 * (d - 3);
    for (int i = 0; i < n; ++i) {
      const double u = static_cast<double>(i) / (n - 1);  // progress 0..1
      const double t = 4.0 * u;
      // An S: x sweeps from -30 to 0 while y winds through two bends.
      const double x = scale * (-30 * (1 - u) * (1 - u) * (1 + 0.3 * std::sin(6 * u)));
      const double y = scale * (20 * std::sin(2 * M_PI * u) * (1 - u) + tilt * x);
      const int c = d * n + i;
      X.col(c) << x + noise(rng) * (1 - u), y + noise(rng) * (1 - u);
      if (i > 0) Xd.col(c - 1) = (X.col(c) - X.col(c - 1)) / (4.0 / (n - 1));
      if (i == n - 1) Xd.col(c).setZero();
      (void)t;
    }
    for (int i = 0; i < n; ++i) {
      const int c = d * n + i;
      out << d << ',' << 4.0 * i / (n - 1) << ',' << X(0, c) << ',' << X(1, c) << ',' << Xd(0, c)
          << ',' << Xd(1, c) << '\n';
    }
  }
}

// Runs a peer command and returns the value of `key` in its last JSON line (or NaN).
double peer_figure(const std::string& command, const std::string& key, double* loglik) {
  FILE* p = ::popen(command.c_str(), "r");
  if (!p) return std::nan("");
  char buf[4096];
  std::string last;
  while (std::fgets(buf, sizeof buf, p)) last = buf;
  ::pclose(p);
  auto field = [&](const std::string& k) {
    const auto at = last.find("\"" + k + "\":");
    return at == std::string::npos ? std::nan("") : std::stod(last.substr(at + k.size() + 3));
  };
  if (loglik) *loglik = field("avg_loglik");
  return field(key);
}

// A typical learned skill: K = 6 Gaussians over a 7-D state (14-D joint), with the
// metadata the SEDS learner writes.
rhr::sdk::SkillModel typical_skill() {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  rhr::sdk::SkillModel m;
  m.method = "seds";
  const int d = 7, k = 6;
  for (int i = 0; i < d; ++i) m.state_names.push_back("q" + std::to_string(i));
  m.frame = "target";
  m.target = Eigen::VectorXd::Zero(d);
  m.priors = Eigen::VectorXd::Constant(k, 1.0 / k);
  for (int c = 0; c < k; ++c) {
    Eigen::VectorXd mean(2 * d);
    for (int i = 0; i < 2 * d; ++i) mean[i] = u(rng);
    m.means.push_back(mean);
    Eigen::MatrixXd a(2 * d, 2 * d);
    for (int i = 0; i < 2 * d; ++i) {
      for (int j = 0; j < 2 * d; ++j) a(i, j) = u(rng);
    }
    m.covariances.push_back(a * a.transpose() + Eigen::MatrixXd::Identity(2 * d, 2 * d));
    m.stability_margins.push_back(-0.1 * (c + 1));
  }
  m.metadata = {{"learner", "seds_gmm:learner 1.0.0"},
                {"demonstrations", "7"},
                {"em_mean_log_likelihood", "-14.922772"},
                {"seds_iterations", "212"}};
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // each figure as soon as it is measured
  std::string sklearn, opencv;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--sklearn") sklearn = argv[i + 1];
    if (a == "--opencv-em") opencv = argv[i + 1];
  }
  const fs::path csv = fs::temp_directory_path() / "rhr_bench_handwriting.csv";
  Eigen::MatrixXd X, Xd;
  make_set(X, Xd, csv);
  Eigen::MatrixXd data(4, X.cols());
  data << X, Xd;

  rhr::learn::EmOptions em;  // the peers' settings: kmeans start, tol 1e-3, reg 1e-6
  em.k = 6;
  em.tol = 1e-3;
  em.reg = 1e-6;
  em.max_iter = 100;
  rhr::learn::EmResult result;
  int run = 0;
  const double em_s = rhr::bench::median_seconds(
      [&] {
        em.seed = static_cast<std::uint64_t>(run++);
        result = rhr::learn::fit_gmm(data, em);
      },
      9);
  const double ours_ll = result.mean_log_likelihood;

  if (!sklearn.empty()) {
    double ll = std::nan("");
    const double s = peer_figure("/usr/bin/python3 '" + sklearn + "' '" + csv.string() +
                                     "' --cols x,y,vx,vy --k 6 --repeat 5 --tol 1e-3 --reg 1e-6",
                                 "fit_s_median", &ll);
    rhr::bench::emit("em_7000x4_k6", "fit_time", em_s * 1e3, "ms", "scikit-learn GaussianMixture",
                     s * 1e3);
    // Log-likelihoods are negative, so the figure is the gap (ours - peer; >= -0.01 is
    // "equal or better") and the ratio compares the two magnitudes.
    std::printf(
        "{\"bench\":\"em_7000x4_k6\",\"metric\":\"mean_log_likelihood_gap\","
        "\"value\":%.6g,\"unit\":\"nats/point\",\"peer\":\"scikit-learn "
        "GaussianMixture (%.6g)\",\"ratio\":%s}\n",
        ours_ll - ll, ll, rhr::bench::json_ratio(ll != 0 ? ours_ll / ll : std::nan(""), 6).c_str());
  }
  if (!opencv.empty()) {
    double ll = std::nan("");
    // RHR_BENCH_PEER_FITS: how many fits the peer's median is of (5 unless told).
    const char* fits = std::getenv("RHR_BENCH_PEER_FITS");
    const std::string n = fits && std::atoi(fits) > 0 ? std::to_string(std::atoi(fits)) : "5";
    const double s =
        peer_figure("'" + opencv + "' '" + csv.string() + "' 6 " + n, "fit_s_median", &ll);
    rhr::bench::emit("em_7000x4_k6", "fit_time", em_s * 1e3, "ms", "OpenCV cv::ml::EM generic",
                     s * 1e3);
  }
  if (sklearn.empty() && opencv.empty()) {
    rhr::bench::emit("em_7000x4_k6", "fit_time", em_s * 1e3, "ms", "none (peers not given)", 0);
  }

  // SEDS on the same set, from the EM solution; peer: the EM fit it starts from.
  rhr::learn::SedsOptions so;
  so.objective = rhr::learn::SedsObjective::Mse;
  rhr::learn::SedsModel seds;
  const double seds_s = rhr::bench::median_seconds(
      [&] { seds = rhr::learn::fit_seds(X, Xd, Eigen::Vector2d::Zero(), result.gmm, so); }, 3);
  rhr::bench::emit("seds_7000x2_k6", "train_time", seds_s * 1e3, "ms", "EM fit of the same set",
                   em_s * 1e3);

  // GMR queries, K = 6: 3-D in/out and the 7-D coupled case; peer: one 3×3 matrix-vector
  // product per component (the arithmetic floor of the sum of linear systems).
  for (int dim : {3, 7}) {
    std::mt19937_64 rng(7);
    rhr::learn::Gmm g;
    g.priors = Eigen::VectorXd::Constant(6, 1.0 / 6);
    g.means = Eigen::MatrixXd::Random(2 * dim, 6);
    for (int k = 0; k < 6; ++k) {
      Eigen::MatrixXd M = Eigen::MatrixXd::Random(2 * dim, 2 * dim);
      g.covs.push_back(M * M.transpose() + Eigen::MatrixXd::Identity(2 * dim, 2 * dim));
    }
    const rhr::learn::Gmr gmr(g, static_cast<std::size_t>(dim));
    Eigen::VectorXd x = Eigen::VectorXd::Random(dim), v(dim);
    const int queries = 2000000 / dim;
    double sink = 0;
    const double q_s = rhr::bench::median_seconds(
        [&] {
          for (int i = 0; i < queries; ++i) {
            x[0] = 1e-6 * i;
            gmr.velocity(x.data(), v.data());
            sink += v[0];
          }
        },
        5);
    std::vector<Eigen::MatrixXd> A;
    for (int k = 0; k < 6; ++k) A.push_back(Eigen::MatrixXd::Random(dim, dim));
    const double mv_s = rhr::bench::median_seconds(
        [&] {
          for (int i = 0; i < queries; ++i) {
            x[0] = 1e-6 * i;
            v.setZero();
            for (const auto& a : A) v.noalias() += a * x;
            sink += v[0];
          }
        },
        5);
    if (!std::isfinite(sink)) return 1;
    rhr::bench::emit("gmr_k6_" + std::to_string(dim) + "d", "query_time", q_s / queries * 1e9, "ns",
                     "6 matrix-vector products", mv_s / queries * 1e9);
  }

  // Skill document read (parse + validate) and write, beside yaml-cpp's bare YAML::Load
  // of the same text and YAML::Dump of the loaded node.
  {
    const rhr::sdk::SkillModel model = typical_skill();
    const std::string doc = rhr::sdk::to_document(model);
    // 20 documents a sample: a yaml-cpp load or dump of this size takes about 10 ms.
    const int reps = 20;
    std::size_t sink = 0;
    const auto per_doc = [&](const std::function<void()>& fn) {
      return rhr::bench::median_seconds(
                 [&] {
                   for (int i = 0; i < reps; ++i) fn();
                 },
                 7) /
             reps;
    };
    const double parse_s = per_doc([&] { sink += rhr::sdk::from_document(doc).components(); });
    const double load_s = per_doc([&] { sink += YAML::Load(doc).size(); });
    const double format_s = per_doc([&] { sink += rhr::sdk::to_document(model).size(); });
    const YAML::Node node = YAML::Load(doc);
    const double dump_s = per_doc([&] { sink += YAML::Dump(node).size(); });
    if (sink == 0) return 1;
    const std::string bench = "skill_doc_k6_7d_" + std::to_string(doc.size() / 1000) + "kb";
    rhr::bench::emit(bench, "parse_time", parse_s * 1e6, "us", "yaml-cpp YAML::Load", load_s * 1e6);
    rhr::bench::emit(bench, "format_time", format_s * 1e6, "us", "yaml-cpp YAML::Dump",
                     dump_s * 1e6);
  }
  fs::remove(csv);
  return 0;
}
