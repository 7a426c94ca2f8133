// Whole-process figures of the `rhr` command, each run as a user's script runs it:
// `rhr --version` and `rhr validate config/examples/hello.yaml` beside /bin/true, and
// `rhr skill learn` on a handwriting-sized set (7 demonstrations × 1,000 points, 2-D,
// K = 6) beside scikit-learn's GaussianMixture.fit alone on the same data. The commands
// are run in interleaved rounds, so a burst of load on the machine hits every one alike.
//   rhr_bench_startup   (finds rhr beside itself and the sources through compile definitions)
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_report.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace {

using Command = std::vector<std::string>;

std::string show(const Command& c) {
  std::string s;
  for (const auto& a : c) s += (s.empty() ? "" : " ") + a;
  return s;
}

// Wall time of one run of c, its output discarded; a failed run ends the benchmark, as its
// time would mean nothing.
double run_seconds(const Command& c) {
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&files, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  std::vector<char*> argv;
  for (const auto& a : c) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const int err = ::posix_spawn(&pid, argv[0], &files, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  if (err != 0) throw std::runtime_error("cannot start " + show(c) + ": " + std::strerror(err));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("waitpid: " + std::string(std::strerror(errno)));
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error(show(c) + " failed (status " + std::to_string(status) + ")");
  }
  return s;
}

// The median wall time of each command over `rounds` rounds, one run of each per round.
std::map<std::string, double> medians(const std::map<std::string, Command>& commands, int rounds) {
  std::map<std::string, std::vector<double>> times;
  for (int r = 0; r < rounds; ++r) {
    for (const auto& [name, c] : commands) times[name].push_back(run_seconds(c));
  }
  std::map<std::string, double> out;
  for (auto& [name, t] : times) {
    std::sort(t.begin(), t.end());
    out[name] = t[t.size() / 2];
  }
  return out;
}

// bench_report's line with a ratio given outright, or "ratio":null when there is none.
void emit_ratio(const std::string& bench, const std::string& metric, double value,
                const std::string& unit, const std::string& peer, std::optional<double> ratio) {
  char r[32] = "null";
  if (ratio) std::snprintf(r, sizeof r, "%.4g", *ratio);
  std::printf(
      "{\"bench\":\"%s\",\"metric\":\"%s\",\"value\":%.6g,\"unit\":\"%s\",\"peer\":\"%s\","
      "\"ratio\":%s}\n",
      bench.c_str(), metric.c_str(), value, unit.c_str(), peer.c_str(), r);
  std::fflush(stdout);
}

std::string fixed(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// Seven demonstrations of a stroke that winds in to the origin, 1,000 samples over 5 s
// each, with a small deterministic wobble, and central-difference velocities (zero at the
// end): the size of one LASA handwriting set.
void write_demonstrations(const fs::path& csv) {
  const int demos = 7, n = 1000;
  const double duration = 5.0;
  std::ofstream out(csv);
  out << "demo,t,x,y,vx,vy\n";
  out.precision(10);
  for (int d = 0; d < demos; ++d) {
    const double radius = 30 * (1 + 0.04 * (d - 3)), start = M_PI * (0.85 + 0.03 * (d - 3));
    std::vector<double> t(n), x(n), y(n);
    for (int i = 0; i < n; ++i) {
      const double u = static_cast<double>(i) / (n - 1);
      const double r = radius * (1 - u) * (1 - 0.5 * u);
      const double angle = start + 1.2 * M_PI * u;
      const double wobble =
          (0.4 * std::sin(17 * u + d) + 0.25 * std::sin(41 * u + 2 * d)) * (1 - u);
      t[i] = duration * u;
      x[i] = r * std::cos(angle) + wobble;
      y[i] = 0.7 * r * std::sin(angle) + 0.5 * wobble;
    }
    for (int i = 0; i < n; ++i) {
      const int a = std::max(i - 1, 0), b = std::min(i + 1, n - 1);
      const double dt = t[b] - t[a];
      const bool last = i == n - 1;
      out << d << ',' << t[i] << ',' << x[i] << ',' << y[i] << ','
          << (last ? 0.0 : (x[b] - x[a]) / dt) << ',' << (last ? 0.0 : (y[b] - y[a]) / dt) << '\n';
    }
  }
  if (!out) throw std::runtime_error("cannot write " + csv.string());
}

// The number after "key": in a JSON line (or after key: in a YAML document).
std::optional<double> number_after(const std::string& text, const std::string& key) {
  const auto at = text.find(key);
  if (at == std::string::npos) return std::nullopt;
  const char* p = text.c_str() + at + key.size();
  while (*p == ' ' || *p == ':' || *p == '"') ++p;
  char* end = nullptr;
  const double v = std::strtod(p, &end);
  if (end == p || !std::isfinite(v)) return std::nullopt;
  return v;
}

struct PeerFit {
  std::optional<double> fit_s;  // median of GaussianMixture.fit alone
  std::optional<double> mean_log_likelihood;
  std::string problem;  // why fit_s is absent
};

// scikit-learn with rhr's EM settings (tolerance 1e-4, at most 200 iterations,
// regularisation 1e-6). The script prints its figures as JSON on its last line.
PeerFit sklearn_fit(const fs::path& script, const fs::path& csv) {
  PeerFit peer;
  if (!fs::exists(script)) {
    peer.problem = "absent: " + script.string();
    return peer;
  }
  const std::string command = "/usr/bin/python3 '" + script.string() + "' '" + csv.string() +
                              "' --cols x,y,vx,vy --k 6 --repeat 5 --tol 1e-4 --max-iter 200 "
                              "--reg 1e-6 2>/dev/null";
  FILE* p = ::popen(command.c_str(), "r");
  if (!p) {
    peer.problem = "cannot start /usr/bin/python3";
    return peer;
  }
  std::string last, line;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) {
    line += buf;
    if (!line.empty() && line.back() == '\n') {
      if (line.find_first_not_of(" \n") != std::string::npos) last = line;
      line.clear();
    }
  }
  if (line.find_first_not_of(" \n") != std::string::npos) last = line;
  const int status = ::pclose(p);
  const auto n = number_after(last, "\"n\""), k = number_after(last, "\"k\"");
  if (status != 0 || last.find("\"peer\"") == std::string::npos) {
    peer.problem = "failed (status " + std::to_string(status) + ")";
  } else if (n != 7000.0 || k != 6.0) {
    peer.problem = "its n and k are not the 7000 points and K = 6 it was given";
  } else {
    peer.fit_s = number_after(last, "\"fit_s_median\"");
    peer.mean_log_likelihood = number_after(last, "\"avg_loglik\"");
    if (!peer.fit_s) peer.problem = "no fit_s_median in its output";
  }
  return peer;
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

int main() {
  try {
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (ec) throw std::runtime_error("cannot find this benchmark's directory: " + ec.message());
    const std::string rhr = (self.parent_path() / "rhr").string();
    if (!fs::exists(rhr)) throw std::runtime_error("no rhr beside the benchmark at " + rhr);
    const std::string hello = std::string(RHR_SOURCE_DIR) + "/config/examples/hello.yaml";

    const fs::path work =
        fs::temp_directory_path() / ("rhr_bench_startup_" + std::to_string(::getpid()));
    fs::create_directories(work);
    const fs::path csv = work / "demos.csv";
    write_demonstrations(csv);
    auto learn = [&](const std::string& method) {
      return Command{
          rhr,       "skill", "learn",      "--demos", csv.string(),
          "--state", "x,y",   "--velocity", "vx,vy",   "--method",
          method,    "--k",   "6",          "--out",   (work / (method + ".yaml")).string()};
    };

    const auto quick = medians({{"true", {"/bin/true"}},
                                {"version", {rhr, "--version"}},
                                {"validate", {rhr, "validate", hello}}},
                               41);
    const auto learning = medians({{"gmr", learn("gmr")}}, 15);
    const auto seds = medians({{"seds", learn("seds")}}, 3);
    const PeerFit peer = sklearn_fit(fs::path(RHR_BENCH_PEERS_DIR) / "sklearn_gmm.py", csv);

    const std::string bin_true = "/bin/true (" + fixed(quick.at("true") * 1e3, 2) + " ms)";
    rhr::bench::emit("startup", "version_wall_time", quick.at("version") * 1e3, "ms", bin_true,
                     quick.at("true") * 1e3);
    rhr::bench::emit("startup", "validate_hello_wall_time", quick.at("validate") * 1e3, "ms",
                     bin_true, quick.at("true") * 1e3);

    const std::string bench = "learn_7000x2_k6";
    const double gmr_ms = learning.at("gmr") * 1e3;
    if (peer.fit_s) {
      rhr::bench::emit(bench, "gmr_process_wall_time", gmr_ms, "ms",
                       "scikit-learn GaussianMixture fit alone", *peer.fit_s * 1e3);
    } else {
      emit_ratio(bench, "gmr_process_wall_time", gmr_ms, "ms",
                 "scikit-learn GaussianMixture fit alone (" + peer.problem + ")", std::nullopt);
    }
    // The same work on both sides: the EM optimum each reached. Log-likelihoods are
    // negative, so the figure is the gap (ours - peer; >= -0.01 is "as good") and the ratio
    // compares the two magnitudes.
    const auto ours_ll = number_after(read_file(work / "gmr.yaml"), "em_mean_log_likelihood");
    if (!ours_ll) throw std::runtime_error("no em_mean_log_likelihood in the learnt model");
    if (peer.mean_log_likelihood) {
      emit_ratio(bench, "gmr_mean_log_likelihood_gap", *ours_ll - *peer.mean_log_likelihood,
                 "nats/point",
                 "scikit-learn GaussianMixture (" + fixed(*peer.mean_log_likelihood, 4) + ")",
                 *ours_ll / *peer.mean_log_likelihood);
    }
    rhr::bench::emit(bench, "seds_process_wall_time", seds.at("seds") * 1e3, "ms",
                     "rhr skill learn --method gmr process", gmr_ms);
    fs::remove_all(work, ec);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rhr_bench_startup: %s\n", e.what());
    return 1;
  }
}
