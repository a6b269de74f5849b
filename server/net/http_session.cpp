#include "server/net/http_session.h"

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <iostream>

#include "server/net/auth.h"
#include "server/net/rest_routes.h"
#include "server/net/websocket_session.h"

namespace teleop::server::net {

namespace beast = boost::beast;
namespace http = beast::http;
namespace asio = boost::asio;

namespace {

constexpr size_t kMaxDrainBytes = 16 * 1024 * 1024;

std::string_view PathOf(std::string_view target) { return target.substr(0, target.find('?')); }

std::string_view QueryOf(std::string_view target) {
  const size_t question = target.find('?');
  return question == std::string_view::npos ? std::string_view() : target.substr(question + 1);
}

}  // namespace

HttpSession::HttpSession(asio::ip::tcp::socket&& socket, std::shared_ptr<ServerContext> context)
    : stream_(std::move(socket)), context_(std::move(context)) {
  context_->metrics.HttpConnectionOpened();
}

HttpSession::~HttpSession() { context_->metrics.HttpConnectionClosed(); }

void HttpSession::Run() {
  asio::dispatch(stream_.get_executor(),
                beast::bind_front_handler(&HttpSession::DoRead, shared_from_this()));
}

void HttpSession::DoRead() {
  parser_.emplace();
  parser_->header_limit(static_cast<std::uint32_t>(context_->options.header_limit));
  parser_->body_limit(context_->options.body_limit);
  // One deadline for the whole request, not per read: trickled bytes do not extend it.
  stream_.expires_after(context_->options.request_timeout);
  http::async_read(stream_, buffer_, *parser_,
                   beast::bind_front_handler(&HttpSession::OnRead, shared_from_this()));
}

void HttpSession::OnRead(beast::error_code ec, size_t) {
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

void HttpSession::Handle(Request request) {
  if (beast::websocket::is_upgrade(request)) return HandleUpgrade(std::move(request));
  const std::string_view path = PathOf(request.target());
  const bool api = path.starts_with("/api/v1/");
  if (api || path == "/metrics") {
    // Service calls may wait on the pipeline: run them on the worker pool.
    auto shared_request = std::make_shared<Request>(std::move(request));
    asio::post(context_->workers, [self = shared_from_this(), shared_request, api] {
      HttpResponse response;
      if (api) {
        response = HandleApi(*shared_request, *self->context_);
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

void HttpSession::HandleUpgrade(Request request) {
  const std::string_view target = request.target();
  if (PathOf(target) != "/ws")
    return Send(ErrorResponse(request, 404, "not_found", "WebSocket endpoint is /ws"));
  const std::string token = QueryValue(QueryOf(target), "token");
  bool control = false;
  if (!token.empty()) {
    if (!TokensEqual(token, context_->options.token)) {
      return Send(ErrorResponse(request, 403, "forbidden", "wrong token"));
    }
    if (!OriginAllowed(request[http::field::origin], request[http::field::host],
                       context_->options.allowed_origins)) {
      return Send(ErrorResponse(
          request, 403, "forbidden_origin",
          "control WebSocket refused from Origin " + std::string(request[http::field::origin])));
    }
    control = true;
  }
  context_->metrics.CountResponse(101);
  std::make_shared<WebsocketSession>(stream_.release_socket(), context_, control)
      ->Run(std::move(request));
}

void HttpSession::ServeStatic(const Request& request, std::string_view path) {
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
  response.set("X-Content-Type-Options", "nosniff");
  response.content_length(size);
  response.keep_alive(request.keep_alive());
  if (request.method() == http::verb::head) {
    http::response<http::empty_body> head{http::status::ok, request.version()};
    head.base() = response.base();
    return Send(std::move(head));
  }
  Send(std::move(response));
}

template <class Body>
void HttpSession::Send(http::response<Body>&& response) {
  context_->metrics.CountResponse(response.result_int());
  auto shared = std::make_shared<http::response<Body>>(std::move(response));
  response_ = shared;
  stream_.expires_after(context_->options.write_timeout);
  http::async_write(
      stream_, *shared,
      beast::bind_front_handler(&HttpSession::OnWrite, shared_from_this(), shared->keep_alive()));
}

void HttpSession::OnWrite(bool keep_alive, beast::error_code ec, size_t) {
  response_.reset();
  if (ec) return Close();
  if (!keep_alive) return Close();
  DoRead();
}

void HttpSession::Close() {
  beast::error_code ec;
  stream_.socket().shutdown(asio::ip::tcp::socket::shutdown_send, ec);
  // Lingering close: read and discard what the client still sends (e.g. the rest of
  // an oversized body) for a short while, so it can read our reply before the socket
  // closes instead of getting a reset.
  stream_.expires_after(std::chrono::seconds(2));
  Drain();
}

void HttpSession::Drain() {
  if (!drain_) drain_ = std::make_unique<std::array<char, 8192>>();
  stream_.async_read_some(asio::buffer(*drain_),
                          [self = shared_from_this()](beast::error_code ec, size_t bytes) {
                            self->drained_ += bytes;
                            if (!ec && self->drained_ < kMaxDrainBytes) self->Drain();
                          });
}

}  // namespace teleop::server::net
