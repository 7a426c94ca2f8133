// An operator that follows a script of RCP lines: the operator of tests, demos and
// unattended runs. It sends one line, waits for that command's final reply (COMPLETED or
// KO), then sends the next, and keeps a transcript of the whole session.
#include <cstdio>
#include <fstream>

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
    };
  }

  void configure(const sdk::ComponentContext& ctx, const sdk::Params& params) override {
    Console::configure(ctx, params);
    script_ = params.get_strings("script");
    for (const auto& line : script_) {
      if (line.empty() || line.find('\n') != std::string::npos) {
        throw std::invalid_argument("script lines must be non-empty single lines");
      }
    }
    wait_ = params.get_bool("wait_for_reply");
    timeout_s_ = params.get_double("reply_timeout_s");
    transcript_path_ = params.get_string("transcript");
  }

  void receive(const std::string& line, double t_s) override {
    record(t_s, "<", line);
    log().info("< {}", line);
    if (line.rfind("KO", 0) == 0) ++refused_;
    if (is_final(line)) waiting_ = false;
  }

  std::vector<std::string> outgoing(double t_s) override {
    if (waiting_ && t_s - sent_at_ > timeout_s_) {
      log().error("no final reply to '{}' within {} s; going on", script_[next_ - 1], timeout_s_);
      ++timeouts_;
      waiting_ = false;
    }
    if (waiting_ || next_ >= script_.size()) return {};
    std::vector<std::string> out;
    do {
      const std::string& line = script_[next_++];
      record(t_s, ">", line);
      log().info("> {}", line);
      out.push_back(line);
      sent_at_ = t_s;
      waiting_ = wait_;
    } while (!wait_ && next_ < script_.size());
    return out;
  }

  bool finished() const override { return next_ >= script_.size() && !waiting_; }

  void stop() noexcept override {
    log().info("session over: {} of {} lines sent, {} refused, {} timed out", next_, script_.size(),
               refused_, timeouts_);
    if (transcript_path_.empty()) return;
    std::ofstream out(transcript_path_);
    out << transcript_;
    if (!out) log().error("cannot write transcript to '{}'", transcript_path_);
  }

 private:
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
  bool wait_ = true;
  double timeout_s_ = 60;
  std::string transcript_path_;
  std::string transcript_;
  std::size_t next_ = 0;
  bool waiting_ = false;
  double sent_at_ = 0;
  std::size_t refused_ = 0;
  std::size_t timeouts_ = 0;
};

}  // namespace rhr::plugins

RHR_REGISTER_COMPONENT(rhr::plugins::ScriptedOperator, scripted_operator, RHR_PLUGIN_VERSION)
