#pragma once
/// @file
/// How deep every rhr reader lets its input nest, checked on the text before a parser that
/// recurses (yaml-cpp, tinyxml) sees it. Skill documents, role graphs, scenes, store
/// exports, plugin manifests, users files and URDF models all go through these scans (their
/// sizes are bounded before they are read: paths.hpp, read_data_file()). A reader turns an
/// InputProblem into its own error type, naming the source.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace rhr::sdk {

/// How deep any reader lets its input nest: YAML collections, counting what an alias
/// brings in where it is used, and XML elements. Real inputs nest fewer than 10 levels;
/// recursive parsers need a stack frame or more per level.
inline constexpr std::size_t kMaxInputDepth = 64;

/// Why a text is refused, and where: 1-based line and column (in bytes).
struct InputProblem {
  std::size_t line = 0;
  std::size_t column = 0;
  std::string message;

  /// `source:line:column: message`.
  std::string str(const std::string& source) const;
};

/// The first place where YAML `text` nests deeper than `max_depth` collections, if any.
/// Flow (`[`, `{`) and block (indented, `- `) collections count alike, in the first
/// document and any after it. An alias counts as deep as the node it names, so a chain of
/// aliases cannot build a deeper tree than the limit, and an alias inside the node it
/// names (a cycle, infinitely deep) is refused. A cheap scan of the text, not a parser:
/// it reads quoted scalars, comments, block scalars and plain multi-line scalars as
/// YAML does, so that it never sees structure in them; text that is not valid YAML is
/// left to the parser to refuse.
std::optional<InputProblem> check_yaml_nesting(std::string_view text,
                                               std::size_t max_depth = kMaxInputDepth);

/// The first place where XML `text` nests elements deeper than `max_depth`, if any.
/// Comments, CDATA sections, declarations and processing instructions are skipped as
/// tinyxml (URDF's parser) reads them; quoted attribute values may hold any character.
std::optional<InputProblem> check_xml_nesting(std::string_view text,
                                              std::size_t max_depth = kMaxInputDepth);

}  // namespace rhr::sdk
