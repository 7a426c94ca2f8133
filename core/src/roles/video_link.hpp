#pragma once
// Private to core: the messages of a video link (docs/rcp.md, "Video"). The operator asks
// for a rate and an encoding with one text message; the robot answers with one message per
// camera image: a text header, one line per detection, then the encoded image's bytes.
//
//   operator -> robot:  VIDEO <rate_hz> jpeg|png <quality>      or   VIDEO OFF
//   robot -> operator:  FRAME <seq> <camera> <encoding> <w> <h> <capture_s> <capture_unix_s>
//   <encode_s> <n>\n
//                       DETECTION <id|-> <colour|-> <x> <y> <w> <h> <dist_m> <bearing> <conf>\n
//                       ... (n lines), then the image bytes
//                       VIDEO ERROR <reason>                      (a request it refused)

#include <optional>
#include <string>

#include "rhr/sdk/console.hpp"

namespace rhr::core::video {

/// Highest rate an operator may ask for, frames per second per camera.
inline constexpr double kMaxRateHz = 60;
/// Largest message the robot accepts on a video link (a request is a few bytes).
inline constexpr std::size_t kMaxRequestBytes = 256;

/// "VIDEO 10 jpeg 80", or "VIDEO OFF" for nullopt.
std::string format_request(const std::optional<sdk::VideoSettings>& settings);
/// The settings of a request, nullopt for VIDEO OFF. Throws std::invalid_argument naming
/// the field and why (rate not in (0, 60], an unknown encoding, quality not in 1 … 100).
std::optional<sdk::VideoSettings> parse_request(const std::string& message);

std::string format_frame(const sdk::VideoFrame& frame);
/// Throws std::invalid_argument naming what is wrong (the header's field, a detection line,
/// an image of no bytes). `received_s` is left 0.
sdk::VideoFrame parse_frame(const std::string& message);

/// True for a robot's refusal ("VIDEO ERROR ..."); its reason in `reason`.
bool is_error(const std::string& message, std::string& reason);

}  // namespace rhr::core::video
