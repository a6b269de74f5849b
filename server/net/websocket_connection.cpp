#include "server/net/websocket_connection.h"

#include <boost/asio/post.hpp>

namespace teleop::server::net {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;

namespace {

constexpr size_t kReadChunk = 16 * 1024;

}  // namespace

template <class NextLayer>
WebsocketConnection<NextLayer>::WebsocketConnection(NextLayer&& stream,
                                                    std::shared_ptr<ServerContext> context,
                                                    Access::Grant grant, std::string address,
                                                    const std::string& session_id,
                                                    std::shared_ptr<void> slot, bool foxglove)
    : WebsocketSession(std::move(context), grant, std::move(address), session_id, foxglove),
      ws_(std::move(stream)),
      slot_(std::move(slot)),
      foxglove_subprotocol_(foxglove) {
  writer_ = WsBatchWriter::Make(context_->options.ws_direct_send, ws_, *this);
}

template <class NextLayer>
WebsocketConnection<NextLayer>::~WebsocketConnection() {
  writer_.reset();  // it refers to ws_
}

template <class NextLayer>
void WebsocketConnection<NextLayer>::Run(http::request<http::string_body> request) {
  beast::get_lowest_layer(ws_).expires_never();
  auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
  timeouts.handshake_timeout = context_->options.request_timeout;
  timeouts.idle_timeout = context_->options.ws_idle_timeout;
  // A quiet observer is kept: Beast pings at half the idle timeout and closes only a peer
  // that answers nothing (browsers answer pings by themselves).
  timeouts.keep_alive_pings = true;
  ws_.set_option(timeouts);
  ws_.set_option(websocket::stream_base::decorator(
      [foxglove = foxglove_subprotocol_](websocket::response_type& response) {
        response.set(http::field::server, "bh4-teleop");
        if (foxglove)
          response.set(http::field::sec_websocket_protocol, FoxgloveProtocol::kSubprotocol);
      }));
  // No protocol limit (Beast would close with 1009): OnRead discards an oversized message
  // chunk by chunk as it arrives and answers it with a JSON error.
  ws_.read_message_max(0);
  ws_.async_accept(request, beast::bind_front_handler(&WebsocketConnection::OnAccept, Self()));
}

template <class NextLayer>
void WebsocketConnection<NextLayer>::OnAccept(beast::error_code ec) {
  if (ec) return Fail(ec, "accept");
  Start();
  DoRead();
}

template <class NextLayer>
void WebsocketConnection<NextLayer>::DoRead() {
  ws_.async_read_some(read_buffer_, kReadChunk,
                      beast::bind_front_handler(&WebsocketConnection::OnRead, Self()));
}

template <class NextLayer>
void WebsocketConnection<NextLayer>::OnRead(beast::error_code ec, size_t) {
  if (ec) return Fail(ec, "read");
  // Read in chunks: a message over the limit is discarded as it arrives, then refused.
  if (read_buffer_.size() > context_->options.ws_message_limit) {
    oversized_ = true;
    read_buffer_.clear();
  }
  if (ws_.is_message_done()) {
    const bool was_text = ws_.next_layer().scanner().PopWasText();
    if (oversized_) {
      RefuseOversized();
    } else {
      HandleMessage(beast::buffers_to_string(read_buffer_.data()), was_text);
    }
    oversized_ = false;
    read_buffer_.clear();
    if (read_buffer_.capacity() > 4 * kReadChunk) read_buffer_.shrink_to_fit();
  }
  DoRead();
}

template <class NextLayer>
void WebsocketConnection<NextLayer>::CloseSocket() {
  asio::post(ws_.get_executor(), [self = Self()] {
    self->Fail(asio::error::operation_aborted, "stalled");
    beast::error_code ignored;
    auto& socket = beast::get_lowest_layer(self->ws_).socket();
    socket.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
    socket.close(ignored);
  });
}

template class WebsocketConnection<PlainStream>;
template class WebsocketConnection<TlsStream>;

std::shared_ptr<WebsocketSession> MakePlainWebsocketSession(asio::ip::tcp::socket&& socket,
                                                            std::shared_ptr<ServerContext> context,
                                                            bool control, bool foxglove) {
  return std::make_shared<WebsocketConnection<PlainStream>>(
      PlainStream(std::move(socket)), std::move(context),
      control ? Access::Grant::kOperator : Access::Grant::kObserver, "", "", nullptr, foxglove);
}

}  // namespace teleop::server::net
