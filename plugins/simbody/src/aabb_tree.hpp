#pragma once
// The broad phase of the contact search: a tree of axis-aligned boxes around spheres,
// so that a contact point is tested only against the solids that may reach it, at a cost
// that grows with log(solids) instead of with their number.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace rhr::plugins::simbody {

/// A bounding-volume tree over spheres (centre, radius). build() takes O(n log n) and is
/// cheap enough to repeat every step for the moving solids; query() lists every sphere
/// whose box overlaps a ball's box: a superset of the spheres the ball meets, so that the
/// exact test that follows decides exactly as a test of every sphere would.
class AabbTree {
 public:
  /// Builds the tree over spheres i = 0..n-1. Each box is widened by `margin` on every side
  /// (to absorb rounding: a sphere the exact test accepts is always listed).
  void build(const std::vector<Eigen::Vector3d>& centres, const std::vector<double>& radii,
             double margin);
  /// Builds the tree over boxes i = 0..n-1 given as they are (a solid's own tight bounds);
  /// `centres` (one per box, inside it) steer the splits. Each box is widened by `margin`.
  void build_boxes(const std::vector<Eigen::AlignedBox3d>& boxes,
                   const std::vector<Eigen::Vector3d>& centres, double margin);
  /// Appends to `out` the index of every sphere whose box overlaps the box around the ball
  /// (p, r), in no particular order.
  void query(const Eigen::Vector3d& p, double r, std::vector<int>& out) const;
  std::size_t size() const { return boxes_.size(); }

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    int begin = 0, end = 0;     // the node's spheres: order_[begin, end)
    int left = -1, right = -1;  // children; -1 for a leaf
  };
  int build_node(int begin, int end);

  std::vector<Eigen::AlignedBox3d> boxes_;  // per sphere
  std::vector<Eigen::Vector3d> centres_;
  std::vector<int> order_;   // sphere indices, grouped by leaf
  std::vector<Node> nodes_;  // nodes_[0] is the root
  mutable std::vector<int> stack_;
};

}  // namespace rhr::plugins::simbody
