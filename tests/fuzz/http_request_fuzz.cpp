// Fuzzes HTTP request handling: the input bytes are a raw HTTP/1.1 stream, parsed by
// beast::http::request_parser with the server's header and body limits, then routed as
// HttpSession::Handle routes (http_session.cpp): WebSocket upgrade checks (path, ?token=,
// Origin), /api/v1/ through the real HandleApi into the in-process TeleopSystem,
// /metrics, /healthz, and static files through the real StaticFiles::Resolve (then
// opened as the session opens them). Several pipelined requests per input are handled.
// Checks: a resolved static file lies inside the web folder.
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "server/net/auth.h"
#include "server/net/rest_routes.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

namespace beast = boost::beast;
namespace http = beast::http;
using teleop::server::net::HttpRequest;
using teleop::server::net::ServerContext;

std::string_view PathOf(std::string_view target) { return target.substr(0, target.find('?')); }

std::string_view QueryOf(std::string_view target) {
  const size_t question = target.find('?');
  return question == std::string_view::npos ? std::string_view() : target.substr(question + 1);
}

/// As HttpSession::HandleUpgrade, up to the point where the socket would be handed over.
int HandleUpgrade(const HttpRequest& request, ServerContext& context) {
  const std::string_view target = request.target();
  if (PathOf(target) != "/ws") return 404;
  const std::string token = teleop::server::net::QueryValue(QueryOf(target), "token");
  if (token.empty()) return 101;
  if (!teleop::server::net::TokensEqual(token, context.options.token)) return 403;
  if (!teleop::server::net::OriginAllowed(request[http::field::origin], request[http::field::host],
                                     context.options.allowed_origins)) {
    return 403;
  }
  return 101;
}

void ServeStatic(const HttpRequest& request, std::string_view path, ServerContext& context) {
  if (request.method() != http::verb::get && request.method() != http::verb::head) return;
  const auto file = context.static_files.Resolve(path);
  if (!file) return;
  const auto root = std::filesystem::weakly_canonical(context.static_files.web_dir()).string();
  const auto resolved = std::filesystem::weakly_canonical(*file).string();
  if (!resolved.starts_with(root + "/")) {
    fprintf(stderr, "http_request: '%.*s' resolved outside the web folder: %s\n",
            static_cast<int>(path.size()), path.data(), resolved.c_str());
    abort();
  }
  http::file_body::value_type body;
  beast::error_code ec;
  body.open(file->c_str(), beast::file_mode::scan, ec);
  (void)teleop::server::net::MimeType(file->string());
}

/// As HttpSession::Handle, minus the socket.
void Handle(const HttpRequest& request, ServerContext& context) {
  if (beast::websocket::is_upgrade(request)) {
    HandleUpgrade(request, context);
    return;
  }
  const std::string_view path = PathOf(request.target());
  if (path.starts_with("/api/v1/")) {
    teleop::server::net::HandleApi(request, context);
    return;
  }
  if (path == "/metrics") {
    const auto stats = context.controller.Call("stats.get", nlohmann::json::object());
    context.metrics.Render(context.hub->Stats(),
                           stats.status == 200 ? stats.body : nlohmann::json());
    return;
  }
  if (path == "/healthz") return;
  ServeStatic(request, path, context);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  teleop::fuzz::FuzzServer& server = teleop::fuzz::Server();
  ServerContext& context = *server.context;
  beast::flat_buffer buffer;
  if (size > 0) {
    auto space = buffer.prepare(size);
    std::memcpy(space.data(), data, size);
    buffer.commit(size);
  }
  for (int requests = 0; requests < 8; ++requests) {
    http::request_parser<http::string_body> parser;
    parser.header_limit(static_cast<std::uint32_t>(context.options.header_limit));
    parser.body_limit(context.options.body_limit);
    parser.eager(true);
    beast::error_code ec;
    while (!parser.is_done()) {
      const size_t used = buffer.size() > 0 ? parser.put(buffer.data(), ec) : 0;
      buffer.consume(used);
      if (buffer.size() == 0 && (ec == http::error::need_more || !ec) && !parser.is_done()) {
        if (!parser.got_some()) break;  // closed before sending anything: nothing to answer
        ec = {};
        parser.put_eof(ec);  // the client closed: what was sent is all there is
        if (!ec && !parser.is_done()) ec = http::error::partial_message;
      }
      if (ec == http::error::need_more && used > 0) ec = {};
      if (ec) break;
      if (used == 0 && !parser.is_done()) {
        ec = http::error::partial_message;
        break;
      }
    }
    if (ec || !parser.is_done()) break;  // 413/431 replies and closes, anything else closes
    const HttpRequest request = parser.release();
    Handle(request, context);
    if (!request.keep_alive() || buffer.size() == 0) break;
  }
  server.controller->Reset();
  return 0;
}
