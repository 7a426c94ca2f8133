#pragma once
/// @file
/// The limits every rhr reader holds its input to, in one place: a size in bytes, checked
/// before a file is read, and a nesting depth, checked on the text before a parser that
/// recurses (yaml-cpp, tinyxml) sees it. Skill documents, demonstration files, role graphs,
/// scenes, store exports, plugin manifests, users files and URDF models all go through
/// these; each reader states its own byte limit. A reader turns an InputProblem into its
/// own error type, naming the source.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace rhr::sdk {

/// How deep any reader lets its input nest: YAML collections, counting what an alias
/// brings in where it is used, and XML elements. Real inputs nest fewer than 10 levels;
/// recursive parsers need a stack frame or more per level.
inline constexpr std::size_t kMaxInputDepth = 64;

/// Why an input is refused, and where: 1-based line and column (in bytes), both 0 when
/// the problem concerns the whole input (its size, or a file that cannot be read).
struct InputProblem {
  std::size_t line = 0;
  std::size_t column = 0;
  std::string message;

  /// `source:line:column: message`, or `source: message` for the whole input.
  std::string str(const std::string& source) const;
};

/// `bytes` as people read a limit: "4 MiB", "512 KiB", "100 bytes".
std::string format_byte_limit(std::size_t bytes);

/// Refuses a text of `size` bytes above `max_bytes`: "is 5000000 bytes; the limit is
/// 4194304 (4 MiB)".
std::optional<InputProblem> check_input_size(std::size_t size, std::size_t max_bytes);

/// Checks, without reading it, that `path` is a regular file (a FIFO or a device has no
/// size to check and may never end) of at most `max_bytes`: "file is 5000000 bytes; the
/// limit is 4194304 (4 MiB)". For readers that stream the file (demonstrations).
std::optional<InputProblem> check_input_file(const std::filesystem::path& path,
                                             std::size_t max_bytes);

/// Reads the whole file at `path` into `text` after check_input_file(); a file that grows
/// past the limit while it is read is refused too. Returns the problem, or nullopt when
/// `text` holds the file.
std::optional<InputProblem> read_input_file(const std::filesystem::path& path,
                                            std::size_t max_bytes, std::string& text);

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
