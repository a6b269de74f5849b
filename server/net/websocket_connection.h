#pragma once

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <memory>

#include "server/net/http_context.h"
#include "server/net/streams.h"
#include "server/net/websocket_session.h"
#include "server/net/ws_framing.h"

namespace teleop::server::net {

/// The WebSocket connection of a WebsocketSession over `NextLayer`: PlainStream (ws://) or
/// TlsStream (wss://, the TLS handshake already done by the HTTP session). It accepts the
/// upgrade, reads client messages in chunks (an oversized one is discarded as it arrives)
/// and owns the stream its WsBatchWriter writes to. Defined for PlainStream and TlsStream.
template <class NextLayer>
class WebsocketConnection final : public WebsocketSession {
 public:
  /// Takes the stream of an upgraded HTTP connection; `grant`, `address` and `session_id`
  /// as for WebsocketSession; `slot` is released with it (the connection's count against
  /// its address); `foxglove`: the client asked for the Foxglove subprotocol (the handshake
  /// accepts it).
  WebsocketConnection(NextLayer&& stream, std::shared_ptr<ServerContext> context,
                      Access::Grant grant, std::string address = "",
                      const std::string& session_id = "", std::shared_ptr<void> slot = nullptr,
                      bool foxglove = false);
  ~WebsocketConnection() override;

  /// Accepts the upgrade `request` and starts reading.
  void Run(boost::beast::http::request<boost::beast::http::string_body> request);

 private:
  void OnAccept(boost::beast::error_code ec);
  void DoRead();
  void OnRead(boost::beast::error_code ec, size_t bytes);
  void CloseSocket() override;
  std::shared_ptr<WebsocketConnection> Self() {
    return std::static_pointer_cast<WebsocketConnection>(shared_from_this());
  }

  WsStream<NextLayer> ws_;
  boost::beast::flat_buffer read_buffer_;
  bool oversized_ = false;
  std::shared_ptr<void> slot_;
  const bool foxglove_subprotocol_;
};

/// A session over a plain TCP socket (tests and fuzzing drive HandleMessage through it);
/// `foxglove`: it speaks the Foxglove protocol.
std::shared_ptr<WebsocketSession> MakePlainWebsocketSession(boost::asio::ip::tcp::socket&& socket,
                                                            std::shared_ptr<ServerContext> context,
                                                            bool control, bool foxglove = false);

}  // namespace teleop::server::net
