#pragma once
// A page as the tests play it: a real HTTP and WebSocket client (Boost.Beast, blocking)
// that speaks the console's protocol over loopback.

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace web_test {

struct HttpReply {
  int status = 0;
  std::string body;
  std::string header(const std::string& name) const;
  std::vector<std::pair<std::string, std::string>> headers;
};

/// One GET; `host` is the Host header (default 127.0.0.1:PORT).
HttpReply http_get(int port, const std::string& target, const std::string& host = "");

/// A message from the console: text (JSON) or binary (a frame).
struct Message {
  bool text = true;
  std::string data;
};

class PageClient {
 public:
  /// Opens ws://127.0.0.1:PORT/ws with `origin`; throws std::runtime_error (with the HTTP
  /// status) when the console refuses.
  PageClient(int port, const std::string& origin);
  ~PageClient();
  void send(const std::string& text);
  void send_binary(const std::string& data);
  /// Sends `text` in frames of `fragment` bytes.
  void send_fragmented(const std::string& text, std::size_t fragment);
  /// The next message within `timeout`; nullopt on timeout or when closed.
  std::optional<Message> next(std::chrono::milliseconds timeout);
  /// Reads until a text message holding `part` arrives (others are kept in seen()).
  std::optional<std::string> wait_for(const std::string& part, std::chrono::milliseconds timeout);
  bool closed() const { return closed_; }
  const std::vector<std::string>& seen() const { return seen_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  bool closed_ = false;
  std::vector<std::string> seen_;
};

}  // namespace web_test
