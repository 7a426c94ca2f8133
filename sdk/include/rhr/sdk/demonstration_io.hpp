#pragma once
/// @file
/// Demonstrations as CSV files, one row per sample:
///
/// ```
/// demo,t,x,y,vx,vy
/// 1,0,-0.3,0.4,0.01,-0.02
/// 1,0.01,-0.2999,0.3998,0.01,-0.02
/// 2,0,...
/// ```
///
/// The first line is the header. Column order is free and other columns are ignored;
/// `demo` holds an integer id and `t` the time in seconds. Cells are plain: no quoting,
/// blanks around a cell are ignored, CRLF line ends and a UTF-8 byte order mark are
/// accepted, blank lines are skipped. The LASA handwriting set in this layout loads with
/// `read_demonstrations(path, {"x", "y"}, {"vx", "vy"})`.

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "rhr/sdk/skill.hpp"

namespace rhr::sdk {

/// Demonstration files above this size are refused unread (256 MiB).
inline constexpr std::size_t kMaxDemonstrationFileBytes = std::size_t{256} << 20;

/// A demonstration file that cannot be read or written. The message is
/// `file:line: reason` when a line is at fault, otherwise `file: reason`.
class DemonstrationFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads the demonstrations in the CSV file at `path`. `state_columns` (at least one)
/// become the state, in that order, and DemonstrationSet::state_names; when
/// `velocity_columns` is not empty it names one column per state, and every demo gets
/// its velocity from them; otherwise velocities stay empty. Rows are grouped by `demo`
/// id, demos in order of first appearance (a demo's rows need not be adjacent); within
/// a demo `t` must increase strictly. The frame is left empty: the file does not say it.
///
/// Throws DemonstrationFileError for a missing file, one larger than
/// kMaxDemonstrationFileBytes, an empty file or one with no data rows, a missing or
/// repeated column (the message lists the header), a row whose cell count differs from
/// the header's, a cell that is not a finite number (or, under `demo`, not an integer),
/// a time that does not increase, and a demo with fewer than 2 samples. Throws
/// std::invalid_argument when `state_columns` is empty, a name is repeated, or
/// `velocity_columns` is neither empty nor as long as `state_columns`.
DemonstrationSet read_demonstrations(const std::filesystem::path& path,
                                     const std::vector<std::string>& state_columns,
                                     const std::vector<std::string>& velocity_columns = {});

/// Writes `set` to `path` as CSV with the header `demo,t,<state...>`, followed by
/// `v<state>` columns (e.g. `vx`) when the demos carry velocities. Numbers are written in
/// the shortest form that reads back exactly. The text goes to a temporary file in the
/// same directory that is then renamed over `path`, so a crash never leaves half a file.
///
/// Only a set that read_demonstrations() would read back is written: throws
/// DemonstrationFileError naming the demo when names are empty, repeated, clash with
/// `demo`/`t`/a velocity column or hold a comma, quote or line break; when shapes
/// disagree (time N, position D x N, velocity D x N or empty), some demos have velocity
/// and others not, a value is not finite, times do not increase strictly, a demo has
/// fewer than 2 samples or two demos share an id; and when the file cannot be written.
void write_demonstrations(const DemonstrationSet& set, const std::filesystem::path& path);

/// Resamples every demo to `points` samples evenly spaced in time between its first and
/// last sample, by linear interpolation of positions and, when present, velocities. Ids,
/// names and frame are kept; the first and last samples are reproduced exactly. Throws
/// std::invalid_argument when `points` < 2 or a demo is malformed (shapes disagree, fewer
/// than 2 samples, times not strictly increasing or not finite).
DemonstrationSet resample(const DemonstrationSet& set, std::size_t points);

}  // namespace rhr::sdk
