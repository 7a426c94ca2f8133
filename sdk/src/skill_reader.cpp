// The fast reader of skill documents (see skill_reader.hpp): one pass over the text, with
// no allocation beyond the tree and the unescaped copies of quoted scalars with escapes.
#include "skill_reader.hpp"

#include <cstddef>
#include <utility>

#include "rhr/sdk/input_limits.hpp"

namespace rhr::sdk::detail {
namespace {

class FastParser {
 public:
  struct Unsupported {};  // thrown to hand the text to yaml-cpp

  // Skill documents nest a few levels; deeper text is handed on, and refused there by
  // check_yaml_nesting with its place, instead of overflowing this reader's stack.
  static constexpr int kMaxDepth = static_cast<int>(kMaxInputDepth);
  class Nesting {
   public:
    explicit Nesting(int& depth) : depth_(depth) {
      if (++depth_ > kMaxDepth) {
        --depth_;
        throw Unsupported{};
      }
    }
    ~Nesting() { --depth_; }
    Nesting(const Nesting&) = delete;
    Nesting& operator=(const Nesting&) = delete;

   private:
    int& depth_;
  };

  explicit FastParser(std::string_view text) : s_(text) {}

  // The root mapping's index in tree; throws Unsupported.
  std::uint32_t parse(FastTree& tree) {
    tree_ = &tree;
    tree.items.reserve(256);
    skip_blank_lines();
    if (at_end() || indent() != 0) throw Unsupported{};
    const std::uint32_t root = block_map(0);
    skip_blank_lines();
    if (!at_end()) throw Unsupported{};
    return root;
  }

 private:
  static bool plain_char(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '.' || c == '+' || c == '-' || c == '/';
  }
  static bool key_char(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  }

  bool at_end() const { return pos_ >= s_.size(); }
  char peek(std::size_t ahead = 0) const {
    return pos_ + ahead < s_.size() ? s_[pos_ + ahead] : '\n';
  }
  FastMark mark() const { return {line_, static_cast<int>(pos_ - line_start_)}; }
  void skip_spaces() {
    while (pos_ < s_.size() && s_[pos_] == ' ') ++pos_;
  }
  // At a line start: the number of leading spaces (the position is not moved).
  std::size_t indent() const {
    std::size_t i = pos_;
    while (i < s_.size() && s_[i] == ' ') ++i;
    return i - pos_;
  }
  void next_line() {  // after the '\n' that ends the current line
    if (pos_ < s_.size()) {
      if (s_[pos_] != '\n') throw Unsupported{};
      ++pos_;
    }
    ++line_;
    line_start_ = pos_;
  }
  void end_of_line() {
    skip_spaces();
    next_line();
  }
  void skip_blank_lines() {
    while (!at_end()) {
      const std::size_t n = indent();
      if (pos_ + n < s_.size() && s_[pos_ + n] != '\n') return;
      pos_ += n;
      next_line();
    }
  }

  std::uint32_t add(FastTree::Kind kind, FastMark m, std::string_view scalar = {}) {
    FastTree::Item item;
    item.kind = kind;
    item.mark = m;
    item.scalar = scalar;
    tree_->items.push_back(item);
    return static_cast<std::uint32_t>(tree_->items.size() - 1);
  }
  // Moves the children collected on the stack since `from` into node `node`.
  void adopt(std::uint32_t node, std::size_t from) {
    FastTree::Item& item = tree_->items[node];
    item.first = static_cast<std::uint32_t>(tree_->children.size());
    item.count = static_cast<std::uint32_t>(stack_.size() - from);
    tree_->children.insert(tree_->children.end(),
                           stack_.begin() + static_cast<std::ptrdiff_t>(from), stack_.end());
    stack_.resize(from);
  }

  // A scalar yaml-cpp would read as null, or whose type we do not decide here.
  static bool null_like(std::string_view v) {
    return v.empty() || v == "null" || v == "Null" || v == "NULL" || v == "-";
  }

  // A plain scalar; `flow` stops it at , ] } and at ':' (a flow key's end).
  std::uint32_t plain(bool flow) {
    const FastMark m = mark();
    const std::size_t begin = pos_;
    if (peek() == '-' && (peek(1) == ' ' || peek(1) == '\n')) throw Unsupported{};
    std::size_t end = pos_;
    while (!at_end()) {
      const char c = s_[pos_];
      if (plain_char(c)) {
        ++pos_;
        end = pos_;
      } else if (c == ' ' && pos_ + 1 < s_.size() && plain_char(s_[pos_ + 1])) {
        ++pos_;  // one space between words
      } else if (!flow && c == ':' && pos_ + 1 < s_.size() && plain_char(s_[pos_ + 1])) {
        ++pos_;  // "a:b" in block context
      } else {
        break;
      }
    }
    const std::string_view v = s_.substr(begin, end - begin);
    if (null_like(v)) throw Unsupported{};
    return add(FastTree::Kind::Scalar, m, v);
  }

  // A double-quoted scalar on one line, with the escapes \" \\ \/ \n \t.
  std::uint32_t quoted() {
    const FastMark m = mark();
    ++pos_;
    const std::size_t begin = pos_;
    bool escaped = false;
    while (true) {
      if (at_end() || s_[pos_] == '\n') throw Unsupported{};
      if (s_[pos_] == '"') break;
      if (s_[pos_] == '\\') {
        escaped = true;
        ++pos_;
      }
      ++pos_;
    }
    std::string_view v = s_.substr(begin, pos_ - begin);
    ++pos_;
    if (escaped) {
      auto out = std::make_unique<std::string>();
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (v[i] != '\\') {
          *out += v[i];
          continue;
        }
        switch (v[++i]) {
          case '"':
          case '\\':
          case '/':
            *out += v[i];
            break;
          case 'n':
            *out += '\n';
            break;
          case 't':
            *out += '\t';
            break;
          default:
            throw Unsupported{};
        }
      }
      v = *out;
      tree_->unescaped.push_back(std::move(out));
    }
    return add(FastTree::Kind::Scalar, m, v);
  }

  std::uint32_t flow_scalar_or_node() {
    const char c = peek();
    if (c == '[') return flow_seq();
    if (c == '{') return flow_map();
    if (c == '"') return quoted();
    return plain(true);
  }

  std::uint32_t flow_seq() {
    const Nesting nesting(depth_);
    const std::uint32_t node = add(FastTree::Kind::Sequence, mark());
    const std::size_t from = stack_.size();
    ++pos_;
    skip_spaces();
    if (peek() == ']') {
      ++pos_;
    } else {
      while (true) {
        const std::uint32_t item = flow_scalar_or_node();
        stack_.push_back(item);
        skip_spaces();
        const char c = peek();
        ++pos_;
        if (c == ']') break;
        if (c != ',') throw Unsupported{};
        skip_spaces();
      }
    }
    adopt(node, from);
    return node;
  }

  std::uint32_t flow_map() {
    const Nesting nesting(depth_);
    const std::uint32_t node = add(FastTree::Kind::Map, mark());
    const std::size_t from = stack_.size();
    ++pos_;
    skip_spaces();
    if (peek() == '}') {
      ++pos_;
    } else {
      while (true) {
        const std::uint32_t key = peek() == '"' ? quoted() : plain(true);
        if (peek() != ':' || peek(1) != ' ') throw Unsupported{};
        pos_ += 2;
        skip_spaces();
        const std::uint32_t value = flow_scalar_or_node();
        stack_.push_back(key);
        stack_.push_back(value);
        skip_spaces();
        const char c = peek();
        ++pos_;
        if (c == '}') break;
        if (c != ',') throw Unsupported{};
        skip_spaces();
      }
    }
    adopt(node, from);
    return node;
  }

  // The value after "key:" or "-": inline on this line, or a block on the next lines
  // indented deeper than `parent`.
  std::uint32_t value(std::size_t parent) {
    skip_spaces();
    if (peek() == '\n') {
      next_line();
      skip_blank_lines();
      const std::size_t n = indent();
      if (at_end() || n <= parent) throw Unsupported{};  // null, or a sequence not indented
      pos_ += n;
      const bool seq = peek() == '-' && (peek(1) == ' ' || peek(1) == '\n');
      pos_ -= n;
      return seq ? block_seq(n) : block_map(n);
    }
    const char c = peek();
    std::uint32_t v;
    if (c == '[') {
      v = flow_seq();
    } else if (c == '{') {
      v = flow_map();
    } else if (c == '"') {
      v = quoted();
    } else {
      v = plain(false);
    }
    end_of_line();
    return v;
  }

  std::uint32_t block_map(std::size_t ind) {
    const Nesting nesting(depth_);
    const std::uint32_t node = add(FastTree::Kind::Map, FastMark{line_, static_cast<int>(ind)});
    const std::size_t from = stack_.size();
    while (true) {
      skip_blank_lines();
      if (at_end()) break;
      const std::size_t n = indent();
      if (n < ind) break;
      if (n > ind) throw Unsupported{};
      pos_ += n;
      const FastMark m = mark();
      std::uint32_t key;
      if (peek() == '"') {
        key = quoted();
      } else {
        const std::size_t begin = pos_;
        while (!at_end() && key_char(s_[pos_])) ++pos_;
        const std::string_view k = s_.substr(begin, pos_ - begin);
        if (null_like(k)) throw Unsupported{};
        key = add(FastTree::Kind::Scalar, m, k);
      }
      if (peek() != ':' || (peek(1) != ' ' && peek(1) != '\n')) throw Unsupported{};
      ++pos_;
      stack_.push_back(key);
      const std::uint32_t v = value(ind);
      stack_.push_back(v);
    }
    adopt(node, from);
    return node;
  }

  std::uint32_t block_seq(std::size_t ind) {
    const Nesting nesting(depth_);
    const std::uint32_t node =
        add(FastTree::Kind::Sequence, FastMark{line_, static_cast<int>(ind)});
    const std::size_t from = stack_.size();
    while (true) {
      skip_blank_lines();
      if (at_end()) break;
      const std::size_t n = indent();
      if (n < ind) break;
      if (n > ind) throw Unsupported{};
      pos_ += n;
      if (peek() != '-' || (peek(1) != ' ' && peek(1) != '\n')) throw Unsupported{};
      ++pos_;
      if (peek() == ' ') {
        skip_spaces();
        if (peek() == '-') throw Unsupported{};  // "- - x": compact nesting
      }
      const std::uint32_t v = value(ind);
      stack_.push_back(v);
    }
    adopt(node, from);
    return node;
  }

  std::string_view s_;
  std::size_t pos_ = 0, line_start_ = 0;
  int line_ = 0;
  int depth_ = 0;  // open flow and block collections
  FastTree* tree_ = nullptr;
  std::vector<std::uint32_t> stack_;
};

// Whether the text has bytes the fast path never handles (tabs, CR, non-ASCII; the
// comment, anchor, alias, tag, directive and single-quote indicators).
bool needs_full_yaml(std::string_view text) {
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x80 || c == '\t' || c == '\r' || c == '#' || c == '&' || c == '*' || c == '!' ||
        c == '%' || c == '\'' || c == '|' || c == '>' || c == '?' || c == '@' || c == '`') {
      return true;
    }
  }
  return false;
}

}  // namespace

std::optional<std::uint32_t> read_fast_tree(std::string_view text, FastTree& tree) {
  if (needs_full_yaml(text)) return std::nullopt;
  try {
    return FastParser(text).parse(tree);
  } catch (const FastParser::Unsupported&) {
    return std::nullopt;
  }
}

}  // namespace rhr::sdk::detail
