#pragma once

// Authentication of REST requests and WebSocket upgrades, and the browser session endpoints
// (DESIGN.md §7).

#include <string>
#include <string_view>

#include "server/api/services.h"
#include "server/net/access.h"
#include "server/net/rest_routes.h"
#include "server/net/service_calls.h"

namespace teleop::server::net {

/// The session cookie's name.
inline constexpr std::string_view kSessionCookie = "bh4_session";

/// The value of cookie `name` in a Cookie header ("a=1; bh4_session=x"), or empty.
std::string CookieValue(std::string_view cookie_header, std::string_view name);

/// The query string of a request target ("/ws?token=x" -> "token=x"), or empty.
std::string_view QueryOf(std::string_view target);

/// The credentials of a request: a bearer token, else `?token=` (accepted over TLS or on a
/// loopback-bound server only: elsewhere it would cross the network in a URL), else the
/// session cookie; checked by Access::Authenticate. A cookie-authenticated request must also
/// pass the Origin check (403 otherwise: SameSite does not separate the ports of one host).
Access::Check Authenticate(const HttpRequest& request, ServerContext& context,
                           const ClientInfo& client);

/// The error response for a failed `check` of a request for `what` (a service or path;
/// `needs_operator`: the operator role was needed), audited: 401 with WWW-Authenticate,
/// 403, or 429 with Retry-After.
HttpResponse Refuse(const HttpRequest& request, ServerContext& context, const ClientInfo& client,
                    const std::string& what, const Access::Check& check, bool needs_operator);

/// The Caller of a REST request that passed `check`: a lease identity from X-Control-Lease,
/// else the browser session's, else one for this call only.
Caller RestCaller(const HttpRequest& request, const Access::Check& check, const ClientInfo& client);

/// POST /api/v1/session {"token"} (a cookie for the token's role: HttpOnly, SameSite=Strict,
/// Secure under TLS) and POST /api/v1/session/logout (the cookie's session ended, the cookie
/// cleared).
HttpResponse HandleSession(const HttpRequest& request, const ServiceSpec& spec,
                           ServerContext& context, const ClientInfo& client);

}  // namespace teleop::server::net
