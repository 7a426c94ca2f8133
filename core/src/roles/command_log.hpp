#pragma once
// Private to core: the commands an operator's console sent and how the robot answered,
// for the run report. Command ids count the lines of a connection from 1 (docs/rcp.md).

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "rhr/core/runtime/run_report.hpp"

namespace rhr::core {

/// `CONNECT <profile> <user> ***` for a CONNECT with a password; any other line as it is.
std::string redact_password(const std::string& line);

class CommandLog {
 public:
  explicit CommandLog(std::string role) : role_(std::move(role)) {}

  void sent(const std::string& line, double t_s);
  /// Reads a line from the robot; `OK COMMAND <id> COMPLETED` and `KO COMMAND <id> ...`
  /// end the command with that id.
  void received(const std::string& line, double t_s);
  const std::vector<CommandRecord>& records() const { return records_; }

 private:
  std::string role_;
  std::vector<CommandRecord> records_;
  std::map<std::uint64_t, std::size_t> open_;  // command id -> index in records_
};

}  // namespace rhr::core
