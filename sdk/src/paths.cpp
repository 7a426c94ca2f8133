#include "rhr/sdk/paths.hpp"

#include <cstdlib>

namespace rhr::sdk {

namespace fs = std::filesystem;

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
  std::error_code ec;
  fs::path p(name);
  if (name.empty()) throw std::runtime_error("no file named (empty path)");
  if (p.is_absolute()) {
    if (fs::is_regular_file(p, ec)) return p;
    throw std::runtime_error("file not found: " + name);
  }
  std::string tried;
  for (const auto& dir : data_search_path(context)) {
    fs::path candidate = dir / p;
    if (fs::is_regular_file(candidate, ec)) return candidate;
    tried += "\n  " + candidate.string();
  }
  throw std::runtime_error("cannot find '" + name + "'; tried:" + tried);
}

}  // namespace rhr::sdk
