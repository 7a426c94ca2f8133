#include "web_server.hpp"

#include <atomic>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <deque>
#include <list>
#include <mutex>
#include <optional>
#include <stdexcept>

namespace rhr::plugins::web {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using error_code = boost::system::error_code;

namespace {

constexpr std::chrono::seconds kRequestTimeout{10};
constexpr std::size_t kHeaderLimit = 8192;
constexpr std::size_t kBodyLimit = 4096;
// Frames sent to a page and not yet acknowledged ("ack"): one per camera.
constexpr std::size_t kFramesInFlight = 2;

}  // namespace

bool origin_allowed(const std::string& origin, const std::vector<std::string>& allowed) {
  for (const auto& a : allowed) {
    if (origin == a) return true;
  }
  return false;
}

class HttpSession;
class WsSession;

struct WebServer::Impl {
  Impl(ServerOptions o, std::vector<Asset> a, ServerHandler& h, std::shared_ptr<spdlog::logger> l)
      : options(std::move(o)), assets(std::move(a)), handler(h), log(std::move(l)) {}

  ServerOptions options;
  std::vector<Asset> assets;
  ServerHandler& handler;
  std::shared_ptr<spdlog::logger> log;
  net::io_context ioc{1};
  std::optional<net::executor_work_guard<net::io_context::executor_type>> work;
  std::optional<tcp::acceptor> acceptor;
  std::thread thread;
  std::vector<std::string> hosts;    // Host headers allowed (DNS rebinding)
  std::vector<std::string> origins;  // Origins allowed for the WebSocket
  // I/O thread only:
  std::list<std::weak_ptr<HttpSession>> pending;  // HTTP sessions, oldest first
  std::map<ClientId, std::weak_ptr<WsSession>> clients;
  ClientId next_id = 1;
  std::atomic<std::size_t> open{0};  // connections of both kinds
  bool stopping = false;

  void do_accept();
  // True when the new connection may be served: there is room, or the oldest connection
  // that has not opened a WebSocket was closed for it.
  bool make_room();
  const Asset* asset(const std::string& target) const {
    const std::string path = target.substr(0, target.find('?'));
    for (const auto& a : assets) {
      if (a.path == path) return &a;
    }
    return nullptr;
  }
};

// Counts a connection while it lives.
struct Counted {
  explicit Counted(std::atomic<std::size_t>& c) : count(c) { ++count; }
  ~Counted() { --count; }
  Counted(const Counted&) = delete;
  Counted& operator=(const Counted&) = delete;
  std::atomic<std::size_t>& count;
};

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, WebServer::Impl& server, ClientId id)
      : ws_(std::move(socket)), server_(server), id_(id), counted_(server.open) {}

  void run(http::request<http::string_body> req) {
    beast::get_lowest_layer(ws_).expires_never();
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(server_.options.max_message_bytes);
    ws_.auto_fragment(false);
    ws_.async_accept(req, [self = shared_from_this()](error_code ec) { self->on_accept(ec); });
  }

  void enqueue_text(std::shared_ptr<const std::string> text) {
    if (closed_) return;
    if (texts_.size() >= server_.options.max_queued_messages) {
      server_.log->warn("page {} does not read its messages: closing it", id_);
      close("the page did not keep up with the console's messages");
      return;
    }
    texts_.push_back(std::move(text));
    write_next();
  }
  void enqueue_frame(const std::string& camera, std::shared_ptr<const std::string> data) {
    if (closed_) return;
    frames_[camera] = std::move(data);  // an unsent older frame of the camera is dropped
    write_next();
  }
  void close(const std::string& reason) {
    if (closed_) return;
    closed_ = true;
    texts_.clear();
    frames_.clear();
    websocket::close_reason why(websocket::close_code::policy_error);
    why.reason = reason.substr(0, 120);
    auto self = shared_from_this();
    if (writing_) {
      // A close frame may not be written while a message is: it goes after it.
      close_after_write_ = why;
      return;
    }
    ws_.async_close(why, [self](error_code) {});
  }

 private:
  void on_accept(error_code ec) {
    if (ec) {
      server_.log->debug("WebSocket handshake failed: {}", ec.message());
      return;
    }
    server_.clients[id_] = weak_from_this();
    server_.handler.on_open(id_);
    do_read();
  }
  void do_read() {
    ws_.async_read(buffer_,
                   [self = shared_from_this()](error_code ec, std::size_t) { self->on_read(ec); });
  }
  void on_read(error_code ec) {
    if (ec) {
      if (ec == websocket::error::message_too_big) {
        server_.log->warn("page {} sent a message over {} bytes: closed", id_,
                          server_.options.max_message_bytes);
      } else if (ec != websocket::error::closed && ec != net::error::operation_aborted) {
        server_.log->debug("page {}: {}", id_, ec.message());
      }
      finish();
      return;
    }
    if (!ws_.got_text()) {
      buffer_.consume(buffer_.size());
      server_.handler.on_binary(id_);
      do_read();
      return;
    }
    std::string text = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    if (text == "ack") {
      // The page has drawn a frame: one more may go (frames are paced by the page, so a
      // slow page gets the newest frame, not a backlog in the socket's buffers).
      if (unacked_ > 0) --unacked_;
      write_next();
    } else {
      server_.handler.on_text(id_, text);
    }
    do_read();
  }
  void finish() {
    if (finished_) return;
    finished_ = true;
    closed_ = true;
    server_.clients.erase(id_);
    server_.handler.on_close(id_);
  }
  void write_next() {
    if (writing_) return;
    std::shared_ptr<const std::string> next;
    bool text = true;
    if (!texts_.empty()) {
      next = std::move(texts_.front());
      texts_.pop_front();
    } else if (!frames_.empty() && unacked_ < kFramesInFlight) {
      next = std::move(frames_.begin()->second);
      frames_.erase(frames_.begin());
      text = false;
      ++unacked_;
    } else {
      return;
    }
    writing_ = true;
    ws_.text(text);
    ws_.async_write(net::buffer(*next),
                    [self = shared_from_this(), next](error_code ec, std::size_t) {
                      self->writing_ = false;
                      if (ec) {
                        self->closed_ = true;
                        return;
                      }
                      if (self->close_after_write_) {
                        auto why = *self->close_after_write_;
                        self->close_after_write_.reset();
                        self->ws_.async_close(why, [self](error_code) {});
                        return;
                      }
                      if (!self->closed_) self->write_next();
                    });
  }

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  WebServer::Impl& server_;
  ClientId id_;
  Counted counted_;
  std::deque<std::shared_ptr<const std::string>> texts_;
  std::map<std::string, std::shared_ptr<const std::string>> frames_;
  std::optional<websocket::close_reason> close_after_write_;
  std::size_t unacked_ = 0;  // frames sent that the page has not acknowledged
  bool writing_ = false;
  bool closed_ = false;
  bool finished_ = false;
};

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, WebServer::Impl& server)
      : stream_(std::move(socket)), server_(server), counted_(server.open) {}

  void run() { do_read(); }
  void drop() {
    error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
    stream_.close();
  }

 private:
  void do_read() {
    parser_.emplace();
    parser_->header_limit(kHeaderLimit);
    parser_->body_limit(kBodyLimit);
    stream_.expires_after(kRequestTimeout);
    http::async_read(
        stream_, buffer_, *parser_,
        [self = shared_from_this()](error_code ec, std::size_t) { self->on_read(ec); });
  }

  void on_read(error_code ec) {
    if (ec == http::error::end_of_stream || ec == net::error::operation_aborted ||
        ec == beast::error::timeout || ec == net::error::eof) {
      drop();
      return;
    }
    if (ec) {
      server_.log->debug("bad HTTP request: {}", ec.message());
      reply(http::status::bad_request, "bad request: " + ec.message() + "\n", false);
      return;
    }
    http::request<http::string_body> req = parser_->release();
    const std::string host(req[http::field::host]);
    bool host_ok = false;
    for (const auto& h : server_.hosts) host_ok = host_ok || host == h;
    if (!host_ok) {
      reply(http::status::misdirected_request,
            "this console answers only for " + server_.hosts.front() + "\n", false);
      return;
    }
    if (websocket::is_upgrade(req)) {
      if (req.target() != "/ws") {
        reply(http::status::not_found, "no WebSocket here; the console's is /ws\n", false);
        return;
      }
      const std::string origin(req[http::field::origin]);
      if (!origin_allowed(origin, server_.origins)) {
        server_.log->warn("refused a WebSocket from origin '{}'", origin.substr(0, 100));
        reply(http::status::forbidden,
              "origin '" + origin.substr(0, 100) + "' may not use this console\n", false);
        return;
      }
      const ClientId id = server_.next_id++;
      auto ws = std::make_shared<WsSession>(stream_.release_socket(), server_, id);
      ws->run(std::move(req));
      return;
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      reply(http::status::method_not_allowed, "only GET\n", req.keep_alive());
      return;
    }
    const Asset* a = server_.asset(std::string(req.target()));
    if (!a) {
      reply(http::status::not_found, "not found\n", req.keep_alive());
      return;
    }
    auto res = std::make_shared<http::response<http::string_body>>(http::status::ok, req.version());
    res->set(http::field::content_type, a->content_type);
    if (req.method() == http::verb::get) res->body() = a->body;
    res->content_length(a->body.size());
    write(std::move(res), req.keep_alive());
  }

  void reply(http::status status, const std::string& text, bool keep_alive) {
    auto res = std::make_shared<http::response<http::string_body>>(status, 11);
    res->set(http::field::content_type, "text/plain; charset=utf-8");
    res->body() = text;
    res->prepare_payload();
    write(std::move(res), keep_alive);
  }

  void write(std::shared_ptr<http::response<http::string_body>> res, bool keep_alive) {
    res->set(http::field::server, "rhr web_console");
    res->set(http::field::cache_control, "no-store");
    res->set("X-Content-Type-Options", "nosniff");
    res->set("X-Frame-Options", "DENY");
    res->set("Referrer-Policy", "no-referrer");
    res->set("Content-Security-Policy",
             "default-src 'self'; img-src 'self' blob: data:; connect-src 'self'; "
             "style-src 'self'; script-src 'self'; object-src 'none'; frame-ancestors 'none'");
    res->keep_alive(keep_alive);
    http::async_write(stream_, *res,
                      [self = shared_from_this(), res, keep_alive](error_code ec, std::size_t) {
                        if (ec || !keep_alive) {
                          self->drop();
                          return;
                        }
                        self->do_read();
                      });
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  WebServer::Impl& server_;
  Counted counted_;
};

bool WebServer::Impl::make_room() {
  pending.remove_if([](const std::weak_ptr<HttpSession>& w) { return w.expired(); });
  if (open < options.max_connections) return true;
  while (!pending.empty()) {
    auto oldest = pending.front().lock();
    pending.pop_front();
    if (!oldest) continue;
    // Its count goes when its handlers have run; its slot is the new connection's now.
    log->debug("connections full ({}): closing the oldest request still waiting", open.load());
    oldest->drop();
    return true;
  }
  return false;
}

void WebServer::Impl::do_accept() {
  acceptor->async_accept(ioc, [this](error_code ec, tcp::socket socket) {
    if (stopping) return;
    if (ec) {
      log->warn("accept: {}", ec.message());
    } else {
      if (!make_room()) {
        error_code ignored;
        socket.close(ignored);  // every slot holds a page's WebSocket
      } else {
        auto s = std::make_shared<HttpSession>(std::move(socket), *this);
        pending.push_back(s);
        s->run();
      }
    }
    do_accept();
  });
}

WebServer::WebServer(ServerOptions options, std::vector<Asset> assets, ServerHandler& handler,
                     std::shared_ptr<spdlog::logger> log)
    : impl_(
          std::make_unique<Impl>(std::move(options), std::move(assets), handler, std::move(log))) {}

WebServer::~WebServer() { stop(); }

void WebServer::start() {
  Impl& s = *impl_;
  const std::string where = s.options.address + ":" + std::to_string(s.options.port);
  try {
    const auto addr = net::ip::make_address(s.options.address);
    tcp::endpoint ep(addr, static_cast<unsigned short>(s.options.port));
    s.acceptor.emplace(s.ioc);
    s.acceptor->open(ep.protocol());
    s.acceptor->set_option(net::socket_base::reuse_address(true));
    s.acceptor->bind(ep);
    s.acceptor->listen(net::socket_base::max_listen_connections);
    port_ = s.acceptor->local_endpoint().port();
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot serve the console on " + where + ": " + e.what());
  }
  const std::string p = std::to_string(port_);
  const std::string bound = s.options.address.find(':') != std::string::npos
                                ? "[" + s.options.address + "]"
                                : s.options.address;
  for (const std::string& h : {bound, std::string("127.0.0.1"), std::string("localhost")}) {
    s.hosts.push_back(h + ":" + p);
    s.origins.push_back("http://" + h + ":" + p);
  }
  for (const auto& o : s.options.extra_origins) {
    s.origins.push_back(o);
    // A page served under that name sends it as Host too.
    for (const char* scheme : {"http://", "https://"}) {
      if (o.rfind(scheme, 0) == 0) s.hosts.push_back(o.substr(std::string(scheme).size()));
    }
  }
  s.work.emplace(s.ioc.get_executor());
  s.do_accept();
  s.thread = std::thread([&s] {
    for (;;) {
      try {
        s.ioc.run();
        return;
      } catch (const std::exception& e) {
        s.log->error("console server: {}", e.what());  // one page's fault: serve the others
      }
    }
  });
}

void WebServer::stop() noexcept {
  Impl& s = *impl_;
  if (!s.thread.joinable()) return;
  net::post(s.ioc, [&s] {
    s.stopping = true;
    error_code ec;
    if (s.acceptor) s.acceptor->close(ec);
    for (auto& [id, w] : s.clients) {
      if (auto c = w.lock()) c->close("the console is stopping");
    }
    for (auto& w : s.pending) {
      if (auto p = w.lock()) p->drop();
    }
    s.work.reset();
  });
  // Closing handshakes get a moment; then whatever is left is cut.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (s.open > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  s.ioc.stop();
  s.thread.join();
}

void WebServer::send_text(ClientId id, std::string text) {
  auto msg = std::make_shared<const std::string>(std::move(text));
  Impl* s = impl_.get();
  net::post(s->ioc, [s, id, msg] {
    auto it = s->clients.find(id);
    if (it == s->clients.end()) return;
    if (auto c = it->second.lock()) c->enqueue_text(msg);
  });
}

void WebServer::send_frame(ClientId id, const std::string& camera,
                           std::shared_ptr<const std::string> data) {
  Impl* s = impl_.get();
  net::post(s->ioc, [s, id, camera, data] {
    auto it = s->clients.find(id);
    if (it == s->clients.end()) return;
    if (auto c = it->second.lock()) c->enqueue_frame(camera, data);
  });
}

void WebServer::close_client(ClientId id, const std::string& reason) {
  Impl* s = impl_.get();
  net::post(s->ioc, [s, id, reason] {
    auto it = s->clients.find(id);
    if (it == s->clients.end()) return;
    if (auto c = it->second.lock()) c->close(reason);
  });
}

std::size_t WebServer::connections() const { return impl_->open.load(); }

}  // namespace rhr::plugins::web
