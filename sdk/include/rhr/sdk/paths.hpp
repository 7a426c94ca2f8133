#pragma once
/// @file
/// Finding and reading data files (robot models, scenes, users files) that parameters and
/// graphs name.

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"

namespace rhr::sdk {

/// Directories searched for data, in order: the graph's directory, each entry of
/// RHR_MODEL_PATH (colon-separated), then `<prefix>/share/rhr/models` and
/// `<prefix>/share/rhr` (for `config/...`) of the running executable's install prefix
/// (also present in a build tree).
std::vector<std::filesystem::path> data_search_path(const ComponentContext& context);

/// Resolves `name`: an absolute path is taken as it is; a relative one is looked up in
/// data_search_path(), and the first regular file found is the answer. Throws
/// std::runtime_error: for an absolute path that is not a regular file, naming the path and
/// what it is instead ("no such file", "not a regular file (a character device)"); for a
/// relative one, listing every place tried and what was there.
std::filesystem::path find_data_file(const std::string& name, const ComponentContext& context);

/// A data file that cannot be read; the message is `PATH: reason`.
class DataFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Why `path` cannot be read as a data file of at most `max_bytes`, or an empty string when
/// it can: "no such file", "not a regular file" (a directory), "not a regular file (a FIFO)"
/// (also a character or block device, a socket), "file is N bytes; the limit is M (16 MiB)",
/// "permission denied". Looks at the file's status only: it never opens it, so a FIFO
/// cannot block it.
std::string data_file_problem(const std::filesystem::path& path, std::uintmax_t max_bytes);

/// Reads the whole regular file at `path`, of at most `max_bytes`. Every file the runtime
/// and the in-tree plugins read goes through here, so that a FIFO, a device such as
/// /dev/zero, a directory or an oversized file is refused at once, naming it, instead of
/// blocking, reading forever or being reported missing. The file is opened without
/// blocking and checked on the open descriptor (no window between check and read); a file
/// that grows past the cap while it is read is refused too. Throws DataFileError
/// (`PATH: reason`, the reasons of data_file_problem()).
std::string read_data_file(const std::filesystem::path& path, std::uintmax_t max_bytes);

/// `bytes` as people read a limit: "16 MiB", "64 KiB", "100 bytes".
std::string byte_size_text(std::uintmax_t bytes);

}  // namespace rhr::sdk
