#pragma once

#include <boost/beast/http.hpp>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "server/net/http_context.h"

namespace teleop::server::net {

/// Where a request comes from: the client's IP address and whether it came over TLS.
struct ClientInfo {
  std::string address;
  bool tls = false;
};

/// An HTTP request and response as the server handles them.
using HttpRequest = boost::beast::http::request<boost::beast::http::string_body>;
using HttpResponse = boost::beast::http::response<boost::beast::http::string_body>;

/// Deepest JSON nesting accepted in a REST body or a WebSocket message ("too_deep" beyond).
inline constexpr size_t kMaxJsonDepth = 64;

/// Deepest nesting of arrays/objects in JSON `text` (brackets inside strings ignored),
/// found by a linear scan without parsing: bound it before nlohmann::json::parse, whose
/// values copy, dump and compare recursively.
size_t JsonNestingDepth(std::string_view text);

/// Whether `text` is well-formed UTF-8 (no overlong forms, surrogates or code points
/// beyond U+10FFFF).
bool IsValidUtf8(std::string_view text);

/// Handles a request under /api/v1/ (DESIGN.md §7): routes it to a Controller service by
/// the service table (server/api/services.h: method, path, body kind, role), or serves robot/urdf
/// (package:// and relative mesh paths rewritten to /api/v1/robot/files/...) and robot/files/<path>
/// (from the URDF's folder only). Operator services need `Authorization: Bearer TOKEN` (401
/// missing, 403 wrong). Errors are {"error":{"code","message"}} with 400/404/405/413/503 as
/// fitting. May block on the controller: call it off the socket threads.
HttpResponse HandleApi(const HttpRequest& request, ServerContext& context,
                       const ClientInfo& client = {});

/// A JSON response with `status` and `body`, keep-alive as `request` asks.
HttpResponse JsonResponse(const HttpRequest& request, int status, const nlohmann::json& body);

/// A JSON error response {"error":{"code":code,"message":message}}.
HttpResponse ErrorResponse(const HttpRequest& request, int status, const std::string& code,
                           const std::string& message);

/// The URDF text with every mesh filename="package://PKG/REL" or relative "REL"
/// rewritten to "/api/v1/robot/files/REL".
std::string RewriteUrdfMeshPaths(const std::string& urdf_text);

}  // namespace teleop::server::net
