#pragma once
// Private to core: what a robot's command server keeps of skill transfer (seed §5.2–5.3):
// its subscription to the store's news of new versions, the versions it has heard of but
// not checked yet, and the version of each skill it last reproduced (what REJECT SKILL
// rejects).

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <utility>

#include "rhr/core/roles/command_server.hpp"

namespace rhr::core {

struct CommandServer::Teaching {
  Teaching(sdk::Store* graph_store, sdk::Version store_version, std::string robot_name);
  ~Teaching();
  Teaching(const Teaching&) = delete;
  Teaching& operator=(const Teaching&) = delete;

  sdk::Store* store;
  sdk::Version version;
  std::string robot;
  int subscription = 0;  // 0: not subscribed (yet)
  // Filled by the store's callback during poll_notifications(), emptied by tick_store().
  std::shared_ptr<std::deque<sdk::StoreEvent>> news =
      std::make_shared<std::deque<sdk::StoreEvent>>();
  std::map<std::pair<std::string, std::string>, std::int64_t> reproduced;
};

}  // namespace rhr::core
