#pragma once
// The page's files (www/), compiled into the plugin so that it needs no file at run time.

#include <vector>

#include "web_server.hpp"

namespace rhr::plugins::web {

/// index.html at "/" (and "/index.html"), app.js, style.css.
std::vector<Asset> page_assets();

}  // namespace rhr::plugins::web
