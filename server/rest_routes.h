#pragma once

#include <string>

#include <boost/beast/http.hpp>
#include <nlohmann/json.hpp>

#include "server/http_context.h"

namespace teleop::server {

/// An HTTP request and response as the server handles them.
using HttpRequest = boost::beast::http::request<boost::beast::http::string_body>;
using HttpResponse = boost::beast::http::response<boost::beast::http::string_body>;

/// Whether a service only reads (observers may call it): state.get, config.get,
/// mapping.get, calibration.get, source.get, stats.get.
bool IsReadOnlyService(const std::string& service);

/// Handles a request under /api/v1/ (DESIGN.md §7): routes it to a Controller service,
/// or serves robot/urdf (package:// and relative mesh paths rewritten to
/// /api/v1/robot/files/...) and robot/files/<path> (from the URDF's folder only).
/// Mutating calls need `Authorization: Bearer TOKEN` (401 missing, 403 wrong). Errors
/// are {"error":{"code","message"}} with 400/404/405/413/503 as fitting. May block on
/// the controller: call it off the socket threads.
HttpResponse HandleApi(const HttpRequest& request, ServerContext& context);

/// A JSON response with `status` and `body`, keep-alive as `request` asks.
HttpResponse JsonResponse(const HttpRequest& request, int status, const nlohmann::json& body);

/// A JSON error response {"error":{"code":code,"message":message}}.
HttpResponse ErrorResponse(const HttpRequest& request, int status, const std::string& code,
                           const std::string& message);

/// The URDF text with every mesh filename="package://PKG/REL" or relative "REL"
/// rewritten to "/api/v1/robot/files/REL".
std::string RewriteUrdfMeshPaths(const std::string& urdf_text);

}  // namespace teleop::server
