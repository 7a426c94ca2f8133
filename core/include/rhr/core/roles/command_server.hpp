#pragma once
/// @file
/// The robot's RCP command server (seed §2.1.1.3, Table 3.2) for one operator session:
/// gives every command an id, replies in order, tracks long commands through QUEUED,
/// STARTED and COMPLETED, and carries them out through the robot's components.
///
/// Lines are read and written with the SDK's codec (rhr/sdk/rcp.hpp, docs/rcp.md). This
/// version serves the connection, control, head-movement, STOP, positioning and
/// sensor-reading sub-protocols; every other command of Table 3.2 is refused with
/// `KO COMMAND <id> 502 ...` until the component that does it exists in the graph.

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rhr/sdk/locomotion.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/rcp.hpp"

namespace rhr::core {

/// Reply codes (the codec's table, sdk::rcp::code): the first digit says whether retrying
/// can help (4: later, 5: not as sent).
namespace rcp_code {
inline constexpr int kSyntax = sdk::rcp::code::kSyntax;              ///< not a command
inline constexpr int kUnavailable = sdk::rcp::code::kUnavailable;    ///< no component does it
inline constexpr int kBadArgument = sdk::rcp::code::kBadArgument;    ///< argument malformed
inline constexpr int kNotConnected = sdk::rcp::code::kNotConnected;  ///< CONNECT first
inline constexpr int kNoControl = sdk::rcp::code::kNoControl;        ///< CONTROL BEGIN first
inline constexpr int kBusy = sdk::rcp::code::kBusy;                  ///< pre-empted or busy
inline constexpr int kLineTooLong = sdk::rcp::code::kLineTooLong;    ///< line too long
}  // namespace rcp_code

/// Longest command line the server takes, bytes (without the newline); tighter than the
/// protocol's sdk::rcp::kMaxLine because commands are short and the robot is small.
inline constexpr std::size_t kMaxRcpLine = 1024;

class CommandServer {
 public:
  /// `send` delivers one reply line; `plant` must outlive the server; `locomotion` may be
  /// null.
  CommandServer(sdk::Plant& plant, sdk::Locomotion* locomotion,
                std::function<void(const std::string&)> send);

  /// Handles one received line at time `t_s`.
  void on_line(const std::string& line, double t_s);
  /// Advances running commands; call every control tick.
  void tick(double t_s);
  /// True once DISCONNECT was handled.
  bool disconnected() const { return disconnected_; }
  std::uint64_t commands_received() const { return next_id_ - 1; }

 private:
  struct Running {
    std::uint64_t id;
    std::vector<std::size_t> joints;
    std::vector<double> targets;
    bool started = false;
  };
  void reply(const sdk::rcp::Command& line);
  void ok(std::uint64_t id, sdk::rcp::Progress progress);
  void ko(std::uint64_t id, int code, const std::string& reason);
  void execute(std::uint64_t id, const sdk::rcp::Command& command);
  void cancel_all(const std::string& reason);
  void move(std::uint64_t id, const sdk::rcp::Move& move);
  void move_head(std::uint64_t id, const sdk::rcp::Move& move);
  void query_position(std::uint64_t id);
  void query_sensor(std::uint64_t id, std::vector<std::string> labels);

  sdk::Plant& plant_;
  sdk::Locomotion* locomotion_;
  std::function<void(const std::string&)> send_;
  std::uint64_t next_id_ = 1;
  bool connected_ = false;
  bool in_control_ = false;
  bool disconnected_ = false;
  std::deque<Running> queue_;  // head movements, executed one after another
};

}  // namespace rhr::core
