#include "server/net/rest_routes.h"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <variant>
#include <vector>

#include "server/api/services.h"
#include "server/net/auth.h"
#include "server/net/rest_auth.h"
#include "server/net/service_calls.h"

namespace teleop::server::net {

namespace http = boost::beast::http;

namespace {

constexpr std::string_view kPrefix = "/api/v1/";
constexpr std::string_view kFilesPrefix = "robot/files/";

constexpr std::string_view kUrdfPath = "robot/urdf";

/// The table's method for an HTTP verb (HEAD is served as GET), or nullopt.
std::optional<HttpMethod> TableMethod(http::verb verb) {
  switch (verb) {
    case http::verb::get:
    case http::verb::head:
      return HttpMethod::kGet;
    case http::verb::put:
      return HttpMethod::kPut;
    case http::verb::post:
      return HttpMethod::kPost;
    case http::verb::delete_:
      return HttpMethod::kDelete;
    default:
      return std::nullopt;
  }
}

http::verb BeastVerb(HttpMethod method) {
  switch (method) {
    case HttpMethod::kGet:
      return http::verb::get;
    case HttpMethod::kPut:
      return http::verb::put;
    case HttpMethod::kPost:
      return http::verb::post;
    case HttpMethod::kDelete:
      return http::verb::delete_;
  }
  return http::verb::unknown;
}

/// The Allow header for the services at one path, in Beast's verb order ("GET, PUT").
std::string AllowHeader(const std::vector<const ServiceSpec*>& services) {
  std::vector<http::verb> verbs;
  for (const ServiceSpec* spec : services) verbs.push_back(BeastVerb(spec->method));
  std::sort(verbs.begin(), verbs.end());
  std::string allow;
  for (const http::verb verb : verbs) {
    if (!allow.empty()) allow += ", ";
    allow += std::string(http::to_string(verb));
  }
  return allow;
}

HttpResponse MethodNotAllowed(const HttpRequest& request, const std::string& message,
                              const std::string& allow) {
  auto response = ErrorResponse(request, 405, "method_not_allowed", message);
  response.set(http::field::allow, allow);
  return response;
}

std::optional<std::string> ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

HttpResponse TextResponse(const HttpRequest& request, int status, std::string body,
                          const std::string& type) {
  HttpResponse response{static_cast<http::status>(status), request.version()};
  response.set(http::field::server, "bh4-teleop");
  response.set(http::field::content_type, type);
  response.set(http::field::cache_control, "no-store");
  response.keep_alive(request.keep_alive());
  response.body() = std::move(body);
  response.prepare_payload();
  return response;
}

HttpResponse ServeRobot(const HttpRequest& request, const std::string& path,
                        ServerContext& context) {
  const std::filesystem::path urdf = context.controller.RobotUrdfPath();
  if (path == "robot/urdf") {
    const auto text = ReadFile(urdf);
    if (!text)
      return ErrorResponse(request, 404, "not_found", "robot URDF not readable: " + urdf.string());
    return TextResponse(request, 200, RewriteUrdfMeshPaths(*text), "application/xml");
  }
  const std::string relative = path.substr(kFilesPrefix.size());
  const auto file = ResolveUnder(urdf.parent_path(), relative);
  if (!file) return ErrorResponse(request, 404, "not_found", "no robot file '" + relative + "'");
  const auto bytes = ReadFile(*file);
  if (!bytes) return ErrorResponse(request, 404, "not_found", "robot file not readable");
  return TextResponse(request, 200, *bytes, MimeType(file->string()));
}

/// The service args for a request body, or an error response.
std::variant<nlohmann::json, HttpResponse> BodyArgs(const HttpRequest& request, BodyKind kind) {
  const std::string& body = request.body();
  if (kind == BodyKind::kYaml) {
    if (request[http::field::content_type].starts_with("application/json")) {
      if (JsonNestingDepth(body) > kMaxJsonDepth) {
        return ErrorResponse(
            request, 400, "too_deep",
            "request body nests deeper than " + std::to_string(kMaxJsonDepth) + " levels");
      }
      const auto parsed = nlohmann::json::parse(body, nullptr, false);
      if (parsed.is_object() && parsed.contains("yaml")) return parsed;
    }
    return nlohmann::json{{"yaml", body}};
  }
  if (body.find_first_not_of(" \t\r\n") == std::string::npos) return nlohmann::json::object();
  if (JsonNestingDepth(body) > kMaxJsonDepth) {
    return ErrorResponse(
        request, 400, "too_deep",
        "request body nests deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  }
  auto parsed = nlohmann::json::parse(body, nullptr, false);
  if (parsed.is_discarded())
    return ErrorResponse(request, 400, "bad_json", "request body is not valid JSON");
  if (!parsed.is_object())
    return ErrorResponse(request, 400, "bad_request", "request body must be a JSON object");
  return parsed;
}

}  // namespace

size_t JsonNestingDepth(std::string_view text) {
  size_t depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

bool IsValidUtf8(std::string_view text) {
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const auto* end = p + text.size();
  while (p < end) {
    const unsigned char c = *p;
    if (c < 0x80) {
      ++p;
      continue;
    }
    int extra = 0;
    uint32_t code = 0, min = 0;
    if (c >= 0xC2 && c <= 0xDF)
      extra = 1, code = c & 0x1F, min = 0x80;
    else if (c >= 0xE0 && c <= 0xEF)
      extra = 2, code = c & 0x0F, min = 0x800;
    else if (c >= 0xF0 && c <= 0xF4)
      extra = 3, code = c & 0x07, min = 0x10000;
    else
      return false;
    if (end - p <= extra) return false;
    for (int i = 1; i <= extra; ++i) {
      if ((p[i] & 0xC0) != 0x80) return false;
      code = (code << 6) | (p[i] & 0x3F);
    }
    if (code < min || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return false;
    p += extra + 1;
  }
  return true;
}

HttpResponse JsonResponse(const HttpRequest& request, int status, const nlohmann::json& body) {
  return TextResponse(request, status,
                      body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                      "application/json");
}

HttpResponse ErrorResponse(const HttpRequest& request, int status, const std::string& code,
                           const std::string& message) {
  return JsonResponse(request, status, {{"error", {{"code", code}, {"message", message}}}});
}

std::string RewriteUrdfMeshPaths(const std::string& urdf_text) {
  static const std::regex kFilename(R"re(filename\s*=\s*"([^"]*)")re");
  std::string out;
  auto begin = std::sregex_iterator(urdf_text.begin(), urdf_text.end(), kFilename);
  size_t last = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    const std::smatch& match = *it;
    std::string target = match[1].str();
    std::string rewritten;
    if (target.starts_with("package://")) {
      const size_t slash = target.find('/', 10);
      rewritten = slash == std::string::npos ? "" : target.substr(slash + 1);
    } else if (target.find("://") == std::string::npos && !target.starts_with("/")) {
      rewritten = target;
    }
    out.append(urdf_text, last, static_cast<size_t>(match.position(0)) - last);
    if (rewritten.empty()) {
      out += match[0].str();
    } else {
      out += "filename=\"/api/v1/robot/files/" + rewritten + "\"";
    }
    last = static_cast<size_t>(match.position(0) + match.length(0));
  }
  out.append(urdf_text, last);
  return out;
}

HttpResponse HandleApi(const HttpRequest& request, ServerContext& context,
                       const ClientInfo& client) {
  const std::string_view target = request.target();
  const std::string path(target.substr(kPrefix.size(), target.find('?') - kPrefix.size()));
  const http::verb method =
      request.method() == http::verb::head ? http::verb::get : request.method();
  if (path.starts_with(kFilesPrefix) || path == kUrdfPath) {
    const Access::Check check = Authenticate(request, context, client);
    if (check.status != 200) return Refuse(request, context, client, path, check, false);
  }
  if (path.starts_with(kFilesPrefix)) {
    if (method != http::verb::get)
      return MethodNotAllowed(request, "robot files are read-only", "GET");
    return ServeRobot(request, path, context);
  }
  if (path == kUrdfPath) {
    if (method != http::verb::get) {
      return MethodNotAllowed(
          request, std::string(request.method_string()) + " not allowed on /api/v1/" + path, "GET");
    }
    return ServeRobot(request, path, context);
  }
  const auto at_path = ServicesAtPath(path);
  if (at_path.empty())
    return ErrorResponse(request, 404, "not_found", "no endpoint /api/v1/" + path);
  const auto table_method = TableMethod(method);
  std::string path_id;
  const ServiceSpec* spec =
      table_method ? FindServiceByHttp(*table_method, path, &path_id) : nullptr;
  if (spec == nullptr) {
    return MethodNotAllowed(
        request, std::string(request.method_string()) + " not allowed on /api/v1/" + path,
        AllowHeader(at_path));
  }
  if (spec->name == "session.login" || spec->name == "session.logout")
    return HandleSession(request, *spec, context, client);
  const Access::Check check = Authenticate(request, context, client);
  if (check.status != 200 ||
      (spec->role == Role::kOperator && check.grant != Access::Grant::kOperator)) {
    return Refuse(request, context, client, spec->name, check, spec->role == Role::kOperator);
  }
  auto args = BodyArgs(request, spec->body);
  if (auto* error = std::get_if<HttpResponse>(&args)) return std::move(*error);
  nlohmann::json call_args = std::get<nlohmann::json>(args);
  if (!path_id.empty()) call_args["id"] = path_id;  // "grasps/{id}": the path's segment wins
  if (spec->name == "audit.get") {
    const std::string limit = QueryValue(QueryOf(target), "limit");
    if (!limit.empty()) {
      try {
        call_args["limit"] = std::stoll(limit);
      } catch (const std::exception&) {
        return ErrorResponse(request, 400, "bad_request", "'limit' must be an integer");
      }
    }
  }
  const ServiceResult result =
      CallService(*spec, call_args, RestCaller(request, check, client), context);
  if (spec->name == "stats.get") {
    nlohmann::json body = result.status == 200 ? result.body : nlohmann::json::object();
    body["network"] = context.hub->Stats();
    return JsonResponse(request, 200, body);
  }
  return JsonResponse(request, result.status, result.body);
}

}  // namespace teleop::server::net
