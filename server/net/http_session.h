#pragma once

#include <array>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <memory>
#include <optional>

#include "server/net/http_context.h"
#include "server/net/rest_routes.h"
#include "server/net/streams.h"

namespace teleop::server::net {

/// Starts serving an accepted connection (on its own strand): an HttpSession<PlainStream>,
/// or with TLS configured, after the client's first bytes, an HttpSession<TlsStream> (a
/// client speaking plain HTTP to the TLS port gets one 400 response and is closed).
void StartHttpConnection(boost::asio::ip::tcp::socket&& socket,
                         std::shared_ptr<ServerContext> context);

/// One HTTP connection over `Stream` (PlainStream or TlsStream): reads requests (header and
/// body limited), serves static files, /healthz, /metrics and /api/v1/ (service calls run on
/// the worker pool, never on the socket threads), and hands WebSocket upgrades at /ws to a
/// WebsocketConnection<Stream> with the role their ?token= earns (control also needs an
/// allowed Origin). Defined for PlainStream and TlsStream.
template <class Stream>
class HttpSession : public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  /// Takes an accepted connection (on its own strand), the bytes already read from it and
  /// its `slot` (its count against its address, released with the last holder).
  HttpSession(Stream&& stream, std::shared_ptr<ServerContext> context,
              boost::beast::flat_buffer buffer, std::shared_ptr<void> slot = nullptr);
  ~HttpSession();
  /// Starts the TLS handshake, if any, then reads the first request.
  void Run();

 private:
  using Request = boost::beast::http::request<boost::beast::http::string_body>;

  void OnHandshake(boost::beast::error_code ec, size_t used);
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

  Stream stream_;
  boost::beast::flat_buffer buffer_;
  std::shared_ptr<ServerContext> context_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  ClientInfo client_;
  std::shared_ptr<void> slot_;
  std::string host_;                // Host of the request being answered (for the CSP)
  std::shared_ptr<void> response_;  // keeps the response being written alive
  std::unique_ptr<std::array<char, 8192>> drain_;
  size_t drained_ = 0;
};

}  // namespace teleop::server::net
