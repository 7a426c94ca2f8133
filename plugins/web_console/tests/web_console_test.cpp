// The web console with real sockets: the page and its HTTP rules, the WebSocket's Origin
// check and bad input from a page, a thousand connections, and the console in an operator
// role beside real robots (a kinematic one over tcp with the demo users; a simbody one on
// the Moon that streams video with its detections). Plugins are loaded from the build.
#include <gtest/gtest.h>

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "json.hpp"
#include "page_client.hpp"
#include "rhr/core/graph/graph.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/core/runtime/runtime.hpp"
#include "rhr/sdk/console.hpp"
#include "rhr/sdk/scene_objects.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr_test/temp_dir.hpp"

namespace {

using namespace std::chrono_literals;
using web_test::PageClient;

const std::string kSource = RHR_SOURCE_DIR;

rhr::core::PluginLoader make_loader() {
  rhr::core::SearchPath path;
  path.add(RHR_PLUGIN_DIR, "test");
  return rhr::core::PluginLoader(rhr::core::PluginCatalog::discover(path));
}

std::string origin(int port) { return "http://127.0.0.1:" + std::to_string(port); }

bool has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string all_seen(const PageClient& p) {
  std::string out;
  for (const auto& m : p.seen()) out += m + "\n";
  return out;
}

// A port no one listens on now (bound, then released), for a graph's tcp link.
int free_port() {
  boost::asio::io_context ioc;
  boost::asio::ip::tcp::acceptor a(ioc, {boost::asio::ip::make_address("127.0.0.1"), 0});
  return a.local_endpoint().port();
}

int read_port(const std::filesystem::path& file) {
  for (int i = 0; i < 500; ++i) {
    std::ifstream in(file);
    int port = 0;
    if (in >> port && port > 0) return port;
    std::this_thread::sleep_for(20ms);
  }
  return 0;
}

// The console alone, started as the runtime would, on a port the system chooses.
struct ConsoleAlone {
  rhr::core::PluginLoader loader = make_loader();
  rhr::core::ComponentHandle handle;
  rhr::sdk::Console* console = nullptr;
  rhr_test::TempDir dir{"rhr_web_console"};
  int port = 0;

  ConsoleAlone() {
    handle = loader.create("web_console", rhr::sdk::Kind::Console);
    console = handle.as<rhr::sdk::Console>();
    rhr::sdk::Params p;
    p.set("port", std::int64_t{0});
    p.set("port_file", (dir.path() / "port").string());
    p.set("max_connections", std::int64_t{32});
    p.apply_defaults(handle.info().parameters);
    console->configure({}, p);
    console->start();
    port = read_port(dir.path() / "port");
  }
  ~ConsoleAlone() { console->stop(); }
};

TEST(WebConsolePage, IsServedFromThePluginWithItsNamedControls) {
  ConsoleAlone c;
  ASSERT_GT(c.port, 0);
  const auto r = web_test::http_get(c.port, "/");
  EXPECT_EQ(r.status, 200);
  EXPECT_TRUE(has(r.header("Content-Type"), "text/html"));
  EXPECT_TRUE(has(r.header("Content-Security-Policy"), "default-src 'self'"));
  for (const char* name : {"Connect",
                           "Disconnect",
                           "Take control",
                           "Release control",
                           "Stop",
                           "Forward",
                           "Back",
                           "Turn left",
                           "Turn right",
                           "Head left",
                           "Head right",
                           "Head up",
                           "Head down",
                           "Send",
                           "Go to",
                           "Grab",
                           "Drop",
                           "Use",
                           "aria-label=\"Left camera\"",
                           "aria-label=\"Right camera\"",
                           "aria-label=\"Log\"",
                           "aria-label=\"Select strategy\"",
                           "Delay (s)"}) {
    EXPECT_TRUE(has(r.body, name)) << name;
  }
  EXPECT_FALSE(has(r.body, "http://")) << "no CDN: every file comes from the console";
  EXPECT_FALSE(has(r.body, "https://"));
  const auto js = web_test::http_get(c.port, "/app.js");
  EXPECT_EQ(js.status, 200);
  EXPECT_EQ(js.header("Content-Type"), "text/javascript; charset=utf-8");
  EXPECT_TRUE(has(js.body, "textContent"));
  EXPECT_FALSE(has(js.body, "innerHTML")) << "robot text never becomes HTML";
  const auto css = web_test::http_get(c.port, "/style.css");
  EXPECT_EQ(css.status, 200);
  EXPECT_EQ(css.header("Content-Type"), "text/css; charset=utf-8");
  EXPECT_EQ(web_test::http_get(c.port, "/secret").status, 404);
  EXPECT_EQ(web_test::http_get(c.port, "/../CMakeLists.txt").status, 404);
}

TEST(WebConsolePage, AnswersOnlyForItsOwnHostName) {
  ConsoleAlone c;
  // A rebound DNS name pointing at loopback must not reach the console.
  EXPECT_EQ(web_test::http_get(c.port, "/", "evil.example:" + std::to_string(c.port)).status, 421);
  EXPECT_EQ(web_test::http_get(c.port, "/", "localhost:" + std::to_string(c.port)).status, 200);
}

TEST(WebConsoleSocket, ChecksTheOrigin) {
  ConsoleAlone c;
  try {
    PageClient evil(c.port, "http://evil.example");
    FAIL() << "a page of another origin opened the WebSocket";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(has(e.what(), "declined")) << e.what();
  }
  try {
    PageClient none(c.port, "");
    FAIL() << "a WebSocket without Origin was opened";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(has(e.what(), "declined")) << e.what();
  }
  PageClient page(c.port, origin(c.port));
  EXPECT_TRUE(page.wait_for("\"t\":\"hello\"", 5s)) << all_seen(page);
  EXPECT_TRUE(page.wait_for("\"t\":\"state\"", 5s)) << all_seen(page);
}

TEST(WebConsoleSocket, GarbageFromAPageGetsAClearMessageAndTheConsoleGoesOn) {
  ConsoleAlone c;
  PageClient page(c.port, origin(c.port));
  page.send("\x7f garbage {{{");
  auto m = page.wait_for("did not understand", 5s);
  ASSERT_TRUE(m) << all_seen(page);
  page.send_binary(std::string("\x00\x01\x02", 3));
  EXPECT_TRUE(page.wait_for("text messages only", 5s)) << all_seen(page);
  page.send("rcp MOVE HEAD LEFT 10 DEGREES");
  EXPECT_TRUE(page.wait_for("press Connect first", 5s)) << all_seen(page);
  page.send("rcp CONNECT operator demo x\x01y");
  EXPECT_TRUE(page.wait_for("control character", 5s)) << all_seen(page);
  EXPECT_TRUE(c.console->outgoing(0).empty()) << "nothing of that reaches the robot";
  // A command over the robot's line limit, in 100-byte fragments: reassembled and refused.
  page.send_fragmented("rcp QUERY PARAM " + std::string(3000, 'x'), 100);
  EXPECT_TRUE(page.wait_for("a command of 3012 bytes was not sent", 5s)) << all_seen(page);
  for (const char* bad :
       {"delay -1", "delay NaN", "delay nan", "delay 1e999", "delay ", "delay 1,3"}) {
    page.send(bad);
    EXPECT_TRUE(page.wait_for("delay refused", 5s)) << bad << "\n" << all_seen(page);
  }
  EXPECT_FALSE(c.console->take_delay_request()) << "no bad delay reaches the host";
  page.send("delay 1.3");
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(c.console->take_delay_request(), std::optional<double>(1.3));
}

TEST(WebConsoleSocket, AnOversizedMessageClosesThatPageOnly) {
  ConsoleAlone c;
  PageClient big(c.port, origin(c.port));
  ASSERT_TRUE(big.wait_for("\"t\":\"state\"", 5s));
  big.send("rcp " + std::string(70000, 'y'));  // over max_message_bytes (65536)
  for (int i = 0; i < 50 && !big.closed(); ++i) big.next(200ms);
  EXPECT_TRUE(big.closed());
  PageClient next(c.port, origin(c.port));
  EXPECT_TRUE(next.wait_for("\"t\":\"hello\"", 5s)) << "the console goes on serving";
  EXPECT_EQ(web_test::http_get(c.port, "/").status, 200);
}

TEST(WebConsoleSocket, AThousandConnectionsDoNotStopTheConsole) {
  ConsoleAlone c;
  boost::asio::io_context ioc;
  std::vector<std::unique_ptr<boost::asio::ip::tcp::socket>> flood;
  const boost::asio::ip::tcp::endpoint ep(boost::asio::ip::make_address("127.0.0.1"),
                                          static_cast<unsigned short>(c.port));
  for (int i = 0; i < 1000; ++i) {
    auto s = std::make_unique<boost::asio::ip::tcp::socket>(ioc);
    boost::system::error_code ec;
    s->connect(ep, ec);
    if (!ec) flood.push_back(std::move(s));
  }
  EXPECT_EQ(flood.size(), 1000u) << "the kernel's backlog takes them all";
  // The flood holds connections that never send a request: the oldest make room.
  const auto t0 = std::chrono::steady_clock::now();
  web_test::HttpReply r;
  for (int i = 0; i < 20 && r.status != 200; ++i) {
    try {
      r = web_test::http_get(c.port, "/");
    } catch (const std::exception&) {
      std::this_thread::sleep_for(100ms);
    }
  }
  EXPECT_EQ(r.status, 200);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
  PageClient page(c.port, origin(c.port));
  EXPECT_TRUE(page.wait_for("\"t\":\"hello\"", 10s));
  flood.clear();
}

// A kinematic robot serving RCP over tcp with the demo users, and the console's operator.
std::string teleop_graph(int rcp_port, const std::string& port_file, const std::string& role_note) {
  return "rhr: 1\nname: console_" + role_note +
         "\nclock: { mode: wall, step_s: 0.002 }\n"
         "links:\n  earth_robot: { plugin: tcp, address: 127.0.0.1:" +
         std::to_string(rcp_port) +
         " }\n"
         "roles:\n"
         "  robot:\n    kind: robot\n    components:\n      plant: { plugin: kinematic }\n"
         "    serves: { rcp: earth_robot, users: " +
         kSource +
         "/config/examples/users.yaml }\n"
         "  operator:\n    kind: operator\n    connects: { rcp: earth_robot }\n"
         "    components:\n      console: { plugin: web_console, params: { port: 0, port_file: " +
         port_file + " } }\n";
}

struct RunningGraph {
  rhr::core::Graph graph;
  std::unique_ptr<rhr::core::Runtime> runtime;
  std::atomic<bool> stop{false};
  std::thread thread;
  RunningGraph(const std::filesystem::path& file, const rhr::core::PluginLoader& loader,
               const std::string& role = "") {
    graph = rhr::core::parse_graph(file);
    rhr::core::check_components(graph, loader);
    rhr::core::RunOptions o;
    o.role = role;
    o.stop = &stop;
    runtime = std::make_unique<rhr::core::Runtime>(graph, loader, o);
    runtime->start();
    thread = std::thread([this] { runtime->run(); });
  }
  void end() {
    if (!thread.joinable()) return;
    stop = true;
    thread.join();
    runtime->stop();
  }
  ~RunningGraph() { end(); }
};

TEST(WebConsoleSession, LogsInWithThePasswordNeverShownAndMovesOnlyWithControl) {
  const auto loader = make_loader();
  rhr_test::TempDir dir("rhr_web_console_session");
  const auto port_file = dir.path() / "port";
  const auto file = dir.path() / "console.yaml";
  std::ofstream(file) << teleop_graph(free_port(), port_file.string(), "session");
  RunningGraph run(file, loader);
  const int port = read_port(port_file);
  ASSERT_GT(port, 0);
  PageClient page(port, origin(port));
  page.send("rcp CONNECT operator demo wrong-password");
  ASSERT_TRUE(page.wait_for("login refused", 10s)) << all_seen(page);
  page.send("rcp CONNECT operator demo moonwalk");
  ASSERT_TRUE(page.wait_for("\"logged_in\":true", 10s)) << all_seen(page);
  page.send("rcp MOVE HEAD LEFT 10 DEGREES");
  ASSERT_TRUE(page.wait_for("needs control of the robot", 5s)) << all_seen(page);
  page.send("rcp CONTROL BEGIN");
  ASSERT_TRUE(page.wait_for("\"control\":true", 10s)) << all_seen(page);
  page.send("rcp MOVE HEAD LEFT 10 DEGREES");
  ASSERT_TRUE(page.wait_for("COMPLETED", 10s)) << all_seen(page);
  const std::string all = all_seen(page);
  EXPECT_FALSE(has(all, "wrong-password")) << all;
  EXPECT_FALSE(has(all, "moonwalk")) << all;
  EXPECT_TRUE(has(all, "CONNECT operator demo ********")) << all;
  EXPECT_TRUE(has(all, "535")) << all;
  // A second page cannot use the first one's session.
  PageClient other(port, origin(port));
  other.send("rcp STOP");
  EXPECT_TRUE(other.wait_for("press Connect first", 5s)) << all_seen(other);
  other.send("rcp CONNECT operator demo moonwalk");
  EXPECT_TRUE(other.wait_for("another page holds", 5s)) << all_seen(other);
}

TEST(WebConsoleSession, ARobotThatVanishesIsReportedAndTheConsoleKeepsServing) {
  const auto loader = make_loader();
  rhr_test::TempDir dir("rhr_web_console_vanish");
  const auto port_file = dir.path() / "port";
  const auto file = dir.path() / "console.yaml";
  std::ofstream(file) << teleop_graph(free_port(), port_file.string(), "vanish");
  auto robot = std::make_unique<RunningGraph>(file, loader, "robot");
  RunningGraph op(file, loader, "operator");
  const int port = read_port(port_file);
  ASSERT_GT(port, 0);
  PageClient page(port, origin(port));
  page.send("rcp CONNECT operator demo moonwalk");
  ASSERT_TRUE(page.wait_for("\"logged_in\":true", 10s)) << all_seen(page);
  robot.reset();  // the robot's process is gone
  ASSERT_TRUE(page.wait_for("the robot closed the link", 10s)) << all_seen(page);
  EXPECT_TRUE(has(all_seen(page), "\"link\":false"));
  EXPECT_EQ(web_test::http_get(port, "/").status, 200);
  page.send("rcp CONNECT operator demo moonwalk");
  EXPECT_TRUE(page.wait_for("cannot reach the robot", 10s)) << all_seen(page);
}

// The Moon: a simbody robot with colour_blobs and a store holding the antenna streams both
// head cameras; the page gets JPEG frames with capture stamps and the antenna's box.
TEST(WebConsoleVideo, FramesCarryTheirCaptureTimeAndDetections) {
  const auto loader = make_loader();
  rhr_test::TempDir dir("rhr_web_console_video");
  const std::string store = (dir.path() / "moon.sqlite").string();
  {
    auto handle = loader.create("sqlite", rhr::sdk::Kind::Store);
    auto* s = handle.as<rhr::sdk::Store>();
    rhr::sdk::ComponentContext ctx;
    ctx.role = "test";
    ctx.name = "store";
    rhr::sdk::Params p;
    p.set("path", store);
    p.apply_defaults(handle.info().parameters);
    s->configure(ctx, p);
    s->start();
    for (const auto& o : rhr::sdk::read_scene_objects(kSource + "/models/scenes/moon.yaml")) {
      if (o.dynamic && o.record.id == "antenna") s->put_object(o.record);
    }
    s->stop();
  }
  const auto port_file = dir.path() / "port";
  const auto file = dir.path() / "video.yaml";
  std::ofstream(file)
      << "rhr: 1\nname: console_video\nclock: { mode: wall, step_s: 0.002 }\n"
         "store: { plugin: sqlite, params: { path: "
      << store
      << " } }\n"
         "links:\n  rcp: { plugin: inproc }\n  video: { plugin: inproc }\n"
         "roles:\n  robot:\n    kind: robot\n    components:\n"
         "      plant: { plugin: simbody, params: { scene: "
      << kSource
      << "/models/scenes/moon.yaml } }\n"
         "      perception: { plugin: colour_blobs, rate_hz: 10 }\n"
         "    serves: { rcp: rcp, video: video }\n"
         "  operator:\n    kind: operator\n    connects: { rcp: rcp, video: video }\n"
         "    components:\n      console: { plugin: web_console, params: { port: 0, "
         "port_file: "
      << port_file.string() << " } }\n";
  RunningGraph run(file, loader);
  const int port = read_port(port_file);
  ASSERT_GT(port, 0);
  PageClient page(port, origin(port));
  page.send("rcp CONNECT operator");
  ASSERT_TRUE(page.wait_for("\"logged_in\":true", 20s)) << all_seen(page);
  int left = 0, right = 0, jpeg = 0, antenna = 0;
  double last_capture = -1;
  bool increasing = true;
  const auto end = std::chrono::steady_clock::now() + 30s;
  while ((left < 5 || right < 5 || antenna == 0) && std::chrono::steady_clock::now() < end) {
    auto m = page.next(10s);
    ASSERT_TRUE(m) << all_seen(page);
    if (m->text) continue;
    page.send("ack");  // drawn: the next may come
    ASSERT_GE(m->data.size(), 4u);
    const std::size_t n = (std::size_t(std::uint8_t(m->data[0])) << 24) |
                          (std::size_t(std::uint8_t(m->data[1])) << 16) |
                          (std::size_t(std::uint8_t(m->data[2])) << 8) | std::uint8_t(m->data[3]);
    ASSERT_LT(4 + n, m->data.size());
    const std::string header = m->data.substr(4, n);
    const std::string image = m->data.substr(4 + n);
    if (has(header, "\"camera\":\"left\"")) ++left;
    if (has(header, "\"camera\":\"right\"")) ++right;
    if (has(header, "\"encoding\":\"jpeg\"") && image.size() > 2 && image[0] == '\xff' &&
        image[1] == '\xd8') {
      ++jpeg;
    }
    if (has(header, "\"id\":\"antenna\"")) ++antenna;
    const auto at = header.find("\"capture_s\":");
    ASSERT_NE(at, std::string::npos) << header;
    const double capture = std::stod(header.substr(at + 12));
    if (has(header, "\"camera\":\"left\"")) {
      increasing = increasing && capture > last_capture;
      last_capture = capture;
    }
    EXPECT_TRUE(has(header, "\"graph_epoch_ms\":")) << header;
  }
  EXPECT_GE(left, 5);
  EXPECT_GE(right, 5);
  EXPECT_EQ(jpeg, left + right) << "every frame is a whole JPEG";
  EXPECT_GT(antenna, 0) << "the antenna, 1.6 m ahead, is boxed in the frames";
  EXPECT_TRUE(increasing) << "each left frame is a newer capture";
  // A page that draws nothing (sends no "ack") gets no backlog: at most two frames.
  page.send("video 5 png 1");
  int unacked = 0;
  for (auto m = page.next(3s); m; m = page.next(3s)) unacked += m->text ? 0 : 1;
  EXPECT_LE(unacked, 2) << "frames wait for the page's ack; newer ones replace older";
}

TEST(WebConsoleVideo, APageThatAcknowledgesGetsFreshPngFrames) {
  const auto loader = make_loader();
  rhr_test::TempDir dir("rhr_web_console_png");
  const auto port_file = dir.path() / "port";
  const auto file = dir.path() / "video.yaml";
  std::ofstream(file)
      << "rhr: 1\nname: console_png\nclock: { mode: wall, step_s: 0.002 }\n"
         "links:\n  rcp: { plugin: inproc }\n  video: { plugin: inproc }\n"
         "roles:\n  robot:\n    kind: robot\n    components:\n"
         "      plant: { plugin: simbody, params: { scene: "
      << kSource
      << "/models/scenes/moon.yaml } }\n"
         "      perception: { plugin: colour_blobs, rate_hz: 10 }\n"
         "    serves: { rcp: rcp, video: video }\n"
         "  operator:\n    kind: operator\n    connects: { rcp: rcp, video: video }\n"
         "    components:\n      console: { plugin: web_console, params: { port: 0, "
         "video_encoding: png, port_file: "
      << port_file.string() << " } }\n";
  RunningGraph run(file, loader);
  const int port = read_port(port_file);
  ASSERT_GT(port, 0);
  PageClient page(port, origin(port));
  page.send("rcp CONNECT operator");
  int png = 0;
  const auto end = std::chrono::steady_clock::now() + 20s;
  while (png < 10 && std::chrono::steady_clock::now() < end) {
    auto m = page.next(10s);
    ASSERT_TRUE(m) << all_seen(page);
    if (m->text) continue;
    if (m->data.find("\x89PNG") != std::string::npos) ++png;
    page.send("ack");
  }
  EXPECT_GE(png, 10) << "acknowledged, frames keep coming";
}

// A video link slower than the stream (50 kB/s for ~90 kB/s of JPEG): the robot drops
// frames rather than queue them, so what arrives stays fresh instead of falling behind.
TEST(WebConsoleVideo, ASlowLinkDropsFramesInsteadOfFallingBehind) {
  const auto loader = make_loader();
  rhr_test::TempDir dir("rhr_web_console_slow");
  const auto port_file = dir.path() / "port";
  const auto file = dir.path() / "slow.yaml";
  std::ofstream(file)
      << "rhr: 1\nname: console_slow\nclock: { mode: wall, step_s: 0.002 }\n"
         "links:\n  rcp: { plugin: inproc }\n"
         "  video: { plugin: inproc, delay: { bandwidth_bps: 400000 } }\n"
         "roles:\n  robot:\n    kind: robot\n    components:\n"
         "      plant: { plugin: simbody, params: { scene: "
      << kSource
      << "/models/scenes/moon.yaml } }\n"
         "      perception: { plugin: colour_blobs, rate_hz: 10 }\n"
         "    serves: { rcp: rcp, video: video }\n"
         "  operator:\n    kind: operator\n    connects: { rcp: rcp, video: video }\n"
         "    components:\n      console: { plugin: web_console, params: { port: 0, "
         "video_quality: 90, port_file: "
      << port_file.string() << " } }\n";
  RunningGraph run(file, loader);
  const int port = read_port(port_file);
  ASSERT_GT(port, 0);
  PageClient page(port, origin(port));
  page.send("rcp CONNECT operator");
  const auto start = std::chrono::steady_clock::now();
  double worst_late_s = 0;
  int frames = 0;
  while (std::chrono::steady_clock::now() - start < 8s) {
    auto m = page.next(5s);
    ASSERT_TRUE(m) << all_seen(page);
    if (m->text) continue;
    page.send("ack");
    ++frames;
    const auto at = m->data.find("\"capture_unix_ms\":");
    ASSERT_NE(at, std::string::npos);
    const double capture_ms = std::stod(m->data.substr(at + 18));
    const double now_ms = std::chrono::duration<double, std::milli>(
                              std::chrono::system_clock::now().time_since_epoch())
                              .count();
    if (std::chrono::steady_clock::now() - start > 5s) {
      worst_late_s = std::max(worst_late_s, (now_ms - capture_ms) / 1000);
    }
  }
  EXPECT_GT(frames, 20) << "the link still carries what it can";
  EXPECT_LT(frames, 8 * 20) << "not every frame of 2 cameras at 10 Hz fits 50 kB/s";
  // Queued, the backlog after 8 s would be seconds long; dropped, a frame is fresh.
  EXPECT_LT(worst_late_s, 1.5) << frames << " frames";
}

TEST(WebConsoleJson, EscapesRobotTextSoItStaysText) {
  using rhr::plugins::web::json_string;
  EXPECT_EQ(json_string("<img src=x onerror=alert(1)>"), "\"\\u003cimg src=x onerror=alert(1)>\"");
  EXPECT_EQ(json_string("a\"b\\c\n\x01"), "\"a\\\"b\\\\c\\n\\u0001\"");
  EXPECT_EQ(json_string("\xff\xc3\xa4"), "\"\\ufffd\xc3\xa4\"") << "invalid UTF-8 is replaced";
  EXPECT_EQ(json_string("\xed\xa0\x80"), "\"\\ufffd\\ufffd\\ufffd\"") << "no surrogates";
}

}  // namespace
