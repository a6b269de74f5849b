// How an accepted connection starts: plain HTTP, or TLS told apart by its first bytes.
#include <boost/asio/dispatch.hpp>
#include <boost/beast/core/detect_ssl.hpp>
#include <boost/beast/http.hpp>

#include "server/net/http_session.h"

namespace teleop::server::net {

namespace beast = boost::beast;
namespace http = beast::http;
namespace asio = boost::asio;

namespace {

/// Reads a connection's first bytes: a TLS ClientHello goes on as HttpSession<TlsStream>;
/// anything else gets one plain-text 400 saying the port speaks HTTPS.
class TlsDetector : public std::enable_shared_from_this<TlsDetector> {
 public:
  TlsDetector(asio::ip::tcp::socket&& socket, std::shared_ptr<ServerContext> context,
              std::shared_ptr<void> slot)
      : stream_(std::move(socket)), context_(std::move(context)), slot_(std::move(slot)) {}

  void Run() {
    asio::dispatch(stream_.get_executor(), [self = shared_from_this()] {
      self->stream_.expires_after(self->context_->options.request_timeout);
      beast::async_detect_ssl(self->stream_, self->buffer_,
                              beast::bind_front_handler(&TlsDetector::OnDetect, self));
    });
  }

 private:
  void OnDetect(beast::error_code ec, bool tls) {
    if (ec) return;  // closed or timed out before saying anything
    if (tls) {
      std::make_shared<HttpSession<TlsStream>>(TlsStream(std::move(stream_), *context_->tls),
                                               context_, std::move(buffer_), std::move(slot_))
          ->Run();
      return;
    }
    context_->metrics.CountResponse(400);
    refusal_ = std::make_shared<http::response<http::string_body>>(http::status::bad_request, 11);
    refusal_->set(http::field::server, "bh4-teleop");
    refusal_->set(http::field::content_type, "text/plain; charset=utf-8");
    refusal_->keep_alive(false);
    refusal_->body() = "This port speaks HTTPS only: open https:// instead of http://.\n";
    refusal_->prepare_payload();
    stream_.expires_after(context_->options.write_timeout);
    http::async_write(stream_, *refusal_, [self = shared_from_this()](beast::error_code, size_t) {
      beast::error_code ignored;
      self->stream_.socket().shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
      self->stream_.socket().close(ignored);
    });
  }

  PlainStream stream_;
  beast::flat_buffer buffer_;
  std::shared_ptr<ServerContext> context_;
  std::shared_ptr<http::response<http::string_body>> refusal_;
  std::shared_ptr<void> slot_;
};

}  // namespace

void StartHttpConnection(asio::ip::tcp::socket&& socket, std::shared_ptr<ServerContext> context) {
  beast::error_code ec;
  const auto remote = socket.remote_endpoint(ec);
  const std::string address = ec ? std::string() : remote.address().to_string();
  if (!context->access.AdmitConnection(address)) {
    // Over the per-address limit: closed at once, before reading anything.
    socket.close(ec);
    return;
  }
  std::shared_ptr<void> slot(
      nullptr, [context, address](void*) { context->access.ReleaseConnection(address); });
  if (context->tls) {
    std::make_shared<TlsDetector>(std::move(socket), std::move(context), std::move(slot))->Run();
    return;
  }
  std::make_shared<HttpSession<PlainStream>>(PlainStream(std::move(socket)), std::move(context),
                                             beast::flat_buffer(), std::move(slot))
      ->Run();
}

}  // namespace teleop::server::net
