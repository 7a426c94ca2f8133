#pragma once
/// @file
/// How a robot serves RCP, as its graph says (`serves: { rcp: LINK, limits: {...},
/// runtime: {...} }`): the limits that keep a flood of connections or logins from locking
/// operators out, and the values and bounds of the runtime parameters an operator may SET.
/// docs/rcp.md ("Limits") lists each with its default and what happens when it is hit.

#include <cstddef>

namespace rhr::core {

/// A runtime parameter (docs/rcp.md, "Runtime parameters"): its value when the robot
/// starts and the bounds an operator's SET must stay within. The graph (the robot's owner)
/// sets all three; the protocol's own range (kHeadSpeedRange, ...) contains them.
struct RuntimeParam {
  double value = 0;
  double min = 0;
  double max = 0;
};

/// The widest range of each runtime parameter, whatever a graph says.
struct ParamRange {
  double lo, hi;
};
inline constexpr ParamRange kHeadSpeedRange{0, 360};           ///< degrees/s; 0: the joints' limits
inline constexpr ParamRange kWatchdogRange{0.001, 86400};      ///< s
inline constexpr ParamRange kLoginTimeoutRange{0.001, 86400};  ///< s

struct RcpServing {
  // ---- connections ----
  /// Connections served at once; a further one first makes room by closing the oldest
  /// connection that has not logged in (and whose password is not being checked), else it
  /// is refused with `KO 421 the server is full`.
  std::size_t max_sessions = 256;
  /// Slots observers may not fill: kept for operators. Graph default: max_sessions / 16.
  std::size_t reserved_sessions = 16;
  /// Connections from one source (its address without the port). Graph default:
  /// min(16, max_sessions).
  std::size_t sessions_per_source = 16;
  /// Connections that have not logged in; beyond, the oldest of them is closed (as when
  /// the server is full). Graph default: max_sessions / 4, at least 1.
  std::size_t pending_sessions = 64;
  /// A logged-in session that holds no control and sends no line for this long is closed;
  /// 0: never.
  double idle_timeout_s = 600;

  // ---- logins ----
  /// CONNECTs whose password is being checked (or waits for the one checker).
  std::size_t pending_logins = 16;
  /// Of them, from one source. Graph default: min(2, pending_logins).
  std::size_t logins_per_source = 2;
  /// Lines a session sends while its login is checked that wait to be answered in order;
  /// each line beyond gets `KO COMMAND <id> 421` in its turn.
  std::size_t held_lines = 64;
  /// Failed logins (of one source, or for one user name) before backoff starts.
  std::size_t login_failures = 3;
  /// The first backoff; each further failure doubles it, up to backoff_max_s. 0: no backoff.
  double backoff_s = 1;
  double backoff_max_s = 60;

  // ---- runtime parameters (SET within [min, max]) ----
  /// head_speed, degrees/s; 0 (the joints' own limits) only while max is 360, the top.
  RuntimeParam head_speed{0, 0, 360};
  RuntimeParam watchdog_s{0.5, 0.001, 5};
  RuntimeParam login_timeout_s{30, 0.001, 300};
};

}  // namespace rhr::core
