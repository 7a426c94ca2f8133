#include "message_log.hpp"

#include <algorithm>

#include "command_log.hpp"

namespace rhr::core {

void MessageLog::add(const std::string& link, const std::string& from, const std::string& to,
                     const std::string& line, double sent_s, double arrived_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (records_.size() >= kMaxMessages) {
    ++dropped_;
    return;
  }
  records_.push_back({link, from, to, redact_password(line), sent_s, arrived_s});
}

std::vector<MessageRecord> MessageLog::records() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<MessageRecord> out = records_;
  std::stable_sort(out.begin(), out.end(), [](const MessageRecord& a, const MessageRecord& b) {
    return a.sent_s < b.sent_s;
  });
  return out;
}

std::uint64_t MessageLog::dropped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

}  // namespace rhr::core
