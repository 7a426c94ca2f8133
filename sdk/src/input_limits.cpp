#include "rhr/sdk/input_limits.hpp"

#include <algorithm>
#include <unordered_map>
#include <utility>
#include <vector>

namespace rhr::sdk {

namespace {

// 1-based line and column of byte `at`.
InputProblem problem_at(std::string_view text, std::size_t at, std::string message) {
  at = std::min(at, text.size());
  const std::string_view before = text.substr(0, at);
  const std::size_t line =
      1 + static_cast<std::size_t>(std::count(before.begin(), before.end(), '\n'));
  const std::size_t line_start = before.rfind('\n');
  const std::size_t column = line_start == std::string_view::npos ? at + 1 : at - line_start;
  return {line, column, std::move(message)};
}

std::string too_deep(std::size_t max_depth) {
  return "nesting is too deep: more than " + std::to_string(max_depth) + " levels";
}

// One pass over YAML text that keeps the stack of open collections as a YAML parser
// would, without building anything. Block collections are known by their columns, flow
// collections by their brackets; scalars are skipped by their kind.
class YamlNesting {
 public:
  YamlNesting(std::string_view text, std::size_t max_depth) : s_(text), max_(max_depth) {}

  std::optional<InputProblem> run() {
    try {
      if (s_.substr(0, 3) == "\xEF\xBB\xBF") p_ = 3;
      while (p_ < s_.size()) block_line();
      while (!stack_.empty()) pop();
    } catch (const Found& f) {
      return problem_at(s_, f.at, f.message);
    }
    return std::nullopt;
  }

 private:
  struct Found {
    std::size_t at;
    std::string message;
  };
  struct Level {
    long indent;          // a block collection's column; -1 for a flow collection
    bool seq;             // a sequence (not a mapping)
    bool indentless;      // a block sequence at its parent mapping's column
    std::size_t deepest;  // the deepest level reached inside, aliases expanded
    std::string anchor;   // its anchor, if it has one
  };
  struct Anchor {
    std::size_t height = 0;   // collection levels of the anchored node, itself included
    std::size_t open_at = 0;  // while the node is still open: its depth; otherwise 0
  };

  bool end(std::size_t i) const { return i >= s_.size(); }
  bool is_break(std::size_t i) const { return end(i) || s_[i] == '\n' || s_[i] == '\r'; }
  bool is_blank(std::size_t i) const { return is_break(i) || s_[i] == ' ' || s_[i] == '\t'; }
  bool is_flow_indicator(std::size_t i) const {
    return !end(i) &&
           (s_[i] == ',' || s_[i] == '[' || s_[i] == ']' || s_[i] == '{' || s_[i] == '}');
  }
  // A '#' starts a comment at the start of a line or after a blank.
  bool comment_starts(std::size_t i) const {
    return !end(i) && s_[i] == '#' &&
           (i == 0 || s_[i - 1] == ' ' || s_[i - 1] == '\t' || s_[i - 1] == '\n' ||
            s_[i - 1] == '\r');
  }
  long column() const { return static_cast<long>(p_ - line_start_); }
  long block_indent() const { return stack_.empty() ? -1 : stack_.back().indent; }

  void skip_blanks() {
    while (!end(p_) && (s_[p_] == ' ' || s_[p_] == '\t')) ++p_;
  }
  void skip_line() {
    while (!end(p_) && s_[p_] != '\n') ++p_;
    if (!end(p_)) ++p_;
  }
  void newline_at(std::size_t i) { line_start_ = i + 1; }

  void reach(std::size_t depth, std::size_t at, const std::string& why) {
    if (depth > max_) throw Found{at, why};
    if (!stack_.empty()) stack_.back().deepest = std::max(stack_.back().deepest, depth);
  }

  void push(long indent, bool seq, bool indentless, std::size_t at) {
    const std::size_t depth = stack_.size() + 1;
    if (depth > max_) throw Found{at, too_deep(max_)};
    Level level{indent, seq, indentless, depth, {}};
    if (has_pending_) {
      level.anchor = std::move(pending_);
      has_pending_ = false;
      anchors_[level.anchor] = Anchor{0, depth};
    }
    stack_.push_back(std::move(level));
  }

  void pop() {
    Level level = std::move(stack_.back());
    stack_.pop_back();
    const std::size_t depth = stack_.size() + 1;
    if (!level.anchor.empty()) {
      Anchor& a = anchors_[level.anchor];
      if (a.open_at == depth) a = Anchor{level.deepest - depth + 1, 0};
    }
    if (!stack_.empty()) stack_.back().deepest = std::max(stack_.back().deepest, level.deepest);
  }

  // The pending anchor names a scalar (or nothing): it adds no depth.
  void anchor_scalar() {
    if (!has_pending_) return;
    anchors_[pending_] = Anchor{0, 0};
    has_pending_ = false;
  }

  std::string read_name(bool in_flow) {
    const std::size_t from = ++p_;
    while (!is_blank(p_) && !(in_flow && is_flow_indicator(p_))) ++p_;
    return std::string(s_.substr(from, p_ - from));
  }

  void property(bool in_flow) {
    const bool anchor = s_[p_] == '&';
    std::string name = read_name(in_flow);
    if (!anchor) return;  // a tag
    pending_ = std::move(name);
    has_pending_ = true;
    pending_line_ = line_start_;
  }

  void alias(bool in_flow) {
    const std::size_t at = p_;
    const std::string name = read_name(in_flow);
    has_pending_ = false;
    const auto it = anchors_.find(name);
    if (it == anchors_.end()) return;  // an unknown alias is the parser's to refuse
    if (it->second.open_at != 0) {
      throw Found{at, "alias '*" + name + "' is inside the node it names (a cycle)"};
    }
    reach(stack_.size() + it->second.height, at,
          too_deep(max_) + " with what alias '*" + name + "' names");
  }

  // A block collection entry (`- `, `? `, or a key) at column `col`.
  void open_block(long col, bool seq, std::size_t at) {
    if (!stack_.empty()) {
      const Level& top = stack_.back();
      if (top.indent == col) {
        if (top.seq == seq) return;  // the next entry of the same collection
        if (seq) return push(col, true, true, at);
        if (top.indentless) {
          pop();
          return open_block(col, seq, at);
        }
        return;  // not valid YAML; the parser says so
      }
      if (top.indent > col) return;
    }
    push(col, seq, false, at);
  }

  void quoted() {
    const char quote = s_[p_++];
    while (!end(p_)) {
      const char c = s_[p_];
      if (c == '\n') newline_at(p_);
      if (quote == '"' && c == '\\') {
        if (!end(p_ + 1) && s_[p_ + 1] == '\n') newline_at(p_ + 1);
        p_ += 2;
        continue;
      }
      ++p_;
      if (c == quote) {
        if (quote == '\'' && !end(p_) && s_[p_] == '\'') {
          ++p_;
          continue;
        }
        return;
      }
    }
  }

  // From a '[' or '{' to its match (or the end of the text).
  void flow() {
    const std::size_t base = stack_.size();
    bool node_start = true;   // where a node may begin: quotes and properties mean something
    bool after_node = false;  // after a quoted scalar or a collection, ':' is an indicator
    while (!end(p_)) {
      const char c = s_[p_];
      if (c == '\n') {
        newline_at(p_);
        ++p_;
        continue;
      }
      if (c == ' ' || c == '\t' || c == '\r') {
        ++p_;
        continue;
      }
      if (comment_starts(p_)) {
        while (!is_break(p_)) ++p_;
        continue;
      }
      if (c == '[' || c == '{') {
        push(-1, c == '[', false, p_);
        ++p_;
        node_start = true;
        after_node = false;
        continue;
      }
      if (c == ']' || c == '}') {
        if (stack_.size() == base) return;  // a closer without an opener: the parser's error
        anchor_scalar();
        pop();
        ++p_;
        if (stack_.size() == base) return;
        node_start = false;
        after_node = true;
        continue;
      }
      if (c == ',' || (c == ':' && (after_node || is_blank(p_ + 1) || is_flow_indicator(p_ + 1))) ||
          (c == '?' && node_start && is_blank(p_ + 1))) {
        if (c == ',') anchor_scalar();
        ++p_;
        node_start = true;
        after_node = false;
        continue;
      }
      if (node_start && (c == '"' || c == '\'')) {
        anchor_scalar();
        quoted();
        node_start = false;
        after_node = true;
        continue;
      }
      if (node_start && (c == '&' || c == '!')) {
        property(true);
        continue;
      }
      if (node_start && c == '*') {
        alias(true);
        node_start = false;
        after_node = true;
        continue;
      }
      if (node_start) anchor_scalar();
      node_start = false;
      after_node = false;
      ++p_;
    }
    while (stack_.size() > base) pop();
  }

  // The node that starts at p_ and what follows it on its line. `in_block` allows block
  // indicators (`- `, `? `, `: `); `key_ok` allows the node to be a mapping's key.
  void node(bool in_block, bool key_ok) {
    for (;;) {
      skip_blanks();
      if (is_break(p_) || comment_starts(p_)) {
        slot_open_ = true;  // the node, if any, is on a later line
        return;
      }
      const long col = column();
      const std::size_t at = p_;
      const std::size_t line = line_start_;
      const char c = s_[p_];
      if (in_block && (c == '-' || c == '?' || c == ':') && is_blank(p_ + 1)) {
        open_block(col, c == '-', at);
        ++p_;
        continue;
      }
      if (c == '&' || c == '!') {
        property(false);
        continue;
      }
      slot_open_ = false;
      if (c == '|' || c == '>') {
        anchor_scalar();
        block_scalar_ = true;
        block_scalar_parent_ = block_indent();
        return;
      }
      // An anchor written on an earlier line belongs to a collection that starts here; one
      // written just before a key belongs to the key.
      const bool anchor_on_line = has_pending_ && pending_line_ == line;
      if (c == '*') {
        alias(false);
      } else if (c == '[' || c == '{') {
        flow();
      } else if (c == '"' || c == '\'') {
        if (anchor_on_line) anchor_scalar();
        quoted();
      } else {
        // A plain scalar: a key if ": " follows on its line.
        std::size_t i = p_;
        while (!is_break(i) && !(s_[i] == ':' && is_blank(i + 1)) && !comment_starts(i)) ++i;
        if (!key_ok || end(i) || s_[i] != ':') {
          anchor_scalar();
          return;
        }
        if (anchor_on_line) anchor_scalar();
        p_ = i;
      }
      if (!key_ok || line_start_ != line) return;
      skip_blanks();
      if (end(p_) || s_[p_] != ':' || !is_blank(p_ + 1)) return;
      open_block(col, false, at);
      ++p_;
      in_block = false;
      key_ok = false;
    }
  }

  void block_line() {
    line_start_ = p_;
    std::size_t q = p_;
    while (!end(q) && s_[q] == ' ') ++q;
    const long indent = static_cast<long>(q - p_);
    std::size_t r = q;
    while (!end(r) && s_[r] == '\t') ++r;
    if (is_break(r) || comment_starts(r)) return skip_line();

    const bool marker = indent == 0 && s_.size() - q >= 3 && is_blank(q + 3) &&
                        (s_.substr(q, 3) == "---" || s_.substr(q, 3) == "...");
    if (marker) {
      // A new document: nothing stays open, and its anchors are its own.
      while (!stack_.empty()) pop();
      anchors_.clear();
      has_pending_ = false;
      block_scalar_ = false;
      slot_open_ = true;
      if (s_[q] == '.') return skip_line();
      p_ = q + 3;
      node(false, false);
      return skip_line();
    }
    if (block_scalar_) {
      if (indent > block_scalar_parent_) return skip_line();
      block_scalar_ = false;
    }
    if (indent == 0 && s_[q] == '%' && stack_.empty()) return skip_line();  // a directive
    // A line indented under a scalar continues it (a plain scalar over several lines).
    if (!slot_open_ && indent > block_indent()) return skip_line();

    while (!stack_.empty() && stack_.back().indent > indent) pop();
    const bool entry = s_[q] == '-' && is_blank(q + 1);
    if (!stack_.empty() && stack_.back().indentless && stack_.back().indent == indent && !entry) {
      pop();
    }
    p_ = q;
    node(true, true);
    skip_line();
  }

  std::string_view s_;
  std::size_t max_;
  std::size_t p_ = 0;
  std::size_t line_start_ = 0;
  std::vector<Level> stack_;
  std::unordered_map<std::string, Anchor> anchors_;
  std::string pending_;  // an anchor read, waiting for its node
  bool has_pending_ = false;
  std::size_t pending_line_ = 0;
  bool slot_open_ = true;  // the last line left a node to come (after "key:", "- ", ...)
  bool block_scalar_ = false;
  long block_scalar_parent_ = -1;
};

}  // namespace

std::string InputProblem::str(const std::string& source) const {
  return source + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + message;
}

std::optional<InputProblem> check_yaml_nesting(std::string_view text, std::size_t max_depth) {
  return YamlNesting(text, max_depth).run();
}

std::optional<InputProblem> check_xml_nesting(std::string_view text, std::size_t max_depth) {
  // What tinyxml reads after a '<': a comment, CDATA, an end tag, an element (a letter,
  // '_' or a byte above 126 next), or something it skips to the next '>'.
  std::size_t depth = 0;
  std::size_t p = 0;
  const auto skip_past = [&](std::string_view terminator, std::size_t from) {
    const std::size_t at = text.find(terminator, from);
    return at == std::string_view::npos ? text.size() : at + terminator.size();
  };
  while ((p = text.find('<', p)) != std::string_view::npos) {
    const std::size_t open = p;
    const std::string_view rest = text.substr(p);
    if (rest.substr(0, 4) == "<!--") {
      p = skip_past("-->", p + 4);
      continue;
    }
    if (rest.substr(0, 9) == "<![CDATA[") {
      p = skip_past("]]>", p + 9);
      continue;
    }
    if (rest.size() > 1 && rest[1] == '/') {
      if (depth > 0) --depth;
      p = skip_past(">", p + 2);
      continue;
    }
    const auto next = rest.size() > 1 ? static_cast<unsigned char>(rest[1]) : 0;
    const bool element =
        (next >= 'a' && next <= 'z') || (next >= 'A' && next <= 'Z') || next == '_' || next > 126;
    if (!element) {
      p = skip_past(">", p + 1);
      continue;
    }
    // A start tag: attribute values in quotes may hold '>'; "/>" closes an empty element.
    p += 2;
    char quote = 0;
    while (p < text.size()) {
      const char c = text[p];
      if (quote) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '>') {
        break;
      }
      ++p;
    }
    if (p >= text.size()) break;
    const bool empty = text[p - 1] == '/';
    ++p;
    if (empty) continue;
    if (++depth > max_depth) return problem_at(text, open, too_deep(max_depth) + " of elements");
  }
  return std::nullopt;
}

}  // namespace rhr::sdk
