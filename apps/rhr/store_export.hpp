#pragma once
// The store export file of `rhr store export | import`: a self-describing YAML document of
// everything a store holds, its writer, and its reader. The reader is bounded: the file's
// size, the depth of its collections and the size it expands to through YAML aliases, so
// that no file makes it take more memory or time than a few times its own size.

#include <cstddef>
#include <string>
#include <vector>

#include "rhr/sdk/input_limits.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr/sdk/store_support.hpp"

namespace rhr::apps {

/// The `format` of every export, and the newest `format_version` this build reads and
/// writes.
inline constexpr const char* kExportFormat = "rhr-store-export";
inline constexpr int kExportVersion = 1;

/// Larger exports are neither written nor read (64 MiB). An export holds every skill
/// version of a store, a few kB each, so this is tens of thousands of them; yaml-cpp takes
/// many times the file's size in memory.
inline constexpr std::size_t kMaxExportBytes = std::size_t{64} << 20;

/// The deepest nesting of collections read, as for every reader (sdk::kMaxInputDepth,
/// checked on the text first); the walk through the parsed document, aliases expanded,
/// keeps to it too. An export uses 5 levels (objects, an object, its skills, a version, its
/// acknowledgements, one of them).
inline constexpr std::size_t kMaxExportDepth = sdk::kMaxInputDepth;

/// An alias stands for a copy of what its anchor names. The document a file expands to,
/// counted as one byte per node plus the bytes of every scalar with each alias expanded,
/// may be at most kExportExpansionFactor times the file's size plus kExportExpansionSlack;
/// a file without aliases always expands to less than its own size.
inline constexpr std::size_t kExportExpansionFactor = 2;
inline constexpr std::size_t kExportExpansionSlack = std::size_t{1} << 20;

/// A place in an export file, 1-based.
struct FilePlace {
  int line = 0;
  int column = 0;
};

/// An export read back: its records and where each began in the file.
struct ExportFile {
  sdk::StoreContents contents;
  std::vector<FilePlace> object_at, version_at, acknowledgement_at, behaviour_at;

  /// Where `item` of contents began.
  FilePlace at(const sdk::ContentsItem& item) const;
};

/// The export of `contents` (versions of one skill in ascending order, acknowledgements of
/// versions in `contents`), naming `source` (the store's URL) and the time `exported_s`.
/// The text reads back with parse_export() to the same contents.
std::string render_export(const sdk::StoreContents& contents, const std::string& source,
                          double exported_s);

/// Reads an export from `text`; `name` names it in messages. Refuses, with
/// std::runtime_error "NAME:LINE:COLUMN: why", text nested deeper than
/// sdk::check_yaml_nesting() allows, text that is not YAML or not an export of
/// a format version this build reads, a collection nested deeper than kMaxExportDepth, an
/// expansion above its bound, a key given twice in one mapping, a key the format does
/// not have, a value of the wrong type, a task given twice for one object and versions
/// of a skill that do not ascend. Checks on the records themselves are
/// sdk::check_contents().
ExportFile parse_export(const std::string& text, const std::string& name);

/// parse_export() of the file at `path`, read by sdk::read_data_file(): a regular file (a
/// FIFO or a device is refused without waiting) of at most kMaxExportBytes.
ExportFile read_export(const std::string& path);

}  // namespace rhr::apps
