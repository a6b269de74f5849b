#include "server/net/rest_auth.h"

#include <chrono>

#include "server/net/auth.h"

namespace teleop::server::net {

namespace http = boost::beast::http;

namespace {

std::string LeaseHeader(const HttpRequest& request) {
  const auto it = request.find("X-Control-Lease");
  return it == request.end() ? std::string() : std::string(it->value());
}

std::string SessionCookieHeader(ServerContext& context, const ClientInfo& client,
                                const std::string& value, bool clear) {
  std::string cookie = std::string(kSessionCookie) + "=" + (clear ? "" : value) +
                       "; Path=/; HttpOnly; SameSite=Strict; Max-Age=" +
                       (clear ? "0" : std::to_string(context.options.session_ttl.count()));
  if (client.tls) cookie += "; Secure";
  return cookie;
}

int64_t WallNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

std::string CookieValue(std::string_view header, std::string_view name) {
  while (!header.empty()) {
    const size_t semicolon = header.find(';');
    std::string_view pair = header.substr(0, semicolon);
    while (!pair.empty() && pair.front() == ' ') pair.remove_prefix(1);
    const size_t eq = pair.find('=');
    if (eq != std::string_view::npos && pair.substr(0, eq) == name)
      return std::string(pair.substr(eq + 1));
    if (semicolon == std::string_view::npos) break;
    header.remove_prefix(semicolon + 1);
  }
  return {};
}

std::string_view QueryOf(std::string_view target) {
  const size_t question = target.find('?');
  return question == std::string_view::npos ? std::string_view() : target.substr(question + 1);
}

Access::Check Authenticate(const HttpRequest& request, ServerContext& context,
                           const ClientInfo& client) {
  std::string token = BearerToken(request[http::field::authorization]);
  if (token.empty() && (client.tls || IsLoopbackAddress(context.options.bind)))
    token = QueryValue(QueryOf(request.target()), "token");
  const std::string session =
      token.empty() ? CookieValue(request[http::field::cookie], kSessionCookie) : std::string();
  Access::Check check = context.access.Authenticate(client.address, token, session, WallNowNs());
  if (!check.session_id.empty() &&
      !OriginAllowed(request[http::field::origin], request[http::field::host],
                     context.options.allowed_origins)) {
    check = {};
    check.status = 403;
    check.message = "session cookie sent from another origin (" +
                    std::string(request[http::field::origin]) + ")";
  }
  return check;
}

HttpResponse Refuse(const HttpRequest& request, ServerContext& context, const ClientInfo& client,
                    const std::string& what, const Access::Check& check, bool needs_operator) {
  int status = check.status;
  std::string code = status == 429 ? "too_many_attempts" : "forbidden";
  std::string message = check.message;
  if (status == 200) {  // authenticated, but as an observer (or as no one)
    const bool anonymous = check.grant == Access::Grant::kNone || !check.by_token;
    status = anonymous && check.session_id.empty() ? 401 : 403;
    message = status == 401 ? "this call needs 'Authorization: Bearer TOKEN'"
                            : "'" + what + "' needs the operator role";
  }
  if (status == 401) {
    code = "unauthorized";
    if (message.empty()) message = "this call needs 'Authorization: Bearer TOKEN'";
  }
  (void)needs_operator;
  AuditRefusal(context, client.address, what, "rest", status, message);
  auto response = ErrorResponse(request, status, code, message);
  if (status == 401) response.set(http::field::www_authenticate, "Bearer realm=\"bh4-teleop\"");
  if (status == 429) response.set(http::field::retry_after, std::to_string(check.retry_after_s));
  return response;
}

Caller RestCaller(const HttpRequest& request, const Access::Check& check,
                  const ClientInfo& client) {
  Caller caller;
  caller.role = Access::RoleOf(check.grant).value_or(Role::kObserver);
  caller.address = client.address;
  caller.transport = "rest";
  const std::string role(RoleName(caller.role));
  const std::string lease = LeaseHeader(request);
  if (!lease.empty()) {
    caller.id = "lease:" + lease;
    caller.label = role + " script lease " + lease.substr(0, 8) + " (" + client.address + ")";
  } else if (!check.session_id.empty()) {
    caller.id = "session:" + check.session_id;
    caller.label = role + " browser " + check.session_id.substr(0, 6) + " (" + client.address + ")";
  } else {
    caller.id = "call:" + client.address;
    caller.label = role + " REST call (" + client.address + ")";
  }
  return caller;
}

HttpResponse HandleSession(const HttpRequest& request, const ServiceSpec& spec,
                           ServerContext& context, const ClientInfo& client) {
  if (spec.name == "session.logout") {
    const std::string session = CookieValue(request[http::field::cookie], kSessionCookie);
    const bool ended = !session.empty() && context.access.EndSession(session, WallNowNs());
    if (ended) context.audit.Append({{"event", "logout"}, {"client", client.address}});
    auto response = JsonResponse(request, 200, {{"ended", ended}});
    response.set(http::field::set_cookie, SessionCookieHeader(context, client, "", true));
    return response;
  }
  const auto body = nlohmann::json::parse(request.body(), nullptr, false);
  if (!body.is_object() || !body.contains("token") || !body["token"].is_string() ||
      body["token"].get<std::string>().empty()) {
    return ErrorResponse(request, 400, "bad_request", "body must be {\"token\": \"...\"}");
  }
  if (!OriginAllowed(request[http::field::origin], request[http::field::host],
                     context.options.allowed_origins)) {
    return ErrorResponse(
        request, 403, "forbidden_origin",
        "session refused from Origin " + std::string(request[http::field::origin]));
  }
  const std::string token = body["token"];
  const int64_t now = WallNowNs();
  const Access::Check check = context.access.Authenticate(client.address, token, "", now);
  if (check.status != 200 || !check.by_token)
    return Refuse(request, context, client, spec.name, check, false);
  const std::string value = context.access.StartSession(check.grant, now);
  const std::string role(RoleName(Access::RoleOf(check.grant).value_or(Role::kObserver)));
  context.audit.Append({{"event", "login"}, {"role", role}, {"client", client.address}});
  auto response = JsonResponse(request, 200, {{"role", role}});
  response.set(http::field::set_cookie, SessionCookieHeader(context, client, value, false));
  return response;
}

}  // namespace teleop::server::net
