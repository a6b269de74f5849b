#pragma once

#include <array>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <memory>
#include <optional>

#include "server/net/http_context.h"

namespace teleop::server::net {

/// One HTTP connection: reads requests (header and body limited), serves static files,
/// /healthz, /metrics and /api/v1/ (service calls run on the worker pool, never on the
/// socket threads), and hands WebSocket upgrades at /ws to a WebsocketSession with the
/// role their ?token= earns (control also needs an allowed Origin).
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  /// Takes an accepted socket (on its own strand).
  HttpSession(boost::asio::ip::tcp::socket&& socket, std::shared_ptr<ServerContext> context);
  ~HttpSession();
  /// Starts reading the first request.
  void Run();

 private:
  using Request = boost::beast::http::request<boost::beast::http::string_body>;

  void DoRead();
  void OnRead(boost::beast::error_code ec, size_t bytes);
  void Handle(Request request);
  void HandleUpgrade(Request request);
  void ServeStatic(const Request& request, std::string_view path);
  template <class Body>
  void Send(boost::beast::http::response<Body>&& response);
  void OnWrite(bool keep_alive, boost::beast::error_code ec, size_t bytes);
  void Close();
  void Drain();

  boost::beast::tcp_stream stream_;
  boost::beast::flat_buffer buffer_;
  std::shared_ptr<ServerContext> context_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  std::shared_ptr<void> response_;  // keeps the response being written alive
  std::unique_ptr<std::array<char, 8192>> drain_;
  size_t drained_ = 0;
};

}  // namespace teleop::server::net
