#pragma once
// `rhr store ls | show | export | import | rm`: the shared knowledge store from the
// command line, against a store URL (sqlite:PATH, postgres://...).

#include <string>
#include <vector>

namespace rhr::apps {

/// Runs `rhr store ...` with the words after "store"; returns the exit code. The store
/// plugin is loaded by name through the runtime (--path directories first).
int run_store_command(const std::vector<std::string>& args);

/// Reads and checks the export file `file` as `rhr store import` does, writing nothing;
/// throws std::runtime_error naming the file (and the place in it). The fuzz target's
/// entry point.
void read_store_export(const std::string& file);

}  // namespace rhr::apps
