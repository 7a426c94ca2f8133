#include "segmentation.hpp"

#include <algorithm>
#include <stdexcept>

namespace rhr::plugins::colour_blobs {
namespace {

std::int32_t find(std::vector<Run>& runs, std::int32_t i) {
  std::int32_t root = i;
  while (runs[static_cast<std::size_t>(root)].parent != root) {
    root = runs[static_cast<std::size_t>(root)].parent;
  }
  while (runs[static_cast<std::size_t>(i)].parent != root) {  // path compression
    const std::int32_t up = runs[static_cast<std::size_t>(i)].parent;
    runs[static_cast<std::size_t>(i)].parent = root;
    i = up;
  }
  return root;
}

// The earlier run stays the root, so a blob's root is its first run.
void unite(std::vector<Run>& runs, std::int32_t a, std::int32_t b) {
  a = find(runs, a);
  b = find(runs, b);
  if (a == b) return;
  if (a < b) {
    runs[static_cast<std::size_t>(b)].parent = a;
  } else {
    runs[static_cast<std::size_t>(a)].parent = b;
  }
}

// Appends the runs of one row; the loop the frame rate depends on.
template <int Shift>
void runs_of_row(const std::uint8_t* p, int width, std::int32_t y, const std::uint8_t* lut,
                 std::vector<Run>& runs) {
  constexpr int bits = 8 - Shift;
  const auto cls = [lut](const std::uint8_t* q) {
    return lut[(static_cast<std::size_t>(q[0] >> Shift) << (2 * bits)) |
               (static_cast<std::size_t>(q[1] >> Shift) << bits) |
               static_cast<std::size_t>(q[2] >> Shift)];
  };
  std::uint8_t current = cls(p);
  int start = 0;
  for (int x = 1; x < width; ++x) {
    const std::uint8_t c = cls(p + 3 * x);
    if (c == current) continue;
    if (current) {
      runs.push_back(Run{y, start, x - 1, current, static_cast<std::int32_t>(runs.size()), -1});
    }
    current = c;
    start = x;
  }
  if (current) {
    runs.push_back(Run{y, start, width - 1, current, static_cast<std::int32_t>(runs.size()), -1});
  }
}

using RowFn = void (*)(const std::uint8_t*, int, std::int32_t, const std::uint8_t*,
                       std::vector<Run>&);

RowFn row_function(int shift) {
  switch (shift) {
    case 0:
      return &runs_of_row<0>;
    case 1:
      return &runs_of_row<1>;
    case 2:
      return &runs_of_row<2>;
    default:
      return &runs_of_row<3>;
  }
}

}  // namespace

void segment(const cv::Mat& bgr, const ColourTable& table, std::int64_t min_area,
             Segmentation& out) {
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    throw std::invalid_argument("segment: expected a non-empty CV_8UC3 BGR image");
  }
  out.width = bgr.cols;
  out.height = bgr.rows;
  out.runs.clear();
  out.blobs.clear();
  const RowFn row = row_function(table.shift());
  std::size_t previous_begin = 0, previous_end = 0;
  for (int y = 0; y < bgr.rows; ++y) {
    const std::size_t begin = out.runs.size();
    row(bgr.ptr<std::uint8_t>(y), bgr.cols, y, table.data(), out.runs);
    const std::size_t end = out.runs.size();
    // Join with the previous row's runs of the same class that touch, diagonals included.
    std::size_t j = previous_begin;
    for (std::size_t i = begin; i < end; ++i) {
      const Run& r = out.runs[i];
      while (j < previous_end && out.runs[j].x1 + 1 < r.x0) ++j;
      for (std::size_t k = j; k < previous_end && out.runs[k].x0 <= r.x1 + 1; ++k) {
        if (out.runs[k].cls == r.cls) {
          unite(out.runs, static_cast<std::int32_t>(i), static_cast<std::int32_t>(k));
        }
      }
    }
    previous_begin = begin;
    previous_end = end;
  }

  // Sum each set of runs into its root's blob.
  const std::size_t n = out.runs.size();
  std::vector<std::int32_t> blob_of(n, -1);
  std::vector<std::int32_t> last_run;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t root = find(out.runs, static_cast<std::int32_t>(i));
    std::int32_t& b = blob_of[static_cast<std::size_t>(root)];
    Run& r = out.runs[i];
    const std::int64_t len = r.x1 - r.x0 + 1;
    if (b < 0) {
      b = static_cast<std::int32_t>(out.blobs.size());
      Blob blob;
      blob.cls = r.cls;
      blob.x0 = r.x0;
      blob.x1 = r.x1;
      blob.y0 = blob.y1 = r.y;
      blob.first_run = static_cast<std::int32_t>(i);
      out.blobs.push_back(blob);
      last_run.push_back(static_cast<std::int32_t>(i));
    } else {
      out.runs[static_cast<std::size_t>(last_run[static_cast<std::size_t>(b)])].next =
          static_cast<std::int32_t>(i);
      last_run[static_cast<std::size_t>(b)] = static_cast<std::int32_t>(i);
    }
    Blob& blob = out.blobs[static_cast<std::size_t>(b)];
    blob.area += len;
    blob.sum_x += static_cast<double>(len) * 0.5 * (r.x0 + r.x1);
    blob.sum_y += static_cast<double>(len) * r.y;
    blob.x0 = std::min(blob.x0, r.x0);
    blob.x1 = std::max(blob.x1, r.x1);
    blob.y1 = std::max(blob.y1, r.y);
  }
  out.blobs.erase(std::remove_if(out.blobs.begin(), out.blobs.end(),
                                 [&](const Blob& b) { return b.area < min_area; }),
                  out.blobs.end());
  // Largest first; ties by position, so the order never depends on anything else.
  std::sort(out.blobs.begin(), out.blobs.end(), [](const Blob& a, const Blob& b) {
    if (a.area != b.area) return a.area > b.area;
    return a.first_run < b.first_run;
  });
}

cv::Mat classify_image(const cv::Mat& bgr, const ColourTable& table) {
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    throw std::invalid_argument("classify_image: expected a non-empty CV_8UC3 BGR image");
  }
  cv::Mat out(bgr.rows, bgr.cols, CV_8UC1);
  for (int y = 0; y < bgr.rows; ++y) {
    const std::uint8_t* p = bgr.ptr<std::uint8_t>(y);
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x) o[x] = table.classify(p[3 * x], p[3 * x + 1], p[3 * x + 2]);
  }
  return out;
}

}  // namespace rhr::plugins::colour_blobs
