#include "page_client.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <stdexcept>

namespace web_test {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

std::string HttpReply::header(const std::string& name) const {
  for (const auto& [k, v] : headers) {
    if (beast::iequals(k, name)) return v;
  }
  return "";
}

HttpReply http_get(int port, const std::string& target, const std::string& host) {
  net::io_context ioc;
  beast::tcp_stream stream(ioc);
  stream.expires_after(std::chrono::seconds(10));
  stream.connect(
      tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
  http::request<http::empty_body> req(http::verb::get, target, 11);
  req.set(http::field::host, host.empty() ? "127.0.0.1:" + std::to_string(port) : host);
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  HttpReply r;
  r.status = static_cast<int>(res.result_int());
  r.body = res.body();
  for (const auto& f : res)
    r.headers.emplace_back(std::string(f.name_string()), std::string(f.value()));
  beast::error_code ec;
  stream.socket().shutdown(tcp::socket::shutdown_both, ec);
  return r;
}

struct PageClient::Impl {
  net::io_context ioc;
  websocket::stream<beast::tcp_stream> ws{ioc};
  beast::flat_buffer buffer;
};

PageClient::PageClient(int port, const std::string& origin) : impl_(std::make_unique<Impl>()) {
  auto& ws = impl_->ws;
  beast::get_lowest_layer(ws).expires_after(std::chrono::seconds(10));
  beast::get_lowest_layer(ws).connect(
      tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
  ws.set_option(websocket::stream_base::decorator([origin](websocket::request_type& req) {
    if (!origin.empty()) req.set(http::field::origin, origin);
  }));
  websocket::response_type res;
  beast::error_code ec;
  ws.handshake(res, "127.0.0.1:" + std::to_string(port), "/ws", ec);
  if (ec) {
    throw std::runtime_error("handshake refused: HTTP " + std::to_string(res.result_int()) + " " +
                             res.body() + " (" + ec.message() + ")");
  }
  beast::get_lowest_layer(ws).expires_never();
}

PageClient::~PageClient() {
  beast::error_code ec;
  if (!closed_) impl_->ws.close(websocket::close_code::normal, ec);
}

void PageClient::send(const std::string& text) {
  impl_->ws.text(true);
  impl_->ws.write(net::buffer(text));
}

void PageClient::send_binary(const std::string& data) {
  impl_->ws.binary(true);
  impl_->ws.write(net::buffer(data));
}

void PageClient::send_fragmented(const std::string& text, std::size_t fragment) {
  auto& ws = impl_->ws;
  ws.text(true);
  for (std::size_t at = 0; at < text.size(); at += fragment) {
    const std::size_t n = std::min(fragment, text.size() - at);
    ws.write_some(at + n == text.size(), net::buffer(text.data() + at, n));
  }
}

std::optional<Message> PageClient::next(std::chrono::milliseconds timeout) {
  if (closed_) return std::nullopt;
  auto& ws = impl_->ws;
  // Blocking reads ignore the stream's expiry: read asynchronously, for `timeout` at most.
  beast::error_code ec;
  bool done = false;
  impl_->buffer.clear();
  beast::get_lowest_layer(ws).expires_after(timeout);
  ws.async_read(impl_->buffer, [&](beast::error_code e, std::size_t) {
    ec = e;
    done = true;
  });
  impl_->ioc.restart();
  impl_->ioc.run_for(timeout + std::chrono::milliseconds(500));
  if (!done) {
    beast::get_lowest_layer(ws).close();
    impl_->ioc.restart();
    impl_->ioc.run();
  }
  if (!done || ec) {
    // A timeout leaves the stream unusable in Beast: the page counts as closed.
    closed_ = true;
    return std::nullopt;
  }
  Message m;
  m.text = ws.got_text();
  m.data = beast::buffers_to_string(impl_->buffer.data());
  if (m.text) seen_.push_back(m.data);
  return m;
}

std::optional<std::string> PageClient::wait_for(const std::string& part,
                                                std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        end - std::chrono::steady_clock::now());
    auto m = next(std::max(left, std::chrono::milliseconds(1)));
    if (!m) return std::nullopt;
    if (m->text && m->data.find(part) != std::string::npos) return m->data;
  }
  return std::nullopt;
}

}  // namespace web_test
