// The run report as one self-contained page: figures, a sequence diagram of the messages
// between the roles (the shape of the seed's Figure 6.13: one lane per role, time down the
// page, each arrow slanted by its link's delay), each robot's path, and the commands.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "rhr/core/runtime/run_report.hpp"

namespace rhr::core {
namespace {

// Every text from a run (command lines, robot replies, names) is shown as text.
std::string esc(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "–";
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string base64(const std::string& bytes) {
  static const char* const abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16 |
                       static_cast<unsigned char>(bytes[i + 1]) << 8 |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += abc[v >> 18 & 63];
    out += abc[v >> 12 & 63];
    out += abc[v >> 6 & 63];
    out += abc[v & 63];
  }
  if (i < bytes.size()) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += abc[v >> 18 & 63];
    out += abc[v >> 12 & 63];
    out += i + 1 < bytes.size() ? abc[v >> 6 & 63] : '=';
    out += '=';
  }
  return out;
}

// The most messages the diagram draws; the JSON report has them all.
constexpr std::size_t kDrawnMessages = 400;
constexpr double kRow = 18;  // px per event row
constexpr double kLaneGap = 260;
constexpr double kTop = 40, kLeft = 90;

// Commands and data lines are told apart by who sends them: a robot's POSITION or SENSOR
// line is an answer, not a command.
const char* colour_of(const MessageRecord& m, const std::string& first_sender) {
  const std::string& line = m.line;
  if (line.rfind("KO", 0) == 0) return "#c62828";
  if (line.rfind("OK", 0) == 0) return "#2e7d32";
  if (line.rfind("NOTIFY", 0) == 0 || line.rfind("SELECT", 0) == 0) return "#ef6c00";
  return m.from == first_sender ? "#1565c0" : "#6a1b9a";
}

std::string sequence_svg(const RunReport& r) {
  const std::size_t n = std::min(r.messages.size(), kDrawnMessages);
  if (n == 0) return "<p>No messages were recorded on the links.</p>\n";
  // Lanes: operators (the senders of the first lines) on the left, in order of appearance.
  std::vector<std::string> lanes;
  auto lane_of = [&](const std::string& role) {
    auto it = std::find(lanes.begin(), lanes.end(), role);
    if (it != lanes.end()) return static_cast<std::size_t>(it - lanes.begin());
    lanes.push_back(role);
    return lanes.size() - 1;
  };
  for (std::size_t i = 0; i < n; ++i) {
    lane_of(r.messages[i].from);
    lane_of(r.messages[i].to);
  }
  // Rows: one per event (a line sent, a line arriving), in time order, so that lines of
  // one instant do not overlap; a line without delay arrives on the row it leaves.
  struct Event {
    double t;
    int arrival;  // 0: sent, 1: arrived
    std::size_t message;
  };
  std::vector<Event> events;
  for (std::size_t i = 0; i < n; ++i) {
    events.push_back({r.messages[i].sent_s, 0, i});
    if (r.messages[i].arrived_s > r.messages[i].sent_s) {
      events.push_back({r.messages[i].arrived_s, 1, i});
    }
  }
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) {
    return a.t < b.t || (a.t == b.t && a.arrival > b.arrival);
  });
  std::vector<std::size_t> sent_row(n), arrived_row(n);
  // A message's send comes before its arrival, which then moves its arrival row down.
  for (std::size_t k = 0; k < events.size(); ++k) {
    const std::size_t m = events[k].message;
    arrived_row[m] = k;
    if (!events[k].arrival) sent_row[m] = k;
  }
  const double width = kLeft + kLaneGap * static_cast<double>(lanes.size() - 1) + 260;
  const double height = kTop + kRow * static_cast<double>(events.size() + 1);
  auto x_of = [&](const std::string& role) {
    return kLeft + 40 + kLaneGap * static_cast<double>(lane_of(role));
  };
  auto y_at = [&](std::size_t k) { return kTop + kRow * (static_cast<double>(k) + 0.5); };

  std::string s =
      "<svg xmlns=\"http://www.w3.org/2000/svg\" role=\"img\" aria-label=\"Sequence "
      "of messages between the roles\" width=\"" +
      fmt("%.0f", width) + "\" height=\"" + fmt("%.0f", height) + "\">\n";
  s += "<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"10\" refY=\"5\" "
       "markerWidth=\"7\" markerHeight=\"7\" orient=\"auto-start-reverse\"><path d=\"M0,0 L10,5 "
       "L0,10 z\" fill=\"#444\"/></marker></defs>\n";
  for (const auto& lane : lanes) {
    const double x = x_of(lane);
    s += "<line x1=\"" + fmt("%.1f", x) + "\" y1=\"" + fmt("%.1f", kTop - 8) + "\" x2=\"" +
         fmt("%.1f", x) + "\" y2=\"" + fmt("%.1f", height) +
         "\" stroke=\"#999\" stroke-dasharray=\"4 3\"/>\n";
    s += "<text x=\"" + fmt("%.1f", x) + "\" y=\"" + fmt("%.1f", kTop - 14) +
         "\" text-anchor=\"middle\" font-weight=\"bold\">" + esc(lane) + "</text>\n";
  }
  for (std::size_t k = 0; k < events.size(); ++k) {
    if (k > 0 && events[k].t == events[k - 1].t) continue;
    s += "<text x=\"8\" y=\"" + fmt("%.1f", y_at(k) + 4) + "\" font-size=\"11\" fill=\"#555\">" +
         fmt("%.3f s", events[k].t) + "</text>\n";
  }
  for (std::size_t i = 0; i < n; ++i) {
    const MessageRecord& m = r.messages[i];
    const double x1 = x_of(m.from), x2 = x_of(m.to);
    const double y1 = y_at(sent_row[i]), y2 = y_at(arrived_row[i]);
    const char* c = colour_of(m, r.messages[0].from);
    s += "<g><title>" + esc(m.line) + " (" + esc(m.link) + ", sent " + fmt("%.3f", m.sent_s) +
         " s, arrived " + fmt("%.3f", m.arrived_s) + " s)</title><line x1=\"" + fmt("%.1f", x1) +
         "\" y1=\"" + fmt("%.1f", y1) + "\" x2=\"" + fmt("%.1f", x2) + "\" y2=\"" +
         fmt("%.1f", y2) + "\" stroke=\"" + c +
         "\" stroke-width=\"1.4\" marker-end=\"url(#arrow)\"/>";
    const bool rightward = x2 >= x1;
    const std::string label = m.line.size() > 42 ? m.line.substr(0, 40) + "…" : m.line;
    s += "<text x=\"" + fmt("%.1f", x1 + (rightward ? 6 : -6)) + "\" y=\"" + fmt("%.1f", y1 - 3) +
         "\" font-size=\"11\" fill=\"" + c + "\" text-anchor=\"" + (rightward ? "start" : "end") +
         "\">" + esc(label) + "</text></g>\n";
  }
  s += "</svg>\n";
  if (r.messages.size() > n || r.messages_dropped > 0) {
    s += "<p>The diagram shows the first " + std::to_string(n) + " of " +
         std::to_string(r.messages.size() + r.messages_dropped) +
         " messages; the JSON report keeps " + std::to_string(r.messages.size()) + ".</p>\n";
  }
  return s;
}

std::string path_svg(const std::string& role, const RobotRecord& rec,
                     const std::vector<KeepOutCircle>& keep_out) {
  if (rec.path.empty()) return "<p>No path was recorded for " + esc(role) + ".</p>\n";
  double x0 = rec.path[0].x, x1 = x0, y0 = rec.path[0].y, y1 = y0;
  const auto include = [&](double x, double y, double margin) {
    x0 = std::min(x0, x - margin);
    x1 = std::max(x1, x + margin);
    y0 = std::min(y0, y - margin);
    y1 = std::max(y1, y + margin);
  };
  for (const PathPoint& p : rec.path) include(p.x, p.y, 0);
  // The map and the objects the robot worked with are part of the picture.
  for (const KeepOutCircle& c : keep_out) include(c.x, c.y, c.radius);
  for (const auto& [id, p] : rec.objects_end) include(p[0], p[1], 0);
  // At least a metre square around the path, the same scale on both axes.
  const double span = std::max({x1 - x0, y1 - y0, 1.0}) * 1.15;
  const double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  const double size = 420, pad = 40;
  const double k = size / span;
  auto px = [&](double x) { return pad + size / 2 + (x - cx) * k; };
  auto py = [&](double y) { return pad + size / 2 - (y - cy) * k; };  // y up on the page
  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" role=\"img\" aria-label=\"Path of " +
                  esc(role) + "\" width=\"" + fmt("%.0f", size + 2 * pad) + "\" height=\"" +
                  fmt("%.0f", size + 2 * pad) + "\">\n";
  s += "<rect x=\"" + fmt("%.0f", pad) + "\" y=\"" + fmt("%.0f", pad) + "\" width=\"" +
       fmt("%.0f", size) + "\" height=\"" + fmt("%.0f", size) +
       "\" fill=\"#fafafa\" stroke=\"#bbb\"/>\n";
  const double step = span > 8 ? 2 : (span > 3 ? 1 : 0.5);
  for (double g = std::ceil((cx - span / 2) / step) * step; g <= cx + span / 2; g += step) {
    s += "<line x1=\"" + fmt("%.1f", px(g)) + "\" y1=\"" + fmt("%.0f", pad) + "\" x2=\"" +
         fmt("%.1f", px(g)) + "\" y2=\"" + fmt("%.0f", pad + size) +
         "\" stroke=\"#e0e0e0\"/><text x=\"" + fmt("%.1f", px(g)) + "\" y=\"" +
         fmt("%.0f", pad + size + 14) + "\" font-size=\"10\" text-anchor=\"middle\">" +
         fmt("%g", g + 0.0) + "</text>\n";
  }
  for (double g = std::ceil((cy - span / 2) / step) * step; g <= cy + span / 2; g += step) {
    s += "<line x1=\"" + fmt("%.0f", pad) + "\" y1=\"" + fmt("%.1f", py(g)) + "\" x2=\"" +
         fmt("%.0f", pad + size) + "\" y2=\"" + fmt("%.1f", py(g)) +
         "\" stroke=\"#e0e0e0\"/><text x=\"" + fmt("%.0f", pad - 4) + "\" y=\"" +
         fmt("%.1f", py(g) + 3) + "\" font-size=\"10\" text-anchor=\"end\">" + fmt("%g", g + 0.0) +
         "</text>\n";
  }
  for (const KeepOutCircle& c : keep_out) {
    s += "<circle cx=\"" + fmt("%.1f", px(c.x)) + "\" cy=\"" + fmt("%.1f", py(c.y)) + "\" r=\"" +
         fmt("%.1f", c.radius * k) +
         "\" fill=\"#d7ccc8\" stroke=\"#8d6e63\" stroke-dasharray=\"3 2\"><title>keep out: " +
         esc(c.name) + "</title></circle>\n";
  }
  // Objects: where each was at the start (hollow) and at the end (filled), joined when it
  // was carried.
  for (const auto& [id, end] : rec.objects_end) {
    const auto start = rec.objects_start.find(id);
    const double sx = start == rec.objects_start.end() ? end[0] : start->second[0];
    const double sy = start == rec.objects_start.end() ? end[1] : start->second[1];
    const bool moved = std::hypot(end[0] - sx, end[1] - sy) > 0.05;
    if (moved) {
      s += "<line x1=\"" + fmt("%.1f", px(sx)) + "\" y1=\"" + fmt("%.1f", py(sy)) + "\" x2=\"" +
           fmt("%.1f", px(end[0])) + "\" y2=\"" + fmt("%.1f", py(end[1])) +
           "\" stroke=\"#ef6c00\" stroke-dasharray=\"2 2\"/><circle cx=\"" + fmt("%.1f", px(sx)) +
           "\" cy=\"" + fmt("%.1f", py(sy)) +
           "\" r=\"4\" fill=\"none\" stroke=\"#ef6c00\"><title>" + esc(id) +
           " at the start</title></circle>\n";
    }
    s += "<circle cx=\"" + fmt("%.1f", px(end[0])) + "\" cy=\"" + fmt("%.1f", py(end[1])) +
         "\" r=\"3\" fill=\"#ef6c00\"><title>" + esc(id) + " at the end: " + fmt("%.3f", end[0]) +
         ", " + fmt("%.3f", end[1]) + ", " + fmt("%.3f", end[2]) + "</title></circle><text x=\"" +
         fmt("%.1f", px(end[0]) + 5) + "\" y=\"" + fmt("%.1f", py(end[1]) - 4) +
         "\" font-size=\"9\" fill=\"#6d4c41\">" + esc(id) + "</text>\n";
  }
  s += "<polyline fill=\"none\" stroke=\"#1565c0\" stroke-width=\"2\" points=\"";
  for (const PathPoint& p : rec.path) s += fmt("%.1f", px(p.x)) + "," + fmt("%.1f", py(p.y)) + " ";
  s += "\"/>\n";
  const PathPoint& a = rec.path.front();
  const PathPoint& b = rec.path.back();
  s += "<circle cx=\"" + fmt("%.1f", px(a.x)) + "\" cy=\"" + fmt("%.1f", py(a.y)) +
       "\" r=\"5\" fill=\"#2e7d32\"><title>start " + fmt("%.3f", a.t_s) + " s</title></circle>\n";
  const double yaw = b.yaw_deg * 3.14159265358979 / 180;
  s += "<line x1=\"" + fmt("%.1f", px(b.x)) + "\" y1=\"" + fmt("%.1f", py(b.y)) + "\" x2=\"" +
       fmt("%.1f", px(b.x) + 18 * std::cos(yaw)) + "\" y2=\"" +
       fmt("%.1f", py(b.y) - 18 * std::sin(yaw)) + "\" stroke=\"#c62828\" stroke-width=\"3\"/>";
  s += "<circle cx=\"" + fmt("%.1f", px(b.x)) + "\" cy=\"" + fmt("%.1f", py(b.y)) +
       "\" r=\"5\" fill=\"#c62828\"><title>end " + fmt("%.3f", b.t_s) + " s</title></circle>\n";
  s += "<text x=\"" + fmt("%.0f", pad) + "\" y=\"" + fmt("%.0f", pad - 10) +
       "\" font-size=\"11\">x, y in m (world); green: start, red: end, orange: objects" +
       std::string(keep_out.empty() ? "" : ", brown: keep-out map") + "</text>\n</svg>\n";
  return s;
}

// The subtasks on the clock's axis, one bar each from its first command to its last answer.
std::string subtasks_svg(const RunReport& r) {
  double t1 = r.sim_time_s;
  for (const SubtaskRecord& t : r.subtasks) t1 = std::max(t1, t.end_s);
  if (!(t1 > 0)) return "";
  const double left = 160, width = 700, row = 26;
  const double height = 30 + row * static_cast<double>(r.subtasks.size()) + 20;
  const auto x = [&](double t) { return left + width * t / t1; };
  std::string s =
      "<svg xmlns=\"http://www.w3.org/2000/svg\" role=\"img\" aria-label=\"Subtasks "
      "over time\" width=\"" +
      fmt("%.0f", left + width + 40) + "\" height=\"" + fmt("%.0f", height) + "\">\n";
  const double tick = t1 > 600 ? 120 : (t1 > 120 ? 30 : (t1 > 30 ? 10 : 5));
  for (double t = 0; t <= t1 + 1e-9; t += tick) {
    s += "<line x1=\"" + fmt("%.1f", x(t)) + "\" y1=\"20\" x2=\"" + fmt("%.1f", x(t)) + "\" y2=\"" +
         fmt("%.0f", height - 16) + "\" stroke=\"#e0e0e0\"/><text x=\"" + fmt("%.1f", x(t)) +
         "\" y=\"" + fmt("%.0f", height - 4) + "\" font-size=\"10\" text-anchor=\"middle\">" +
         fmt("%g s", t) + "</text>\n";
  }
  for (std::size_t i = 0; i < r.subtasks.size(); ++i) {
    const SubtaskRecord& t = r.subtasks[i];
    const double y = 24 + row * static_cast<double>(i);
    s += "<text x=\"" + fmt("%.0f", left - 8) + "\" y=\"" + fmt("%.1f", y + 14) +
         "\" font-size=\"12\" text-anchor=\"end\">" + esc(t.name) + "</text>\n";
    if (t.start_s < 0) continue;
    const double end = t.end_s < 0 ? r.sim_time_s : t.end_s;
    s += "<rect x=\"" + fmt("%.1f", x(t.start_s)) + "\" y=\"" + fmt("%.1f", y) + "\" width=\"" +
         fmt("%.1f", std::max(2.0, x(end) - x(t.start_s))) + "\" height=\"" + fmt("%.0f", row - 8) +
         "\" fill=\"" + (t.ok ? "#66bb6a" : "#ef5350") + "\"><title>" + esc(t.name) + ": " +
         fmt("%.2f", t.start_s) + " – " + fmt("%.2f", end) + " s" +
         (t.why.empty() ? "" : " (" + esc(t.why) + ")") + "</title></rect>\n";
  }
  return s + "</svg>\n";
}

}  // namespace

std::string RunReport::to_html() const {
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>rhr run: " +
      esc(graph) +
      "</title>\n<style>body{font-family:sans-serif;margin:2em;max-width:1400px}"
      "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 8px;"
      "text-align:left;font-size:13px}th{background:#eee}.ko{color:#c62828}.ok{color:#2e7d32}"
      "svg{font-family:sans-serif;display:block;margin:1em 0}</style></head><body>\n";
  h += "<h1>Run of " + esc(graph) + "</h1>\n";
  const double rtf = wall_time_s > 0 ? sim_time_s / wall_time_s : 0;
  h += "<p>" + fmt("%.3f", sim_time_s) + " s of clock time in " + fmt("%.3f", wall_time_s) +
       " s of wall time (" + fmt("%.1f", rtf) + "× real time); " + std::to_string(commands.size()) +
       " commands, " + std::to_string(messages.size() + messages_dropped) + " messages.</p>\n";
  if (!error.empty()) h += "<p class=\"ko\">The run ended early: " + esc(error) + "</p>\n";

  if (!subtasks.empty()) {
    h += "<h2>Subtasks</h2>\n<table><tr><th>subtask</th><th>result</th><th>start (s)</th>"
         "<th>end (s)</th><th>took (s)</th><th>commands</th><th>why not</th></tr>\n";
    for (const SubtaskRecord& t : subtasks) {
      const bool timed = t.start_s >= 0 && t.end_s >= 0;
      h += "<tr><td>" + esc(t.name) + "</td><td class=\"" + (t.ok ? "ok\">done" : "ko\">not done") +
           "</td><td>" + (t.start_s < 0 ? "–" : fmt("%.2f", t.start_s)) + "</td><td>" +
           (t.end_s < 0 ? "–" : fmt("%.2f", t.end_s)) + "</td><td>" +
           (timed ? fmt("%.2f", t.end_s - t.start_s) : "–") + "</td><td>" +
           std::to_string(t.commands) + "</td><td>" + esc(t.why) + "</td></tr>\n";
    }
    h += "</table>\n" + subtasks_svg(*this);
  }

  if (!robots.empty()) {
    h += "<h2>Robots</h2>\n<table><tr><th>role</th><th>x (m)</th><th>y (m)</th><th>yaw (°)</th>"
         "<th>walked (m)</th><th>lowest base (m)</th><th>largest tilt (°)</th><th>fell</th></tr>\n";
    for (const auto& [role, r] : robots) {
      h += "<tr><td>" + esc(role) + "</td><td>" + fmt("%.3f", r.x) + "</td><td>" +
           fmt("%.3f", r.y) + "</td><td>" + fmt("%.1f", r.yaw_deg) + "</td><td>" +
           fmt("%.2f", r.distance_walked_m) + "</td><td>" + fmt("%.3f", r.min_base_height_m) +
           "</td><td>" + fmt("%.1f", r.max_tilt_deg) + "</td><td>" +
           (r.fell ? "<span class=\"ko\">at " + fmt("%.2f", r.fell_at_s) + " s</span>"
                   : std::string("no")) +
           "</td></tr>\n";
    }
    h += "</table>\n";
    for (const auto& [role, r] : robots) {
      h += "<h3>Path of " + esc(role) + "</h3>\n" + path_svg(role, r, keep_out);
    }
  }

  if (!snapshots.empty()) {
    h += "<h2>What the robots saw</h2>\n<p>The left head camera when an object was first seen "
         "and every minute after, with perception's boxes.</p>\n<div>\n";
    for (const Snapshot& p : snapshots) {
      if (p.encoding != "jpeg" && p.encoding != "png") continue;
      std::string objects;
      for (const auto& o : p.objects) objects += (objects.empty() ? "" : ", ") + o;
      h += "<figure style=\"display:inline-block;margin:0 1em 1em 0\"><img alt=\"" + esc(p.robot) +
           " camera at " + fmt("%.1f", p.t_s) + " s\" width=\"" + std::to_string(p.width) +
           "\" height=\"" + std::to_string(p.height) + "\" src=\"data:image/" + p.encoding +
           ";base64," + base64(p.data) + "\"><figcaption>" + esc(p.robot) + ", " +
           fmt("%.1f s", p.t_s) + (objects.empty() ? "" : ": " + esc(objects)) +
           "</figcaption></figure>\n";
    }
    h += "</div>\n";
  }

  std::vector<std::string> drawn;  // robots sharing a store draw the same skills
  for (const ReportFigure& f : figures) {
    if (std::find(drawn.begin(), drawn.end(), f.title) != drawn.end()) continue;
    drawn.push_back(f.title);
    h += "<h2>" + esc(f.title) + "</h2>\n<p>" + esc(f.caption) + "</p>\n" + f.svg;
  }

  h += "<h2>Messages</h2>\n<p>One lane per role; time runs down the page, and an arrow ends "
       "where its link's delay let the line arrive. Blue: commands, purple: answers with data, "
       "green: OK, red: KO, orange: notifications and offers.</p>\n";
  h += sequence_svg(*this);

  h += "<h2>Commands</h2>\n<table><tr><th>role</th><th>id</th><th>line</th><th>result</th>"
       "<th>sent (s)</th><th>done (s)</th><th>took (s)</th></tr>\n";
  for (const CommandRecord& c : commands) {
    const bool ok = c.result == "COMPLETED";
    h += "<tr><td>" + esc(c.role) + "</td><td>" + std::to_string(c.id) + "</td><td>" + esc(c.line) +
         "</td><td class=\"" + (ok ? "ok" : "ko") + "\">" +
         esc(c.result.empty() ? "no final answer" : c.result) + "</td><td>" +
         fmt("%.3f", c.sent_s) + "</td><td>" + (c.done_s < 0 ? "–" : fmt("%.3f", c.done_s)) +
         "</td><td>" + (c.done_s < 0 ? "–" : fmt("%.3f", c.done_s - c.sent_s)) + "</td></tr>\n";
  }
  h += "</table>\n";
  if (!teachings.empty()) {
    h += "<h2>Teaching</h2>\n<table><tr><th>teacher</th><th>request</th><th>skill</th>"
         "<th>reason</th><th>demonstrations</th><th>outcome</th><th>start (s)</th>"
         "<th>end (s)</th></tr>\n";
    for (const TeachingRecord& t : teachings) {
      h += "<tr><td>" + esc(t.role) + "</td><td>" + std::to_string(t.request) + "</td><td>" +
           esc(t.task + " of " + t.object) + "</td><td>" + esc(t.reason) + "</td><td>" +
           std::to_string(t.demonstrations) + "</td><td class=\"" + (t.version > 0 ? "ok" : "ko") +
           "\">" + esc(t.outcome.empty() ? "still teaching" : t.outcome) + "</td><td>" +
           fmt("%.3f", t.start_s) + "</td><td>" + (t.end_s < 0 ? "–" : fmt("%.3f", t.end_s)) +
           "</td></tr>\n";
    }
    h += "</table>\n";
  }
  h += "</body></html>\n";
  return h;
}

}  // namespace rhr::core
