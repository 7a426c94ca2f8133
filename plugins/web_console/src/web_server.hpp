#pragma once
// The console's HTTP and WebSocket server (Boost.Beast), on a thread of its own. It serves
// the page's files, upgrades `/ws` for pages whose Origin is allowed, and hands each text
// message to a handler, all on its one I/O thread. What others send goes through post():
// text messages queue (bounded: a page that does not read is closed), frames keep only
// the newest per camera, and at most two frames are on their way to a page until it
// acknowledges one ("ack"), so a slow page drops frames rather than queueing them.

#include <spdlog/logger.h>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace rhr::plugins::web {

using ClientId = std::uint64_t;

/// A file of the page, served at `path`.
struct Asset {
  std::string path;  ///< "/", "/app.js"
  std::string content_type;
  std::string body;
};

struct ServerOptions {
  std::string address = "127.0.0.1";
  int port = 8080;  ///< 0: the system chooses (port() tells)
  /// HTTP and WebSocket connections at once; beyond, the oldest that has not opened a
  /// WebSocket is closed to make room, else the new one.
  std::size_t max_connections = 64;
  std::size_t max_message_bytes = 65536;   ///< largest WebSocket message from a page
  std::size_t max_queued_messages = 4096;  ///< text messages waiting for a slow page
  /// Origins allowed besides http://HOST:PORT of the bound address, 127.0.0.1 and localhost.
  std::vector<std::string> extra_origins;
};

/// Receives the pages' events on the server's I/O thread; must not block for long.
class ServerHandler {
 public:
  virtual ~ServerHandler() = default;
  virtual void on_open(ClientId id) = 0;
  virtual void on_text(ClientId id, const std::string& text) = 0;
  virtual void on_close(ClientId id) = 0;
  /// A binary message, which pages never need to send.
  virtual void on_binary(ClientId id) = 0;
};

class WebServer {
 public:
  WebServer(ServerOptions options, std::vector<Asset> assets, ServerHandler& handler,
            std::shared_ptr<spdlog::logger> log);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  /// Binds and starts the I/O thread; throws std::runtime_error naming the address and why.
  void start();
  /// Closes every connection and joins the thread; idempotent.
  void stop() noexcept;
  /// The port bound (after start()).
  int port() const { return port_; }

  /// Thread-safe: queues a text message for one page.
  void send_text(ClientId id, std::string text);
  /// Thread-safe: the newest binary frame of `camera` for one page (replaces an unsent one).
  void send_frame(ClientId id, const std::string& camera, std::shared_ptr<const std::string> data);
  /// Thread-safe: closes a page's WebSocket with `reason`.
  void close_client(ClientId id, const std::string& reason);

  /// Counters, for logs and tests.
  std::size_t connections() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  int port_ = 0;
};

/// True when `origin` is one the server allows for `host:port` (exact match).
bool origin_allowed(const std::string& origin, const std::vector<std::string>& allowed);

}  // namespace rhr::plugins::web
