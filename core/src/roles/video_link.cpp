#include "video_link.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace rhr::core::video {

namespace {

// A token of the header: no blanks or line breaks, never empty.
std::string token(const std::string& s) {
  if (s.empty()) return "-";
  std::string out = s;
  for (char& c : out) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') c = '_';
  }
  return out;
}

std::string untoken(const std::string& s) { return s == "-" ? std::string() : s; }

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::isfinite(v) ? v : 0.0);
  return buf;
}

double number(std::istringstream& in, const char* field) {
  std::string w;
  if (!(in >> w)) throw std::invalid_argument(std::string("missing ") + field);
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(w, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != w.size() || !std::isfinite(v)) {
    throw std::invalid_argument(std::string(field) + " '" + w.substr(0, 40) + "' is not a number");
  }
  return v;
}

int whole(std::istringstream& in, const char* field, double lo, double hi) {
  const double v = number(in, field);
  if (v != std::floor(v) || v < lo || v > hi) {
    throw std::invalid_argument(std::string(field) + " must be a whole number in [" + fixed(lo, 0) +
                                ", " + fixed(hi, 0) + "]");
  }
  return static_cast<int>(v);
}

}  // namespace

std::string format_request(const std::optional<sdk::VideoSettings>& settings) {
  if (!settings) return "VIDEO OFF";
  return "VIDEO " + fixed(settings->rate_hz, 3) + " " + settings->encoding + " " +
         std::to_string(settings->quality);
}

std::optional<sdk::VideoSettings> parse_request(const std::string& message) {
  if (message.size() > kMaxRequestBytes) {
    throw std::invalid_argument("a video request holds at most " +
                                std::to_string(kMaxRequestBytes) + " bytes");
  }
  std::istringstream in(message);
  std::string word;
  if (!(in >> word) || word != "VIDEO") {
    throw std::invalid_argument("expected 'VIDEO <rate_hz> jpeg|png <quality>' or 'VIDEO OFF'");
  }
  std::string rest;
  std::getline(in, rest);
  if (rest.find_first_not_of(' ') != std::string::npos &&
      rest.substr(rest.find_first_not_of(' ')) == "OFF") {
    return std::nullopt;
  }
  std::istringstream args(rest);
  sdk::VideoSettings s;
  s.rate_hz = number(args, "rate_hz");
  if (!(s.rate_hz > 0 && s.rate_hz <= kMaxRateHz)) {
    throw std::invalid_argument("rate_hz must be in (0, " + fixed(kMaxRateHz, 0) + "]");
  }
  if (!(args >> s.encoding) || (s.encoding != "jpeg" && s.encoding != "png")) {
    throw std::invalid_argument("encoding must be jpeg or png");
  }
  s.quality = whole(args, "quality", 1, 100);
  if (args >> word) throw std::invalid_argument("unexpected '" + word.substr(0, 40) + "'");
  return s;
}

std::string format_frame(const sdk::VideoFrame& f) {
  std::string out = "FRAME " + std::to_string(f.sequence) + " " + token(f.camera) + " " +
                    token(f.encoding) + " " + std::to_string(f.width) + " " +
                    std::to_string(f.height) + " " + fixed(f.capture_s, 6) + " " +
                    fixed(f.capture_unix_s, 6) + " " + fixed(f.encode_s, 6) + " " +
                    std::to_string(f.detections.size()) + "\n";
  for (const auto& d : f.detections) {
    out += "DETECTION " + token(d.object_id) + " " + token(d.colour) + " " + std::to_string(d.x) +
           " " + std::to_string(d.y) + " " + std::to_string(d.width) + " " +
           std::to_string(d.height) + " " + fixed(d.distance_m, 4) + " " + fixed(d.bearing_rad, 5) +
           " " + fixed(d.confidence, 3) + "\n";
  }
  out += f.data;
  return out;
}

sdk::VideoFrame parse_frame(const std::string& message) {
  std::size_t at = message.find('\n');
  if (at == std::string::npos || at > 512) throw std::invalid_argument("no frame header line");
  std::istringstream head(message.substr(0, at));
  std::string word;
  if (!(head >> word) || word != "FRAME") throw std::invalid_argument("not a FRAME message");
  sdk::VideoFrame f;
  const double seq = number(head, "sequence");
  if (seq < 0 || seq != std::floor(seq)) throw std::invalid_argument("bad sequence");
  f.sequence = static_cast<std::uint64_t>(seq);
  if (!(head >> f.camera >> f.encoding)) throw std::invalid_argument("missing camera or encoding");
  f.width = whole(head, "width", 1, 16384);
  f.height = whole(head, "height", 1, 16384);
  f.capture_s = number(head, "capture_s");
  f.capture_unix_s = number(head, "capture_unix_s");
  f.encode_s = number(head, "encode_s");
  const int n = whole(head, "detections", 0, 1024);
  std::size_t pos = at + 1;
  for (int i = 0; i < n; ++i) {
    const std::size_t end = message.find('\n', pos);
    if (end == std::string::npos || end - pos > 512) {
      throw std::invalid_argument("detection " + std::to_string(i + 1) + " of " +
                                  std::to_string(n) + " is missing");
    }
    std::istringstream line(message.substr(pos, end - pos));
    sdk::FrameDetection d;
    if (!(line >> word) || word != "DETECTION" || !(line >> d.object_id >> d.colour)) {
      throw std::invalid_argument("detection " + std::to_string(i + 1) + " is malformed");
    }
    d.object_id = untoken(d.object_id);
    d.colour = untoken(d.colour);
    d.x = whole(line, "detection x", -16384, 16384);
    d.y = whole(line, "detection y", -16384, 16384);
    d.width = whole(line, "detection width", 0, 16384);
    d.height = whole(line, "detection height", 0, 16384);
    d.distance_m = number(line, "detection distance");
    d.bearing_rad = number(line, "detection bearing");
    d.confidence = number(line, "detection confidence");
    f.detections.push_back(std::move(d));
    pos = end + 1;
  }
  f.data = message.substr(pos);
  if (f.data.empty()) throw std::invalid_argument("the frame has no image bytes");
  return f;
}

bool is_error(const std::string& message, std::string& reason) {
  static const std::string prefix = "VIDEO ERROR ";
  if (message.rfind(prefix, 0) != 0) return false;
  reason = message.substr(prefix.size(), 512);
  return true;
}

}  // namespace rhr::core::video
