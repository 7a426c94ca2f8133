#include "rhr/sdk/paths.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace rhr::sdk {

namespace fs = std::filesystem;

namespace {

// What a file that is not a regular one is, as a reason.
std::string not_regular(mode_t mode) {
  if (S_ISDIR(mode)) return "not a regular file";
  const char* what = S_ISFIFO(mode)   ? "a FIFO"
                     : S_ISCHR(mode)  ? "a character device"
                     : S_ISBLK(mode)  ? "a block device"
                     : S_ISSOCK(mode) ? "a socket"
                                      : "not a file";
  return std::string("not a regular file (") + what + ")";
}

std::string too_large(std::uintmax_t size, std::uintmax_t max_bytes) {
  return "file is " + std::to_string(size) + " bytes; the limit is " + std::to_string(max_bytes) +
         " (" + byte_size_text(max_bytes) + ")";
}

std::string errno_reason(int err) {
  if (err == ENOENT || err == ENOTDIR) return "no such file";
  if (err == EACCES || err == EPERM) return "permission denied";
  return std::string("cannot open: ") + std::strerror(err);
}

}  // namespace

std::string byte_size_text(std::uintmax_t bytes) {
  constexpr std::uintmax_t kib = 1024, mib = kib * 1024, gib = mib * 1024;
  if (bytes >= gib && bytes % gib == 0) return std::to_string(bytes / gib) + " GiB";
  if (bytes >= mib && bytes % mib == 0) return std::to_string(bytes / mib) + " MiB";
  if (bytes >= kib && bytes % kib == 0) return std::to_string(bytes / kib) + " KiB";
  return std::to_string(bytes) + " bytes";
}

std::string data_file_problem(const fs::path& path, std::uintmax_t max_bytes) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return errno_reason(errno);
  if (!S_ISREG(st.st_mode)) return not_regular(st.st_mode);
  const auto size = static_cast<std::uintmax_t>(st.st_size);
  if (size > max_bytes) return too_large(size, max_bytes);
  if (::access(path.c_str(), R_OK) != 0) return errno_reason(errno);
  return {};
}

std::string read_data_file(const fs::path& path, std::uintmax_t max_bytes) {
  const auto fail = [&](const std::string& why) {
    throw DataFileError(path.string() + ": " + why);
  };
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) fail(errno_reason(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) fail(std::string("cannot read: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) fail(not_regular(st.st_mode));
  const auto size = static_cast<std::uintmax_t>(st.st_size);
  if (size > max_bytes) fail(too_large(size, max_bytes));
  // Read to the end, not to the size seen: a file that grew past the cap is refused, and
  // files that report no size (/proc) are read too.
  std::string out(static_cast<std::size_t>(size) + 1, '\0');
  std::size_t got = 0;
  for (;;) {
    if (got > max_bytes) {
      fail("file grew beyond " + byte_size_text(max_bytes) + " while being read");
    }
    if (got == out.size()) out.resize(out.size() + std::max<std::size_t>(4096, out.size() / 2));
    const ssize_t n = ::read(fd, &out[got], out.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(std::string("read error: ") + std::strerror(errno));
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  out.resize(got);
  return out;
}

std::vector<fs::path> data_search_path(const ComponentContext& context) {
  std::vector<fs::path> dirs;
  if (!context.base_dir.empty()) dirs.push_back(context.base_dir);
  if (const char* env = std::getenv("RHR_MODEL_PATH")) {
    std::string list = env;
    std::size_t start = 0;
    while (start <= list.size()) {
      std::size_t end = list.find(':', start);
      if (end == std::string::npos) end = list.size();
      if (end > start) dirs.emplace_back(list.substr(start, end - start));
      start = end + 1;
    }
  }
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path share = (exe.parent_path().parent_path() / "share" / "rhr").lexically_normal();
    dirs.push_back(share / "models");
    dirs.push_back(share);  // config/colours.yaml and other shipped data
  }
  return dirs;
}

fs::path find_data_file(const std::string& name, const ComponentContext& context) {
  if (name.empty()) throw std::runtime_error("no file named (empty path)");
  // Only what the file is matters here, not its size: the reader applies its own cap.
  const auto problem = [](const fs::path& p) {
    return data_file_problem(p, static_cast<std::uintmax_t>(-1));
  };
  fs::path p(name);
  if (p.is_absolute()) {
    const std::string why = problem(p);
    if (why.empty()) return p;
    throw std::runtime_error(name + ": " + why);
  }
  std::string tried;
  for (const auto& dir : data_search_path(context)) {
    fs::path candidate = dir / p;
    const std::string why = problem(candidate);
    if (why.empty()) return candidate;
    tried += "\n  " + candidate.string() + (why == "no such file" ? "" : " (" + why + ")");
  }
  throw std::runtime_error("cannot find '" + name + "'; tried:" + tried);
}

}  // namespace rhr::sdk
