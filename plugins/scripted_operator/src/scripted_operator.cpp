// An operator that follows a script of RCP lines: the operator of tests, demos and
// unattended runs such as the Moon mission. It sends one line, waits for that command's
// final reply (COMPLETED or KO), then sends the next, and keeps a transcript of the whole
// session. Steps that start with '@' are the script's own: wait for a notification, pause,
// or give one step a time-out of its own (README.md, "Script steps").
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <stdexcept>

#include "rhr/sdk/console.hpp"
#include "rhr/sdk/plugin.hpp"

#include <spdlog/spdlog.h>

namespace rhr::plugins {

class ScriptedOperator : public sdk::Console {
 public:
  static std::vector<sdk::ParamSpec> parameters() {
    return {
        sdk::ParamSpec::texts("script", {}).describe("RCP lines to send, in order"),
        sdk::ParamSpec::boolean("wait_for_reply", true)
            .describe("send the next line only after the previous command's final reply"),
        sdk::ParamSpec::real("reply_timeout_s", 60)
            .range(0.001, 1e7)
            .in("s")
            .describe("give up waiting for a final reply after this long (clock time)"),
        sdk::ParamSpec::text("transcript", "")
            .describe("file to write the session transcript to at stop; empty: none"),
        sdk::ParamSpec::texts("strategies", {})
            .describe("how to answer SELECT STRATEGY: the first offered strategy that this list "
                      "names, else the first offered; [none]: never answer"),
        sdk::ParamSpec::boolean("stop_on_failure", false)
            .describe("end the script at the first refused step (a KO or a time-out)"),
    };
  }

  void configure(const sdk::ComponentContext& ctx, const sdk::Params& params) override {
    Console::configure(ctx, params);
    script_ = params.get_strings("script");
    wait_ = params.get_bool("wait_for_reply");
    timeout_s_ = params.get_double("reply_timeout_s");
    steps_.clear();
    for (std::size_t i = 0; i < script_.size(); ++i) steps_.push_back(parse_step(script_[i], i));
    transcript_path_ = params.get_string("transcript");
    strategies_ = params.get_strings("strategies");
    stop_on_failure_ = params.get_bool("stop_on_failure");
  }

  void receive(const std::string& line, double t_s) override {
    record(t_s, "<", line);
    log().info("< {}", line);
    heard_.push_back(line);
    if (line.rfind("SELECT STRATEGY FOR ", 0) == 0) {
      answer_strategy(line);
      return;
    }
    if (!waiting_ || current_ == nullptr || current_->kind != Step::Line) return;
    // The first reply with an id after a line is sent names that line's command; later
    // replies of other commands (the answer to a strategy offer) do not end the wait.
    const std::optional<long> id = reply_id(line);
    if (!current_id_) current_id_ = id;
    if (!is_final(line)) return;
    if (id && current_id_ && *id != *current_id_) {
      if (line.rfind("KO", 0) == 0) log().error("command {} was refused: {}", *id, line);
      return;
    }
    waiting_ = false;
    if (line.rfind("KO", 0) == 0) fail("'" + current_->text + "' was refused: " + line);
  }

  std::vector<std::string> outgoing(double t_s) override {
    std::vector<std::string> out;
    out.swap(answers_);
    for (const auto& a : out) {
      record(t_s, ">", a);
      log().info("> {}", a);
    }
    while (!aborted_) {
      if (waiting_) {
        if (current_->kind == Step::Wait && heard_since_step(current_->text)) {
          log().info("heard '{}'", current_->text);
          waiting_ = false;
        } else if (current_->kind == Step::Sleep && t_s - step_start_ >= current_->seconds) {
          waiting_ = false;
        } else if (current_->kind != Step::Sleep && t_s - step_start_ > current_->seconds) {
          ++timeouts_;
          const std::string what = current_->kind == Step::Wait
                                       ? "no '" + current_->text + "'"
                                       : "no final reply to '" + current_->text + "'";
          log().error("{} within {} s{}", what, current_->seconds,
                      stop_on_failure_ ? "" : "; going on");
          waiting_ = false;
          if (stop_on_failure_) fail(what + " within " + format_seconds(current_->seconds) + " s");
          if (aborted_) break;
        } else {
          break;
        }
      }
      if (next_ >= steps_.size()) break;
      current_ = &steps_[next_++];
      step_start_ = t_s;
      if (current_->kind == Step::Line) {
        heard_.clear();
        current_id_.reset();
        record(t_s, ">", current_->text);
        log().info("> {}", current_->text);
        out.push_back(current_->text);
        waiting_ = wait_;
      } else {
        waiting_ = true;
      }
    }
    return out;
  }

  bool finished() const override {
    return aborted_ || (next_ >= steps_.size() && !waiting_ && answers_.empty());
  }

  void stop() noexcept override {
    log().info("session over: {} of {} lines sent, {} refused, {} timed out{}", next_,
               steps_.size(), refused_, timeouts_, aborted_ ? ", script ended early" : "");
    if (transcript_path_.empty()) return;
    std::ofstream out(transcript_path_);
    out << transcript_;
    if (!out) log().error("cannot write transcript to '{}'", transcript_path_);
  }

 private:
  struct Step {
    enum Kind { Line, Wait, Sleep } kind = Line;
    std::string text;    // the RCP line, or the start of the line to wait for
    double seconds = 0;  // the time-out (Line, Wait) or the pause (Sleep)
  };

  // `@within S STEP`, `@wait TEXT`, `@sleep S`, or an RCP line; `where` is its index.
  Step parse_step(const std::string& entry, std::size_t where) const {
    const std::string at = "script[" + std::to_string(where) + "] '" + entry + "': ";
    if (entry.empty() || entry.find_first_of("\r\n") != std::string::npos) {
      throw std::invalid_argument(at + "script lines must be non-empty single lines");
    }
    Step step;
    step.seconds = timeout_s_;
    std::string rest = entry;
    if (word(rest) == "@within") {
      rest.erase(0, 7);
      step.seconds = seconds_of(take_word(rest), at, "@within");
      if (rest.empty()) throw std::invalid_argument(at + "@within needs a step after its time");
    }
    const std::string head = word(rest);
    if (head == "@wait") {
      step.kind = Step::Wait;
      step.text = trim(rest.substr(5));
      if (step.text.empty()) throw std::invalid_argument(at + "@wait needs the line to wait for");
    } else if (head == "@sleep") {
      if (entry.rfind("@within", 0) == 0) {
        throw std::invalid_argument(at + "@sleep takes no time-out");
      }
      step.kind = Step::Sleep;
      rest.erase(0, 6);
      step.seconds = seconds_of(take_word(rest), at, "@sleep");
      if (!rest.empty()) throw std::invalid_argument(at + "@sleep takes one time");
    } else if (!head.empty() && head[0] == '@') {
      throw std::invalid_argument(at + "unknown step '" + head +
                                  "' (the script's own steps are @wait, @sleep and @within)");
    } else {
      step.text = trim(rest);
    }
    return step;
  }

  static std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(' ');
    if (b == std::string::npos) return {};
    return s.substr(b, s.find_last_not_of(' ') - b + 1);
  }
  static std::string word(const std::string& s) {
    const std::string t = trim(s);
    return t.substr(0, t.find(' '));
  }
  static std::string take_word(std::string& s) {
    s = trim(s);
    const auto e = s.find(' ');
    std::string w = s.substr(0, e);
    s = e == std::string::npos ? std::string() : trim(s.substr(e));
    return w;
  }
  static double seconds_of(const std::string& w, const std::string& at, const char* what) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(w.c_str(), &end);
    if (w.empty() || end != w.c_str() + w.size() || errno != 0 || !std::isfinite(v) || v < 0 ||
        v > 1e7) {
      throw std::invalid_argument(at + what + " needs a time in seconds from 0 to 1e7, not '" + w +
                                  "'");
    }
    return v;
  }
  static std::string format_seconds(double s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", s);
    return buf;
  }

  bool heard_since_step(const std::string& start) const {
    for (const auto& l : heard_) {
      if (l.rfind(start, 0) == 0) return true;
    }
    return false;
  }

  // SELECT STRATEGY FOR <id> [a, b, ...] → USE STRATEGY FOR <id> <choice>.
  void answer_strategy(const std::string& line) {
    if (strategies_.size() == 1 && strategies_[0] == "none") return;
    const std::string rest = line.substr(20);
    const auto open = rest.find('[');
    const auto close = rest.rfind(']');
    const std::string id = trim(rest.substr(0, open == std::string::npos ? rest.size() : open));
    if (id.empty() || open == std::string::npos || close == std::string::npos || close < open) {
      log().error("cannot read the offer '{}'; not answered", line);
      return;
    }
    std::vector<std::string> offered;
    std::string list = rest.substr(open + 1, close - open - 1);
    std::size_t from = 0;
    while (from <= list.size()) {
      const auto comma = list.find(',', from);
      const std::string name =
          trim(list.substr(from, comma == std::string::npos ? std::string::npos : comma - from));
      if (!name.empty()) offered.push_back(name);
      if (comma == std::string::npos) break;
      from = comma + 1;
    }
    if (offered.empty()) {
      log().error("the offer '{}' names no strategy; not answered", line);
      return;
    }
    std::optional<std::string> choice;
    for (const auto& want : strategies_) {
      for (const auto& o : offered) {
        if (o == want && !choice) choice = o;
      }
    }
    if (!choice) {
      if (!strategies_.empty()) {
        log().warn("none of the preferred strategies is offered in '{}'; taking '{}'", line,
                   offered.front());
      }
      choice = offered.front();
    }
    answers_.push_back("USE STRATEGY FOR " + id + " " + *choice);
  }

  void fail(const std::string& why) {
    ++refused_;
    if (!stop_on_failure_) return;
    log().error("script ended at step {}: {}", next_, why);
    aborted_ = true;
  }

  // The id of `OK COMMAND <id> ...` or `KO COMMAND <id> ...`.
  static std::optional<long> reply_id(const std::string& line) {
    std::size_t at = 0;
    if (line.rfind("OK COMMAND ", 0) == 0 || line.rfind("KO COMMAND ", 0) == 0) at = 11;
    if (at == 0 || at >= line.size() || line[at] < '0' || line[at] > '9') return std::nullopt;
    char* end = nullptr;
    errno = 0;
    const long id = std::strtol(line.c_str() + at, &end, 10);
    if (errno != 0 || (*end != ' ' && *end != '\0')) return std::nullopt;
    return id;
  }

  // The reply that ends a command: OK COMMAND <id> COMPLETED, or any KO.
  static bool is_final(const std::string& line) {
    if (line.rfind("KO", 0) == 0) return true;
    const std::string completed = " COMPLETED";
    return line.rfind("OK COMMAND ", 0) == 0 && line.size() >= completed.size() &&
           line.compare(line.size() - completed.size(), completed.size(), completed) == 0;
  }

  void record(double t_s, const char* dir, const std::string& line) {
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "%10.3f ", t_s);
    transcript_ += stamp;
    transcript_ += dir;
    transcript_ += ' ';
    transcript_ += line;
    transcript_ += '\n';
  }

  std::vector<std::string> script_;
  std::vector<Step> steps_;
  const Step* current_ = nullptr;
  double step_start_ = 0;
  std::vector<std::string> heard_;    // lines received since the current step began
  std::vector<std::string> answers_;  // strategy choices to send
  std::vector<std::string> strategies_;
  std::optional<long> current_id_;  // the command id of the line being waited on
  bool stop_on_failure_ = false;
  bool aborted_ = false;
  bool wait_ = true;
  double timeout_s_ = 60;
  std::string transcript_path_;
  std::string transcript_;
  std::size_t next_ = 0;
  bool waiting_ = false;
  std::size_t refused_ = 0;
  std::size_t timeouts_ = 0;
};

}  // namespace rhr::plugins

RHR_REGISTER_COMPONENT(rhr::plugins::ScriptedOperator, scripted_operator, RHR_PLUGIN_VERSION)
