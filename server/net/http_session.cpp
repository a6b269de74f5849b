#include "server/net/http_session.h"

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <iostream>

#include "server/net/auth.h"
#include "server/net/rest_auth.h"
#include "server/net/rest_routes.h"
#include "server/net/websocket_connection.h"

namespace teleop::server::net {

namespace beast = boost::beast;
namespace http = beast::http;
namespace asio = boost::asio;

namespace {

constexpr size_t kMaxDrainBytes = 16 * 1024 * 1024;

std::string_view PathOf(std::string_view target) { return target.substr(0, target.find('?')); }

}  // namespace

template <class Stream>
HttpSession<Stream>::HttpSession(Stream&& stream, std::shared_ptr<ServerContext> context,
                                 beast::flat_buffer buffer, std::shared_ptr<void> slot)
    : stream_(std::move(stream)),
      buffer_(std::move(buffer)),
      context_(std::move(context)),
      slot_(std::move(slot)) {
  context_->metrics.HttpConnectionOpened();
  beast::error_code ec;
  const auto remote = beast::get_lowest_layer(stream_).socket().remote_endpoint(ec);
  if (!ec) client_.address = remote.address().to_string();
  client_.tls = kIsTls<Stream>;
}

template <class Stream>
HttpSession<Stream>::~HttpSession() {
  context_->metrics.HttpConnectionClosed();
}

template <class Stream>
void HttpSession<Stream>::Run() {
  if constexpr (kIsTls<Stream>) {
    beast::get_lowest_layer(stream_).expires_after(context_->options.request_timeout);
    stream_.async_handshake(
        asio::ssl::stream_base::server, buffer_.data(),
        beast::bind_front_handler(&HttpSession::OnHandshake, this->shared_from_this()));
  } else {
    asio::dispatch(stream_.get_executor(),
                   beast::bind_front_handler(&HttpSession::DoRead, this->shared_from_this()));
  }
}

template <class Stream>
void HttpSession<Stream>::OnHandshake(beast::error_code ec, size_t used) {
  if (ec) {
    // A client that does not trust the certificate ends here; nothing to answer.
    beast::error_code ignored;
    beast::get_lowest_layer(stream_).socket().close(ignored);
    return;
  }
  buffer_.consume(used);
  DoRead();
}

template <class Stream>
void HttpSession<Stream>::DoRead() {
  parser_.emplace();
  parser_->header_limit(static_cast<std::uint32_t>(context_->options.header_limit));
  parser_->body_limit(context_->options.body_limit);
  // One deadline for the whole request, not per read: trickled bytes do not extend it.
  beast::get_lowest_layer(stream_).expires_after(context_->options.request_timeout);
  http::async_read(stream_, buffer_, *parser_,
                   beast::bind_front_handler(&HttpSession::OnRead, this->shared_from_this()));
}

template <class Stream>
void HttpSession<Stream>::OnRead(beast::error_code ec, size_t) {
  if (ec == http::error::body_limit || ec == http::error::header_limit) {
    const bool body = ec == http::error::body_limit;
    Request request;
    request.version(11);
    request.keep_alive(false);
    auto response = ErrorResponse(
        request, body ? 413 : 431, body ? "too_large" : "headers_too_large",
        body ? "request body larger than " + std::to_string(context_->options.body_limit) + " bytes"
             : "request line and headers too large");
    response.keep_alive(false);
    return Send(std::move(response));
  }
  if (ec) return Close();
  Handle(parser_->release());
}

template <class Stream>
void HttpSession<Stream>::Handle(Request request) {
  host_ = std::string(request[http::field::host]);
  if (beast::websocket::is_upgrade(request)) return HandleUpgrade(std::move(request));
  const std::string_view path = PathOf(request.target());
  const bool api = path.starts_with("/api/v1/");
  if (api || path == "/metrics") {
    // Service calls may wait on the pipeline: run them on the worker pool.
    auto shared_request = std::make_shared<Request>(std::move(request));
    asio::post(context_->workers, [self = this->shared_from_this(), shared_request, api] {
      HttpResponse response;
      const Access::Check check =
          api ? Access::Check{} : Authenticate(*shared_request, *self->context_, self->client_);
      if (api) {
        response = HandleApi(*shared_request, *self->context_, self->client_);
      } else if (check.status != 200) {
        response =
            Refuse(*shared_request, *self->context_, self->client_, "/metrics", check, false);
      } else {
        nlohmann::json system_stats;
        const ServiceResult stats =
            self->context_->controller.Call("stats.get", nlohmann::json::object());
        if (stats.status == 200) system_stats = stats.body;
        response = JsonResponse(*shared_request, 200, nlohmann::json::object());
        response.set(http::field::content_type, "text/plain; version=0.0.4; charset=utf-8");
        response.body() =
            self->context_->metrics.Render(self->context_->hub->Stats(), system_stats);
        response.prepare_payload();
      }
      if (shared_request->method() == http::verb::head) response.body().clear();
      asio::post(self->stream_.get_executor(), [self, response = std::move(response)]() mutable {
        self->Send(std::move(response));
      });
    });
    return;
  }
  if (path == "/healthz") {
    auto response = JsonResponse(request, 200, {{"ok", true}});
    return Send(std::move(response));
  }
  ServeStatic(request, path);
}

namespace {

// Whether a Sec-WebSocket-Protocol header (a comma-separated list) offers `name`.
bool OffersSubprotocol(std::string_view header, std::string_view name) {
  while (!header.empty()) {
    const size_t comma = header.find(',');
    std::string_view item = header.substr(0, comma);
    while (!item.empty() && (item.front() == ' ' || item.front() == '\t')) item.remove_prefix(1);
    while (!item.empty() && (item.back() == ' ' || item.back() == '\t')) item.remove_suffix(1);
    if (item == name) return true;
    if (comma == std::string_view::npos) break;
    header.remove_prefix(comma + 1);
  }
  return false;
}

}  // namespace

template <class Stream>
void HttpSession<Stream>::HandleUpgrade(Request request) {
  const std::string_view target = request.target();
  const bool foxglove = OffersSubprotocol(request[http::field::sec_websocket_protocol],
                                          FoxgloveProtocol::kSubprotocol);
  // Foxglove clients connect to the server's root ("ws://host:port").
  if (PathOf(target) != "/ws" && !(foxglove && PathOf(target) == "/"))
    return Send(ErrorResponse(request, 404, "not_found", "WebSocket endpoint is /ws"));
  const Access::Check check = Authenticate(request, *context_, client_);
  // No credential where one is needed (401): a rosbridge connection may still authenticate
  // with the auth op; until then it receives nothing. The Foxglove protocol has no such op.
  if (check.status != 200 && (check.status != 401 || foxglove))
    return Send(Refuse(request, *context_, client_, "/ws", check, false));
  const Access::Grant grant = check.status == 401 ? Access::Grant::kNone : check.grant;
  const bool control = grant == Access::Grant::kOperator;
  if (control && !OriginAllowed(request[http::field::origin], request[http::field::host],
                                context_->options.allowed_origins)) {
    return Send(ErrorResponse(
        request, 403, "forbidden_origin",
        "control WebSocket refused from Origin " + std::string(request[http::field::origin])));
  }
  context_->metrics.CountResponse(101);
  beast::get_lowest_layer(stream_).expires_never();
  std::make_shared<WebsocketConnection<Stream>>(std::move(stream_), context_, grant,
                                                client_.address, check.session_id, std::move(slot_),
                                                foxglove)
      ->Run(std::move(request));
}

template <class Stream>
void HttpSession<Stream>::ServeStatic(const Request& request, std::string_view path) {
  if (request.method() != http::verb::get && request.method() != http::verb::head) {
    auto response = ErrorResponse(request, 405, "method_not_allowed", "static files are read-only");
    response.set(http::field::allow, "GET, HEAD");
    return Send(std::move(response));
  }
  const auto file = context_->static_files.Resolve(path);
  if (!file) return Send(ErrorResponse(request, 404, "not_found", "no file " + std::string(path)));
  http::file_body::value_type body;
  beast::error_code ec;
  body.open(file->c_str(), beast::file_mode::scan, ec);
  if (ec) return Send(ErrorResponse(request, 404, "not_found", "cannot open " + std::string(path)));
  const auto size = body.size();
  http::response<http::file_body> response{std::piecewise_construct,
                                           std::make_tuple(std::move(body)),
                                           std::make_tuple(http::status::ok, request.version())};
  response.set(http::field::server, "bh4-teleop");
  response.set(http::field::content_type, MimeType(file->string()));
  response.set(http::field::cache_control, "no-cache");
  response.content_length(size);
  response.keep_alive(request.keep_alive());
  if (request.method() == http::verb::head) {
    http::response<http::empty_body> head{http::status::ok, request.version()};
    head.base() = response.base();
    return Send(std::move(head));
  }
  Send(std::move(response));
}

template <class Stream>
template <class Body>
void HttpSession<Stream>::Send(http::response<Body>&& response) {
  context_->metrics.CountResponse(response.result_int());
  SetSecurityHeaders(response.base(), host_, context_->page_script_hashes);
  auto shared = std::make_shared<http::response<Body>>(std::move(response));
  response_ = shared;
  beast::get_lowest_layer(stream_).expires_after(context_->options.write_timeout);
  http::async_write(stream_, *shared,
                    beast::bind_front_handler(&HttpSession::OnWrite, this->shared_from_this(),
                                              shared->keep_alive()));
}

template <class Stream>
void HttpSession<Stream>::OnWrite(bool keep_alive, beast::error_code ec, size_t) {
  response_.reset();
  if (ec) return Close();
  if (!keep_alive) return Close();
  DoRead();
}

template <class Stream>
void HttpSession<Stream>::Close() {
  if constexpr (kIsTls<Stream>) {
    // close_notify, then the socket (a client gone already just times out the shutdown).
    beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(2));
    stream_.async_shutdown([self = this->shared_from_this()](beast::error_code) {
      beast::error_code ignored;
      beast::get_lowest_layer(self->stream_).socket().close(ignored);
    });
    return;
  }
  beast::error_code ec;
  beast::get_lowest_layer(stream_).socket().shutdown(asio::ip::tcp::socket::shutdown_send, ec);
  // Lingering close: read and discard what the client still sends (e.g. the rest of
  // an oversized body) for a short while, so it can read our reply before the socket
  // closes instead of getting a reset.
  beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(2));
  Drain();
}

template <class Stream>
void HttpSession<Stream>::Drain() {
  if (!drain_) drain_ = std::make_unique<std::array<char, 8192>>();
  stream_.async_read_some(asio::buffer(*drain_),
                          [self = this->shared_from_this()](beast::error_code ec, size_t bytes) {
                            self->drained_ += bytes;
                            if (!ec && self->drained_ < kMaxDrainBytes) self->Drain();
                          });
}

template class HttpSession<PlainStream>;
template class HttpSession<TlsStream>;

}  // namespace teleop::server::net
