#include "bridge.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <sstream>

#include "json.hpp"

namespace rhr::plugins::web {

namespace {

constexpr std::size_t kMaxLineBytes = 1024;  // the robot's own limit for a command

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> words(const std::string& line, std::size_t max = 6) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string w; out.size() < max && in >> w;) out.push_back(w);
  return out;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

// A strict decimal: what a person types in a number field, nothing else.
std::optional<double> decimal(const std::string& s) {
  if (s.empty() || s.size() > 40) return std::nullopt;
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != s.size()) return std::nullopt;
  return v;
}

// Commands that move the robot or change it: they need RCP control.
bool needs_control(const std::string& keyword) {
  static const char* const kinds[] = {"MOVE", "GOTO", "GRAB", "DROP", "USE", "SET", "DIRECT"};
  for (const char* k : kinds) {
    if (keyword == k) return true;
  }
  return false;
}

double epoch_ms_now() {
  using namespace std::chrono;
  return static_cast<double>(
             duration_cast<microseconds>(system_clock::now().time_since_epoch()).count()) /
         1000.0;
}

}  // namespace

Bridge::Bridge(BridgeOptions options, PageSink& sink, spdlog::logger& log)
    : options_(std::move(options)), sink_(sink), log_(log), video_(options_.video) {}

std::string Bridge::masked(const std::string& line) {
  const auto w = words(line, 3);
  if (w.size() < 3 || upper(w[0]) != "CONNECT") return line;
  // CONNECT <profile> <user> <password...>: everything after the user is the password.
  std::size_t at = 0;
  for (int i = 0; i < 3; ++i) {
    at = line.find_first_not_of(" \t", at);
    at = line.find_first_of(" \t", at);
  }
  if (at == std::string::npos) return line;
  return line.substr(0, at) + " ********";
}

std::string Bridge::hello() const {
  std::string keep_out = "[";
  for (const auto& k : options_.keep_out) {
    if (keep_out.size() > 1) keep_out += ",";
    keep_out +=
        "[" + json_number(k.x) + "," + json_number(k.y) + "," + json_number(k.radius_m) + "]";
  }
  keep_out += "]";
  JsonObject video;
  video.add("rate_hz", video_.rate_hz)
      .add("encoding", video_.encoding)
      .add("quality", video_.quality);
  return JsonObject()
      .add("t", "hello")
      .add("robot", rcp_address_)
      .add("video_link", video_address_)
      .raw("keep_out", keep_out)
      .raw("video", video.str())
      .add("drive_steps", options_.drive_steps)
      .add("step_m", options_.step_length_m)
      .str();
}

void Bridge::send_state(ClientId id) {
  sink_.send_text(id, JsonObject()
                          .add("t", "state")
                          .add("link", link_open_)
                          .add("video", video_open_)
                          .add("has_video", has_video_)
                          .add("logged_in", logged_in_ && owner_ == id)
                          .add("control", control_ && owner_ == id)
                          .add("user", owner_ == id ? user_ : std::string())
                          .add("busy", owner_ != 0 && owner_ != id)
                          .add("delay_s", delay_s_)
                          .add("robot", rcp_address_)
                          .add("video_link", video_address_)
                          .str());
}

void Bridge::note(ClientId id, const std::string& level, const std::string& text) {
  sink_.send_text(id, JsonObject().add("t", "note").add("level", level).add("text", text).str());
}

void Bridge::page_opened(ClientId id) {
  std::lock_guard<std::mutex> lock(mutex_);
  pages_.insert(id);
  sink_.send_text(id, hello());
  send_state(id);
  if (owner_ != 0)
    note(id, "warn", "another page holds this console's session; this one watches nothing");
}

void Bridge::page_closed(ClientId id) {
  std::lock_guard<std::mutex> lock(mutex_);
  pages_.erase(id);
  if (id != owner_) return;
  owner_ = 0;
  // A page that is gone cannot press STOP: its session ends with it.
  if (logged_in_) {
    if (control_) waiting_.push_back("STOP");
    waiting_.push_back("DISCONNECT");
    log_.info("the page closed: its session is ended (DISCONNECT)");
  }
}

void Bridge::page_binary(ClientId id) {
  std::lock_guard<std::mutex> lock(mutex_);
  note(id, "error", "the console takes text messages only; a binary message was ignored");
}

void Bridge::page_message(ClientId id, const std::string& text) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto space = text.find(' ');
  const std::string kind = text.substr(0, space);
  const std::string rest = space == std::string::npos ? "" : text.substr(space + 1);
  if (kind == "rcp") {
    rcp_from_page(id, rest);
  } else if (kind == "video") {
    video_from_page(id, rest);
  } else if (kind == "delay") {
    delay_from_page(id, rest);
  } else if (kind == "state") {
    send_state(id);
  } else {
    note(id, "error",
         "the console did not understand a message starting '" + text.substr(0, 40) +
             "' (it takes: rcp LINE, video RATE jpeg|png QUALITY, video off, delay SECONDS)");
  }
}

void Bridge::rcp_from_page(ClientId id, const std::string& raw) {
  const std::string line = trim(raw);
  if (line.empty()) {
    note(id, "error", "an empty command was not sent");
    return;
  }
  if (line.size() > kMaxLineBytes) {
    note(id, "error",
         "a command of " + std::to_string(line.size()) + " bytes was not sent: at most " +
             std::to_string(kMaxLineBytes));
    return;
  }
  for (const char c : line) {
    const auto u = static_cast<unsigned char>(c);
    if ((u < 0x20 && c != '\t') || u == 0x7f) {
      note(id, "error", "a command with a control character was not sent");
      return;
    }
  }
  const std::string keyword = upper(words(line, 1).front());
  if (keyword == "CONNECT") {
    if (owner_ != 0 && owner_ != id) {
      note(id, "error", "another page holds this console's session: close it first");
      return;
    }
    if (logged_in_) {
      note(id, "warn", "already connected as " + user_);
      return;
    }
    owner_ = id;
    const auto w = words(line, 3);
    user_ = w.size() >= 3 ? w[2] : w.size() == 2 ? w[1] : "";
  } else if (owner_ != id) {
    note(id, "error", "press Connect first: this page has no session with the robot");
    return;
  }
  if (needs_control(keyword) && !control_) {
    note(id, "error",
         "not sent: " + keyword +
             " needs control of the robot (press Take control); no command reaches the robot "
             "without RCP control");
    return;
  }
  if (waiting_.size() >= options_.max_waiting_lines) {
    note(id, "error",
         "not sent: " + std::to_string(waiting_.size()) + " lines are waiting already");
    return;
  }
  waiting_.push_back(line);
}

void Bridge::video_from_page(ClientId id, const std::string& args) {
  const auto w = words(args, 4);
  if (w.size() == 1 && w[0] == "off") {
    video_.rate_hz = 0;
    send_state(id);
    return;
  }
  const auto rate = w.size() == 3 ? decimal(w[0]) : std::nullopt;
  const auto quality = w.size() == 3 ? decimal(w[2]) : std::nullopt;
  if (!rate || !quality || !(*rate > 0 && *rate <= 30) || (w[1] != "jpeg" && w[1] != "png") ||
      !(*quality >= 1 && *quality <= 100) || *quality != std::floor(*quality)) {
    note(id, "error",
         "video settings refused: the rate is 0.1 … 30 frames/s, the encoding jpeg or png, the "
         "quality a whole number 1 … 100");
    return;
  }
  video_.rate_hz = *rate;
  video_.encoding = w[1];
  video_.quality = static_cast<int>(*quality);
  note(id, "info",
       "video: " + json_number(*rate) + " frames/s, " + w[1] +
           (w[1] == "jpeg" ? " quality " + std::to_string(video_.quality) : ""));
}

void Bridge::delay_from_page(ClientId id, const std::string& args) {
  if (owner_ != 0 && owner_ != id) {
    note(id, "error", "another page holds this console's session");
    return;
  }
  const auto v = decimal(trim(args));
  if (!v || !std::isfinite(*v) || *v < 0 || *v > 86400) {
    note(id, "error",
         "delay refused: '" + trim(args).substr(0, 40) +
             "' is not a one-way delay in seconds (a number from 0 to 86400)");
    return;
  }
  delay_request_ = *v;
}

void Bridge::log_line(const char* dir, const std::string& line, double t_s, long long id) {
  if (owner_ == 0) return;
  JsonObject o;
  o.add("t", "log").add("dir", dir).add("time_s", t_s).add("text", masked(line));
  if (id > 0) o.add("id", static_cast<double>(id));
  sink_.send_text(owner_, o.str());
}

std::vector<std::string> Bridge::outgoing(double t_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  now_s_ = t_s;
  graph_epoch_ms_ = epoch_ms_now() - t_s * 1000.0;
  std::vector<std::string> out(waiting_.begin(), waiting_.end());
  waiting_.clear();
  for (const auto& line : out) {
    const auto w = words(line, 2);
    const std::string k = upper(w[0]);
    const std::string k2 = w.size() > 1 ? upper(w[1]) : "";
    Sent what = Sent::Other;
    if (k == "CONNECT") what = Sent::Connect;
    if (k == "CONTROL" && k2 == "BEGIN") what = Sent::ControlBegin;
    if (k == "CONTROL" && k2 == "END") what = Sent::ControlEnd;
    if (k == "DISCONNECT") what = Sent::Disconnect;
    if (what != Sent::Other) sent_[next_id_] = what;
    const long long id = next_id_++;
    if (sent_.size() > 512) sent_.erase(sent_.begin());
    if (what == Sent::ControlEnd) control_ = false;  // nothing more is taken as controlled
    log_.info("> {}", masked(line));
    log_line(">", line, t_s, id);
  }
  return out;
}

void Bridge::receive(const std::string& line, double t_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  log_line("<", line, t_s, 0);
  const auto w = words(line, 6);
  if (w.size() < 3) return;
  const bool state_before[2] = {logged_in_, control_};
  if ((w[0] == "OK" || w[0] == "KO") && w[1] == "COMMAND") {
    const auto id = decimal(w[2]);
    if (!id) return;
    auto it = sent_.find(static_cast<long long>(*id));
    if (it == sent_.end()) return;
    const bool done = w[0] == "OK" && w.size() > 3 && w[3] == "COMPLETED";
    const bool failed = w[0] == "KO";
    switch (it->second) {
      case Sent::Connect:
        if (done) logged_in_ = true;
        if (failed) {
          logged_in_ = false;
          if (owner_ != 0) note(owner_, "error", "login refused: " + line.substr(0, 200));
        }
        break;
      case Sent::ControlBegin:
        if (done) control_ = true;
        break;
      case Sent::ControlEnd:
        if (done) control_ = false;
        break;
      case Sent::Disconnect:
        if (done) logged_in_ = control_ = false;
        break;
      case Sent::Other:
        break;
    }
    if (done || failed) sent_.erase(it);
  } else if (w[0] == "NOTIFY" && w[1] == "STATE" && w.size() >= 4 && w[2] == "CONTROL") {
    if (w[3] != user_) control_ = false;
  } else if (w[0] == "NOTIFY" && w[1] == "STATE" && w.size() >= 5 && w[2] == "SESSION" &&
             w[3] == "resumed") {
    if (const auto last = decimal(w[4])) next_id_ = static_cast<long long>(*last) + 1;
  }
  if (owner_ != 0 && (state_before[0] != logged_in_ || state_before[1] != control_)) {
    send_state(owner_);
  }
}

void Bridge::receive_frame(const sdk::VideoFrame& f) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (owner_ == 0 || !logged_in_) return;
  std::string dets = "[";
  for (const auto& d : f.detections) {
    if (dets.size() > 1) dets += ",";
    dets += JsonObject()
                .add("id", d.object_id)
                .add("colour", d.colour)
                .add("x", d.x)
                .add("y", d.y)
                .add("w", d.width)
                .add("h", d.height)
                .add("distance_m", d.distance_m)
                .add("bearing_rad", d.bearing_rad)
                .add("confidence", d.confidence)
                .str();
  }
  dets += "]";
  const std::string header = JsonObject()
                                 .add("camera", f.camera)
                                 .add("encoding", f.encoding)
                                 .add("width", f.width)
                                 .add("height", f.height)
                                 .add("sequence", static_cast<double>(f.sequence))
                                 .add("capture_s", f.capture_s)
                                 .add("received_s", f.received_s)
                                 .add("encode_s", f.encode_s)
                                 .add("capture_unix_ms", f.capture_unix_s * 1000.0)
                                 .add("graph_epoch_ms", graph_epoch_ms_)
                                 .raw("detections", dets)
                                 .str();
  // [header length, 4 bytes big-endian][header JSON][image]
  auto msg = std::make_shared<std::string>();
  msg->reserve(4 + header.size() + f.data.size());
  const auto n = static_cast<std::uint32_t>(header.size());
  for (int shift = 24; shift >= 0; shift -= 8)
    msg->push_back(static_cast<char>((n >> shift) & 0xff));
  *msg += header;
  *msg += f.data;
  sink_.send_frame(owner_, f.camera, std::move(msg));
}

std::optional<sdk::VideoSettings> Bridge::video_settings() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (owner_ == 0 || !logged_in_ || video_.rate_hz <= 0) return std::nullopt;
  return video_;
}

void Bridge::link_changed(const sdk::LinkState& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  const bool was_open = link_open_;
  link_open_ = s.rcp_open;
  video_open_ = s.video_open;
  has_video_ = s.has_video;
  delay_s_ = s.one_way_delay_s;
  rcp_address_ = s.rcp_address;
  video_address_ = s.video_address;
  if (!link_open_ || (s.detail == "connected" && !was_open)) {
    if (logged_in_ && !link_open_) log_.warn("the link to the robot closed: {}", s.detail);
    logged_in_ = control_ = false;
    sent_.clear();
    next_id_ = 1;
  }
  for (ClientId id : pages_) {
    send_state(id);
    if (!s.detail.empty() && s.detail != "connected") {
      note(id, s.detail.rfind("delay set", 0) == 0 ? "info" : "warn", s.detail);
    }
  }
}

std::optional<double> Bridge::take_delay_request() {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::exchange(delay_request_, std::nullopt);
}

}  // namespace rhr::plugins::web
