#pragma once
// Private to core: every line on the run's links, for the run report's sequence of
// messages. Hosts on any thread add to it; the runtime takes the records at the end.

#include <mutex>
#include <string>
#include <vector>

#include "rhr/core/runtime/run_report.hpp"

namespace rhr::core {

class MessageLog {
 public:
  /// Keeps the line (its password redacted) unless kMaxMessages are kept already.
  void add(const std::string& link, const std::string& from, const std::string& to,
           const std::string& line, double sent_s, double arrived_s);
  /// The records ordered by the time they were sent, and how many were not kept.
  std::vector<MessageRecord> records() const;
  std::uint64_t dropped() const;

 private:
  mutable std::mutex mutex_;
  std::vector<MessageRecord> records_;
  std::uint64_t dropped_ = 0;
};

}  // namespace rhr::core
