#include "aabb_tree.hpp"

#include <algorithm>

namespace rhr::plugins::simbody {

namespace {

constexpr int kLeafSize = 4;

}  // namespace

void AabbTree::build(const std::vector<Eigen::Vector3d>& centres, const std::vector<double>& radii,
                     double margin) {
  const std::size_t n = centres.size();
  boxes_.resize(n);
  centres_ = centres;
  order_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d half = Eigen::Vector3d::Constant(radii[i] + margin);
    boxes_[i] = Eigen::AlignedBox3d(centres[i] - half, centres[i] + half);
    order_[i] = static_cast<int>(i);
  }
  nodes_.clear();
  if (n == 0) return;
  nodes_.reserve(2 * n);
  build_node(0, static_cast<int>(n));
}

void AabbTree::build_boxes(const std::vector<Eigen::AlignedBox3d>& boxes,
                           const std::vector<Eigen::Vector3d>& centres, double margin) {
  const std::size_t n = boxes.size();
  centres_ = centres;
  order_.resize(n);
  boxes_.resize(n);
  const Eigen::Vector3d widen = Eigen::Vector3d::Constant(margin);
  for (std::size_t i = 0; i < n; ++i) {
    boxes_[i] = Eigen::AlignedBox3d(boxes[i].min() - widen, boxes[i].max() + widen);
    order_[i] = static_cast<int>(i);
  }
  nodes_.clear();
  if (n == 0) return;
  nodes_.reserve(2 * n);
  build_node(0, static_cast<int>(n));
}

int AabbTree::build_node(int begin, int end) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3d box, spread;  // the spheres' boxes, and their centres
  for (int i = begin; i < end; ++i) {
    box.extend(boxes_[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])]);
    spread.extend(centres_[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])]);
  }
  nodes_[static_cast<std::size_t>(index)].box = box;
  nodes_[static_cast<std::size_t>(index)].begin = begin;
  nodes_[static_cast<std::size_t>(index)].end = end;
  if (end - begin <= kLeafSize) return index;
  // Split at the median centre along the widest spread; ties broken by index, so the tree
  // (and the order of what query() finds) never depends on anything but the input.
  Eigen::Index axis = 0;
  spread.sizes().maxCoeff(&axis);
  const int mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](int a, int b) {
                     const double ca = centres_[static_cast<std::size_t>(a)][axis];
                     const double cb = centres_[static_cast<std::size_t>(b)][axis];
                     return ca < cb || (ca == cb && a < b);
                   });
  const int left = build_node(begin, mid);
  const int right = build_node(mid, end);
  nodes_[static_cast<std::size_t>(index)].left = left;
  nodes_[static_cast<std::size_t>(index)].right = right;
  return index;
}

void AabbTree::query(const Eigen::Vector3d& p, double r, std::vector<int>& out) const {
  if (nodes_.empty()) return;
  const Eigen::AlignedBox3d ball(p - Eigen::Vector3d::Constant(r),
                                 p + Eigen::Vector3d::Constant(r));
  stack_.clear();
  stack_.push_back(0);
  while (!stack_.empty()) {
    const Node& node = nodes_[static_cast<std::size_t>(stack_.back())];
    stack_.pop_back();
    if (!node.box.intersects(ball)) continue;
    if (node.left < 0) {
      for (int i = node.begin; i < node.end; ++i) {
        const int s = order_[static_cast<std::size_t>(i)];
        if (boxes_[static_cast<std::size_t>(s)].intersects(ball)) out.push_back(s);
      }
      continue;
    }
    stack_.push_back(node.left);
    stack_.push_back(node.right);
  }
}

}  // namespace rhr::plugins::simbody
