#pragma once
// The fast reader of skill documents: the YAML that to_document() writes (and hand-written
// text in the same style) parsed straight into a small tree, without yaml-cpp. It covers a
// strict subset of YAML whose meaning is unambiguous: block mappings and sequences indented
// by spaces, single-line flow lists and mappings, plain scalars of a conservative character
// set and double-quoted scalars with simple escapes. On anything else -- comments, tabs,
// anchors, tags, single quotes, multi-line scalars, null-like values, non-ASCII bytes,
// documents markers -- it gives up and yaml-cpp reads the text, so every document means
// exactly what it meant before. skill_io.cpp's reader then runs on this tree exactly as on
// yaml-cpp's. Internal to librhr_sdk.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

// Hidden: none of this is part of the library's interface.
#pragma GCC visibility push(hidden)

namespace rhr::sdk::detail {

struct FastMark {
  int line = -1, column = -1;
};

struct FastTree {
  enum class Kind : unsigned char { Scalar, Sequence, Map };
  struct Item {
    Kind kind = Kind::Scalar;
    std::uint32_t first = 0, count = 0;  // children[first, first + count); maps: key, value
    std::string_view scalar;
    FastMark mark;
  };
  std::vector<Item> items;
  std::vector<std::uint32_t> children;
  std::vector<std::unique_ptr<std::string>> unescaped;  // quoted scalars with escapes
};

// A node of a FastTree with the part of yaml-cpp's YAML::Node interface that the reader
// uses. The default node is undefined, like a missing YAML::Node.
class FastNode {
 public:
  static constexpr std::uint32_t kNone = 0xffffffffu;
  FastNode() = default;
  FastNode(const FastTree* tree, std::uint32_t index) : tree_(tree), index_(index) {}

  bool IsDefined() const { return index_ != kNone; }
  bool IsNull() const { return false; }  // the fast path leaves nulls to yaml-cpp
  bool IsScalar() const { return IsDefined() && item().kind == FastTree::Kind::Scalar; }
  bool IsSequence() const { return IsDefined() && item().kind == FastTree::Kind::Sequence; }
  bool IsMap() const { return IsDefined() && item().kind == FastTree::Kind::Map; }
  std::string_view Scalar() const { return IsScalar() ? item().scalar : std::string_view(); }
  std::size_t size() const { return IsSequence() ? item().count : IsMap() ? item().count / 2 : 0; }
  FastMark Mark() const { return IsDefined() ? item().mark : FastMark{}; }
  FastNode operator[](std::size_t i) const {
    if (!IsSequence() || i >= item().count) return FastNode();
    return child(i);
  }

  class Iterator;
  Iterator begin() const;
  Iterator end() const;
  // Child i of a sequence, or entry i / 2's key (even) or value (odd) of a mapping.
  FastNode child(std::size_t i) const { return FastNode(tree_, tree_->children[item().first + i]); }

 private:
  const FastTree::Item& item() const { return tree_->items[index_]; }
  const FastTree* tree_ = nullptr;
  std::uint32_t index_ = kNone;
};

// A mapping's entries, as yaml-cpp's iterator gives them (.first, .second).
struct FastPair {
  FastNode first, second;
};
class FastNode::Iterator {
 public:
  Iterator(const FastNode* map, std::size_t at) : map_(map), at_(at) {}
  FastPair operator*() const { return {map_->child(2 * at_), map_->child(2 * at_ + 1)}; }
  Iterator& operator++() {
    ++at_;
    return *this;
  }
  bool operator!=(const Iterator& o) const { return at_ != o.at_; }

 private:
  const FastNode* map_;
  std::size_t at_;
};
inline FastNode::Iterator FastNode::begin() const { return Iterator(this, 0); }
inline FastNode::Iterator FastNode::end() const { return Iterator(this, IsMap() ? size() : 0); }

/// Reads `text` into `tree` and returns the root mapping's index, or nullopt when the text
/// is outside the subset this reader covers (then yaml-cpp has to read it). The tree's
/// scalars point into `text`, which has to outlive it.
std::optional<std::uint32_t> read_fast_tree(std::string_view text, FastTree& tree);

}  // namespace rhr::sdk::detail

#pragma GCC visibility pop
