// Fuzzes the REST JSON bodies: byte 0 picks a route under /api/v1/ (and, for the
// calibration upload, the Content-Type), the rest is the request body. The request goes
// through the real HandleApi (rest_routes.cpp) into the real TeleopSystem services
// (teleop_system_services.cpp, config/mapping/calibration parsing) with the operator token.
// Checks: every response is JSON, and every error response carries error.code.
#include <cstdio>
#include <cstdlib>

#include "server/net/rest_routes.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

namespace http = boost::beast::http;

struct FuzzRoute {
  http::verb verb;
  const char* path;
};

constexpr FuzzRoute kRoutes[] = {
    {http::verb::put, "config"},
    {http::verb::put, "mapping"},
    {http::verb::put, "source"},
    {http::verb::put, "calibration"},
    {http::verb::post, "calibration/capture"},
    {http::verb::post, "calibration/solve"},
    {http::verb::post, "calibration/save"},
    {http::verb::post, "init"},
    {http::verb::post, "estop"},
    {http::verb::post, "resume"},
    {http::verb::post, "clutch"},
    {http::verb::post, "record/start"},
    {http::verb::post, "record/stop"},
    {http::verb::get, "state"},
    {http::verb::get, "config"},
    {http::verb::get, "calibration"},
};
constexpr size_t kRouteCount = sizeof(kRoutes) / sizeof(kRoutes[0]);

[[noreturn]] void Fail(const char* what, const teleop::server::net::HttpResponse& response) {
  fprintf(stderr, "rest_body: %s (status %d): %s\n", what, response.result_int(),
          response.body().c_str());
  abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  teleop::fuzz::FuzzServer& server = teleop::fuzz::Server();
  const FuzzRoute& route = kRoutes[(data[0] & 0x3f) % kRouteCount];
  teleop::server::net::HttpRequest request{route.verb, std::string("/api/v1/") + route.path, 11};
  request.set(http::field::host, "127.0.0.1:8080");
  request.set(http::field::authorization, std::string("Bearer ") + teleop::fuzz::kToken);
  request.set(http::field::content_type, (data[0] & 0x40) ? "application/json" : "text/plain");
  request.body().assign(reinterpret_cast<const char*>(data + 1), size - 1);
  request.prepare_payload();
  const teleop::server::net::HttpResponse response = teleop::server::net::HandleApi(request, *server.context);
  const auto body = nlohmann::json::parse(response.body(), nullptr, false);
  if (body.is_discarded() || !body.is_object())
    Fail("response body is not a JSON object", response);
  if (response.result_int() >= 400 &&
      !(body.contains("error") && body["error"].is_object() && body["error"].contains("code") &&
        body["error"]["code"].is_string())) {
    Fail("error response without error.code", response);
  }
  server.controller->Reset();
  return 0;
}
