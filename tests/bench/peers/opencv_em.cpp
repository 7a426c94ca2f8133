// Benchmark peer: OpenCV's cv::ml::EM (full covariances, at most 100 iterations, eps 1e-6)
// fitted to the x, y, vx and vy columns of a demonstration CSV (demo,t,x,y,vx,vy).
//   rhr_peer_opencv_em DATA.csv [K [FITS]]   (K defaults to 6, FITS to 5)
// Prints one JSON line: {"peer":"opencv-em","n","k","fit_s_median","avg_loglik"}, the
// median wall time of FITS trainEM calls and the mean log-likelihood per point of the last.
#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

const std::vector<std::string> kColumns = {"x", "y", "vx", "vy"};

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  for (std::string field; std::getline(in, field, ',');) fields.push_back(field);
  return fields;
}

// One row per data line, holding the kColumns fields; exits with a message on bad input.
cv::Mat read_points(const char* path) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) {
    std::fprintf(stderr, "opencv_em: cannot read %s\n", path);
    std::exit(1);
  }
  const std::vector<std::string> header = split_commas(line);
  std::vector<std::size_t> wanted;
  for (const std::string& name : kColumns) {
    const auto at = std::find(header.begin(), header.end(), name);
    if (at == header.end()) {
      std::fprintf(stderr, "opencv_em: %s has no column %s\n", path, name.c_str());
      std::exit(1);
    }
    wanted.push_back(static_cast<std::size_t>(at - header.begin()));
  }
  cv::Mat points(0, static_cast<int>(kColumns.size()), CV_64F);
  cv::Mat row(1, points.cols, CV_64F);
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    const std::vector<std::string> fields = split_commas(line);
    for (std::size_t c = 0; c < wanted.size(); ++c) {
      char* end = nullptr;
      const char* text = wanted[c] < fields.size() ? fields[wanted[c]].c_str() : "";
      const double value = std::strtod(text, &end);
      if (end == text) {
        std::fprintf(stderr, "opencv_em: %s:%d: no number in column %s\n", path, line_number,
                     kColumns[c].c_str());
        std::exit(1);
      }
      row.at<double>(0, static_cast<int>(c)) = value;
    }
    points.push_back(row);
  }
  return points;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 4) {
    std::fprintf(stderr, "usage: %s DATA.csv [K [FITS]]\n", argv[0]);
    return 2;
  }
  const int k = argc >= 3 ? std::atoi(argv[2]) : 6;
  if (k < 1) {
    std::fprintf(stderr, "opencv_em: K must be a positive number, got %s\n", argv[2]);
    return 2;
  }
  // One fit here takes seconds (about 1500 times ours), so CI asks for fewer.
  const int fits = argc == 4 ? std::atoi(argv[3]) : 5;
  if (fits < 1) {
    std::fprintf(stderr, "opencv_em: FITS must be a positive number, got %s\n", argv[3]);
    return 2;
  }
  const cv::Mat points = read_points(argv[1]);
  if (points.rows < k) {
    std::fprintf(stderr, "opencv_em: %d points are too few for K = %d\n", points.rows, k);
    return 1;
  }
  std::vector<double> seconds;
  double mean_log_likelihood = 0;
  for (int fit = 0; fit < fits; ++fit) {
    cv::Ptr<cv::ml::EM> em = cv::ml::EM::create();
    em->setClustersNumber(k);
    em->setCovarianceMatrixType(cv::ml::EM::COV_MAT_GENERIC);
    em->setTermCriteria(
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-6));
    cv::Mat log_likelihoods;
    const auto start = std::chrono::steady_clock::now();
    em->trainEM(points, log_likelihoods, cv::noArray(), cv::noArray());
    seconds.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    mean_log_likelihood = cv::mean(log_likelihoods)[0];
  }
  std::sort(seconds.begin(), seconds.end());
  std::printf(
      "{\"peer\":\"opencv-em\",\"n\":%d,\"k\":%d,\"fit_s_median\":%.6g,\"avg_loglik\":%.6g}\n",
      points.rows, k, seconds[seconds.size() / 2], mean_log_likelihood);
  return 0;
}
