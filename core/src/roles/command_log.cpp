#include "command_log.hpp"

#include <cctype>
#include <sstream>

namespace rhr::core {
namespace {

bool keyword(const std::string& word, const char* upper) {
  std::size_t i = 0;
  for (; upper[i] != '\0'; ++i) {
    if (i >= word.size() ||
        std::toupper(static_cast<unsigned char>(word[i])) != static_cast<unsigned char>(upper[i]))
      return false;
  }
  return i == word.size();
}

}  // namespace

// A password never reaches a report: CONNECT <profile> <user> <password...>.
std::string redact_password(const std::string& line) {
  std::istringstream in(line);
  std::string verb, profile, user;
  in >> verb >> profile >> user;
  if (!keyword(verb, "CONNECT") || user.empty()) return line;
  std::string rest;
  in >> rest;
  return rest.empty() ? line : verb + " " + profile + " " + user + " ***";
}

void CommandLog::sent(const std::string& line, double t_s) {
  CommandRecord r;
  r.role = role_;
  r.id = records_.size() + 1;
  r.line = redact_password(line);
  r.sent_s = t_s;
  open_[r.id] = records_.size();
  records_.push_back(std::move(r));
}

void CommandLog::received(const std::string& line, double t_s) {
  std::istringstream in(line);
  std::string status, command, id_text;
  in >> status >> command >> id_text;
  const bool ok = status == "OK", ko = status == "KO";
  if ((!ok && !ko) || command != "COMMAND" || id_text.empty()) return;
  std::uint64_t id = 0;
  for (const char c : id_text) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return;
    id = id * 10 + static_cast<std::uint64_t>(c - '0');
  }
  const auto it = open_.find(id);
  if (it == open_.end()) return;
  std::string rest;
  std::getline(in, rest);
  if (ok && rest != " COMPLETED") return;  // QUEUED, STARTED: not final
  CommandRecord& r = records_[it->second];
  r.result = ok ? "COMPLETED" : "KO" + rest;
  r.done_s = t_s;
  open_.erase(it);
}

}  // namespace rhr::core
