// The nesting limit every reader shares (rhr/sdk/input_limits.hpp): the scans of YAML and
// XML text, the YAML one checked against yaml-cpp's own view of the same documents.
#include "rhr/sdk/input_limits.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <string>
#include <utility>
#include <vector>

using rhr::sdk::check_xml_nesting;
using rhr::sdk::check_yaml_nesting;
using rhr::sdk::InputProblem;

namespace {

// The least depth limit `check` lets the text through with (capped at 500).
template <class Check>
std::size_t least_depth(const std::string& text, Check check) {
  for (std::size_t d = 0; d < 500; ++d) {
    if (!check(text, d)) return d;
  }
  return 500;
}
std::size_t yaml_depth(const std::string& text) {
  return least_depth(text,
                     [](const std::string& t, std::size_t d) { return check_yaml_nesting(t, d); });
}
std::size_t xml_depth(const std::string& text) {
  return least_depth(text,
                     [](const std::string& t, std::size_t d) { return check_xml_nesting(t, d); });
}

// How deep yaml-cpp's tree of the first document is (collections on the longest path),
// aliases followed; without recursion, so that the test itself cannot overflow.
std::size_t yaml_cpp_depth(const std::string& text) {
  std::size_t deepest = 0;
  std::vector<std::pair<YAML::Node, std::size_t>> todo{{YAML::Load(text), 0}};
  while (!todo.empty()) {
    auto [node, above] = todo.back();
    todo.pop_back();
    if (!node.IsSequence() && !node.IsMap()) continue;
    deepest = std::max(deepest, above + 1);
    for (const auto& child : node) {
      if (node.IsMap()) {
        todo.emplace_back(child.first, above + 1);
        todo.emplace_back(child.second, above + 1);
      } else {
        todo.emplace_back(child, above + 1);
      }
    }
  }
  return deepest;
}

std::string repeat(const std::string& s, std::size_t n) {
  std::string out;
  out.reserve(s.size() * n);
  for (std::size_t i = 0; i < n; ++i) out += s;
  return out;
}

}  // namespace

TEST(YamlNesting, CountsCollectionsAsYamlCppBuildsThem) {
  const std::vector<std::string> documents = {
      "scalar\n",
      "a: 1\n",
      "[]",
      "[[1], [2, [3]]]",
      "{a: {b: [1]}}",
      "a:\n  b:\n    c: 1\n",
      "- - - x\n",
      "- a: 1\n  b: [1, [2]]\n",
      "a:\n- b\n- c: 1\n",
      "a:\n- b\nc: {d: [1]}\n",
      "a:\n  - b:\n    - c:\n      - d\n",
      "? [a, [b]]\n: c\n",
      // Text that looks like structure but is a scalar or a comment.
      "a: \"[[[[ {{{\"\nb: '[[ '' ]]'\n",
      "a: 1 # [[[[\n# {{{{\nb: 2\n",
      "a: |\n  [[[[\n  - - -\n  x: {y: [\nb: 1\n",
      "a: >-\n  {{{{\n\n  {{\nb: [1]\n",
      "a: text\n  [[[ more text\nb: 1\n",
      "a: x[[[[ y\nb: http://host:80/[\n",
      "[\"]]]\", '[[[', \"\\\"[\"]",
      "[ # ]]]\n  1, [2]]",
      "{\"a\":\"[[[\",\"b\":[1,{\"c\":2}]}",
      "k: [a, b,\n  [c,\n   [d]]]\n",
      "- |\n  - - -\n- [x]\n",
      // Anchors and aliases: an alias stands for its node, as deep as it is.
      "a: &x [[1]]\nb: [*x]\n",
      "a: &x\n  - [1]\nb: [*x]\n",
      "&k a: [1]\nb: *k\n",
      "a: &a [&a x, *a]\n",
      "a: &a [1]\nb: &b [*a, *a]\nc: &c [*b, [*b]]\nd: [*c]\n",
      "a: &s 1\nb: [*s]\n",
      "%YAML 1.2\n---\na: [1]\n...\n",
  };
  for (const auto& doc : documents) {
    SCOPED_TRACE(doc);
    EXPECT_EQ(yaml_depth(doc), yaml_cpp_depth(doc));
  }
}

TEST(YamlNesting, EveryDocumentOfAStreamCounts) {
  EXPECT_EQ(yaml_depth("--- [[1]]\n--- [[[2]]]\n"), 3u);
  EXPECT_EQ(yaml_depth("a: 1\n---\n- - x\n"), 2u);
}

TEST(YamlNesting, RefusesAt65LevelsWithThePlace) {
  for (const char* open : {"[", "{a: "}) {
    SCOPED_TRACE(open);
    const std::string deep = "a: 1\nb: " + repeat(open, 200000);
    const auto p = check_yaml_nesting(deep);
    ASSERT_TRUE(p);
    EXPECT_EQ(p->line, 2u);
    EXPECT_EQ(p->column, 4 + 63 * std::string(open).size());  // the 64th opener; "b" is 1
    EXPECT_EQ(p->message, "nesting is too deep: more than 64 levels");
    EXPECT_EQ(p->str("g.yaml"), "g.yaml:2:" + std::to_string(p->column) +
                                    ": nesting is too deep: more than 64 levels");
  }
  const auto compact = check_yaml_nesting(repeat("- ", 200000) + "x\n");
  ASSERT_TRUE(compact);
  EXPECT_EQ(compact->line, 1u);
  EXPECT_EQ(compact->column, 129u);  // the 65th dash

  std::string indented;
  for (std::size_t i = 0; i < 100; ++i) indented += std::string(i, ' ') + "a:\n";
  const auto block = check_yaml_nesting(indented);
  ASSERT_TRUE(block);
  EXPECT_EQ(block->line, 65u);
  EXPECT_EQ(block->column, 65u);

  // 64 levels are fine, of every kind.
  EXPECT_FALSE(check_yaml_nesting(repeat("[", 64) + repeat("]", 64)));
  EXPECT_FALSE(check_yaml_nesting(repeat("- ", 64) + "x\n"));
  EXPECT_FALSE(check_yaml_nesting(std::string(indented, 0, indented.find(std::string(64, ' ')))));
}

TEST(YamlNesting, AliasesCannotBuildDeeperTrees) {
  // Each anchor holds the one before it 10 levels deeper: text 11 levels deep, a tree of 70.
  std::string chain = "a0: &a0 [1]\n";
  for (int i = 1; i <= 7; ++i) {
    chain += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " " + repeat("[", 10) + "*a" +
             std::to_string(i - 1) + repeat("]", 10) + "\n";
  }
  EXPECT_EQ(yaml_depth(chain), yaml_cpp_depth(chain));
  const auto p = check_yaml_nesting(chain);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->line, 8u);
  EXPECT_NE(p->message.find("alias '*a6'"), std::string::npos) << p->message;
}

TEST(YamlNesting, AnAliasInsideItsOwnNodeIsACycle) {
  for (const char* doc : {"a: &a [*a]\n", "a: &a {b: [*a]}\n", "a: &a\n  b: *a\n"}) {
    SCOPED_TRACE(doc);
    const auto p = check_yaml_nesting(doc);
    ASSERT_TRUE(p);
    EXPECT_EQ(p->message, "alias '*a' is inside the node it names (a cycle)");
  }
}

TEST(YamlNesting, LeavesInvalidYamlToTheParser) {
  for (const char* doc : {"]]]]", "a: [1, 2\n", "{", "a: *nowhere\n", "'unterminated", "\t- x"}) {
    EXPECT_FALSE(check_yaml_nesting(doc)) << doc;
  }
}

TEST(XmlNesting, CountsElementsAsTinyxmlReadsThem) {
  EXPECT_EQ(xml_depth("<robot><link name='a'/></robot>"), 1u);
  EXPECT_EQ(xml_depth("<?xml version=\"1.0\"?>\n<!DOCTYPE robot>\n<a><b><c/></b><b></b></a>"), 2u);
  EXPECT_EQ(xml_depth("<a><!-- <b><b><b> --><![CDATA[<c><c>]]></a>"), 1u);
  EXPECT_EQ(xml_depth("<a x='>' y=\"/>\"><b>1 < 2</b></a>"), 2u);
  EXPECT_EQ(xml_depth("no markup at all"), 0u);
  const auto p = check_xml_nesting("<robot>\n" + repeat("<a>", 200000));
  ASSERT_TRUE(p);
  EXPECT_EQ(p->line, 2u);
  EXPECT_EQ(p->column, 1u + 63 * 3);  // the 64th <a>, under <robot>
  EXPECT_EQ(p->message, "nesting is too deep: more than 64 levels of elements");
  EXPECT_FALSE(check_xml_nesting(repeat("<a>", 64) + repeat("</a>", 64)));
}
