#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "server/api/services.h"
#include "server/net/http_server.h"
#include "server/net/rest_routes.h"
#include "tests/support/http_client_test.h"

namespace teleop::server::net {
namespace {

namespace fs = std::filesystem;
using testing::FakeController;
using testing::Request;
using Verb = testing::http::verb;

constexpr const char* kToken = "0123456789abcdef0123456789abcdef";

/// The server with a fake controller and a small robot folder made by the test.
class HttpApi : public ::testing::Test {
 protected:
  void SetUp() override {
    robot_ = fs::temp_directory_path() / ("teleop_http_api_" + std::to_string(::getpid()));
    fs::remove_all(robot_);
    fs::create_directories(robot_ / "hand/meshes");
    std::ofstream(robot_ / "hand/meshes/palm.stl") << "solid palm\nendsolid palm\n";
    std::ofstream(robot_ / "secret.txt") << "secret";
    std::ofstream(robot_ / "hand/hand.urdf")
        << R"(<robot name="h"><link name="palm"><visual><geometry><mesh filename="package://hand_description/meshes/palm.stl"/></geometry></visual>)"
        << R"(<visual><geometry><mesh filename="meshes/palm.stl"/></geometry></visual></link></robot>)";
    served_.controller().urdf_path = (robot_ / "hand/hand.urdf").string();
  }
  void TearDown() override { fs::remove_all(robot_); }
  testing::Reply Call(Verb verb, const std::string& path, const std::string& body = "",
                      const std::string& token = kToken,
                      std::map<std::string, std::string> headers = {}) {
    headers["Content-Type"] = "application/json";
    if (!token.empty()) headers["Authorization"] = "Bearer " + token;
    return Request(served_.port(), verb, "/api/v1/" + path, body, headers);
  }

  fs::path robot_;
  // Many wrong tokens on purpose: no attempt limit in these tests (tests/net/control_test.cpp
  // tests it).
  static net::ServerOptions Options() {
    net::ServerOptions options = testing::WithToken(kToken);
    options.max_failed_auth = 1000000;
    return options;
  }
  testing::FakeServed served_{Options()};
  FakeController& controller_ = served_.controller();
};

struct Endpoint {
  Verb verb;
  std::string path;
  std::string service;
  std::string body;
};

const std::vector<Endpoint>& Mutating() {
  static const std::vector<Endpoint> kAll = {
      {Verb::put, "config", "config.put", R"({"filter":{}})"},
      {Verb::post, "config/save", "config.save", R"({"path":"/tmp/c.json"})"},
      {Verb::put, "mapping", "mapping.put", R"({"k":{"index":1.2}})"},
      {Verb::put, "source", "source.put", R"({"source":"synthetic:pinch"})"},
      {Verb::put, "calibration", "calibration.put", "%YAML:1.0\n---\nrms: 0.1\n"},
      {Verb::post, "calibration/capture", "calibration.capture", ""},
      {Verb::post, "calibration/solve", "calibration.solve", ""},
      {Verb::post, "calibration/save", "calibration.save", R"({"path":"/tmp/x.yml"})"},
      {Verb::post, "init", "init", ""},
      {Verb::post, "estop", "estop", ""},
      {Verb::post, "resume", "resume", ""},
      {Verb::post, "clutch", "clutch", R"({"engaged":true})"},
      {Verb::post, "record/start", "record.start", R"({"dir":"/tmp/rec"})"},
      {Verb::post, "record/stop", "record.stop", ""},
      {Verb::post, "grasps", "grasps.save", R"({"name":"ball"})"},
      {Verb::delete_, "grasps/ball", "grasps.delete", ""},
  };
  return kAll;
}

TEST_F(HttpApi, ReadEndpointsAnswerWithoutToken) {
  const std::vector<std::pair<std::string, std::string>> reads = {
      {"state", "state.get"},
      {"config", "config.get"},
      {"mapping", "mapping.get"},
      {"calibration", "calibration.get"},
      {"source", "source.get"}};
  for (const auto& [path, service] : reads) {
    const auto reply = Call(Verb::get, path, "", "");
    EXPECT_EQ(reply.status, 200) << path;
    EXPECT_EQ(reply.headers["Content-Type"], "application/json") << path;
    EXPECT_FALSE(reply.Json().is_discarded()) << path;
  }
  std::vector<std::string> expected;
  for (const auto& [path, service] : reads) expected.push_back(service);
  EXPECT_EQ(controller_.Calls(), expected);
  const auto stats = Call(Verb::get, "stats", "", "").Json();
  EXPECT_TRUE(stats.contains("network"));
}

TEST_F(HttpApi, EveryMutatingCallNeedsTheToken) {
  for (const auto& endpoint : Mutating()) {
    const auto missing = Call(endpoint.verb, endpoint.path, endpoint.body, "");
    EXPECT_EQ(missing.status, 401) << endpoint.path;
    EXPECT_EQ(missing.Json()["error"]["code"], "unauthorized") << endpoint.path;
    EXPECT_EQ(missing.headers["WWW-Authenticate"], "Bearer realm=\"bh4-teleop\"");
    const auto wrong =
        Call(endpoint.verb, endpoint.path, endpoint.body, "0123456789abcdef0123456789abcdee");
    EXPECT_EQ(wrong.status, 403) << endpoint.path;
    EXPECT_EQ(wrong.Json()["error"]["code"], "forbidden") << endpoint.path;
  }
  EXPECT_TRUE(controller_.Calls().empty()) << "a refused call reached the controller";
  EXPECT_FALSE(controller_.estop());
  for (const auto& endpoint : Mutating()) {
    const auto right = Call(endpoint.verb, endpoint.path, endpoint.body);
    // The fake controller has no grasp services (it answers 404 unknown_service): reaching
    // it, in Calls() below, is what counts.
    EXPECT_EQ(right.status, endpoint.service.starts_with("grasps.") ? 404 : 200)
        << endpoint.path << " " << right.body;
  }
  std::vector<std::string> expected;
  for (const auto& endpoint : Mutating()) expected.push_back(endpoint.service);
  EXPECT_EQ(controller_.Calls(), expected);
}

TEST_F(HttpApi, EveryTableServiceIsRoutedFromItsMethodAndPath) {
  const std::map<HttpMethod, Verb> verbs = {{HttpMethod::kGet, Verb::get},
                                            {HttpMethod::kPut, Verb::put},
                                            {HttpMethod::kPost, Verb::post},
                                            {HttpMethod::kDelete, Verb::delete_}};
  std::vector<std::string> expected;
  for (const auto& spec : Services()) {
    const std::string token = spec.role == Role::kOperator ? kToken : "";
    // The least body the request schema accepts: each required key with a value of its type.
    nlohmann::json args = nlohmann::json::object();
    for (const auto& key : spec.request_schema.value("required", nlohmann::json::array())) {
      const std::string type = spec.request_schema["properties"][key.get<std::string>()]["type"];
      args[key.get<std::string>()] = type == "boolean" ? nlohmann::json(true) : nlohmann::json("x");
    }
    EXPECT_EQ(SchemaViolation(spec.request_schema, args), "") << spec.name;
    const std::string body = spec.body == BodyKind::kYaml ? "%YAML:1.0\n" : args.dump();
    std::string call_body = body;
    std::string path = spec.path;
    if (const size_t at = path.find("{id}"); at != std::string::npos) path.replace(at, 4, "x");
    if (spec.name == "session.login") call_body = nlohmann::json{{"token", kToken}}.dump();
    const auto reply = spec.name.starts_with("control.") && spec.method == HttpMethod::kPost
                           ? Call(verbs.at(spec.method), path, call_body, token,
                                  {{"X-Control-Lease", "http-api-test"}})
                           : Call(verbs.at(spec.method), path, call_body, token);
    // control.grant with no one asking to take over is a 409, answered by the network.
    EXPECT_EQ(reply.status, spec.name == "control.grant"       ? 409
                            : spec.name.starts_with("grasps.") ? 404  // not in the fake controller
                                                               : 200)
        << spec.name << " " << reply.body;
    // Calls() leaves stats out; the network's own services never reach the controller.
    if (spec.name != "stats.get" && !spec.network) expected.push_back(spec.name);
  }
  EXPECT_EQ(controller_.Calls(), expected);
  // Allow lists the table's methods at a path, in Beast's verb order.
  EXPECT_EQ(Call(Verb::delete_, "source").headers["Allow"], "GET, PUT");
  EXPECT_EQ(Call(Verb::put, "calibration/capture").headers["Allow"], "POST");
  const auto urdf = Call(Verb::post, "robot/urdf");
  EXPECT_EQ(urdf.status, 405);
  EXPECT_EQ(urdf.headers["Allow"], "GET");
  EXPECT_EQ(Call(Verb::put, "robot/files/meshes/palm.stl").headers["Allow"], "GET");
}

TEST_F(HttpApi, AnIdInThePathBecomesTheIdArg) {
  // The fake controller has no grasp services: what reaches it (LastArgs) is the point.
  Call(Verb::get, "grasps/ball-2", "", "");
  EXPECT_EQ(controller_.LastArgs("grasps.get"), nlohmann::json({{"id", "ball-2"}}));
  // The path's id wins over one in the body.
  Call(Verb::delete_, "grasps/ball-3", R"({"id":"other"})");
  EXPECT_EQ(controller_.LastArgs("grasps.delete")["id"], "ball-3");
  Call(Verb::post, "grasps", R"({"name":"Ball"})");
  EXPECT_EQ(controller_.LastArgs("grasps.save"), nlohmann::json({{"name", "Ball"}}));
  Call(Verb::post, "grasps/ball-4/execute");
  EXPECT_EQ(controller_.LastArgs("grasps.execute"), nlohmann::json({{"id", "ball-4"}}));
  Call(Verb::get, "grasps/ball-5/trajectory");
  EXPECT_EQ(controller_.LastArgs("grasps.trajectory"), nlohmann::json({{"id", "ball-5"}}));
  Call(Verb::post, "grasps/cancel");
  EXPECT_EQ(controller_.LastArgs("grasps.cancel"), nlohmann::json::object());
  EXPECT_EQ(Call(Verb::delete_, "grasps/ball-2", "", "").status, 401);  // operator only
  EXPECT_EQ(Call(Verb::put, "grasps/ball-2").headers["Allow"], "DELETE, GET");
  EXPECT_EQ(Call(Verb::delete_, "grasps").headers["Allow"], "GET, POST");
  EXPECT_EQ(Call(Verb::get, "grasps/a/b").Json()["error"]["code"], "not_found");  // one segment
  EXPECT_EQ(Call(Verb::get, "grasps/").Json()["error"]["code"], "not_found");
}

TEST_F(HttpApi, BodiesBecomeServiceArgs) {
  ASSERT_EQ(Call(Verb::post, "clutch", R"({"engaged":true})").status, 200);
  EXPECT_EQ(controller_.LastArgs("clutch"), nlohmann::json({{"engaged", true}}));
  ASSERT_EQ(Call(Verb::put, "calibration", "%YAML:1.0\nrms: 1\n").status, 200);
  EXPECT_EQ(controller_.LastArgs("calibration.put")["yaml"], "%YAML:1.0\nrms: 1\n");
  ASSERT_EQ(Call(Verb::post, "record/start", R"({"dir":"/tmp/r"})").status, 200);
  EXPECT_EQ(controller_.LastArgs("record.start")["dir"], "/tmp/r");
  ASSERT_EQ(Call(Verb::post, "estop").status, 200);
  EXPECT_TRUE(controller_.estop());
  EXPECT_EQ(Call(Verb::get, "state", "", "").Json()["estop"], true);
}

TEST_F(HttpApi, ErrorsHaveTheRightStatusAndShape) {
  const auto malformed = Call(Verb::post, "clutch", "{not json");
  EXPECT_EQ(malformed.status, 400);
  EXPECT_EQ(malformed.Json()["error"]["code"], "bad_json");
  EXPECT_EQ(Call(Verb::post, "clutch", "[1,2]").status, 400);
  const auto wrong_type = Call(Verb::post, "clutch", R"({"engaged":"yes"})");
  EXPECT_EQ(wrong_type.status, 400);
  EXPECT_EQ(wrong_type.Json()["error"]["code"], "bad_request");
  const auto unknown = Call(Verb::get, "nothing/here");
  EXPECT_EQ(unknown.status, 404);
  EXPECT_EQ(unknown.Json()["error"]["code"], "not_found");
  const auto method = Call(Verb::delete_, "config");
  EXPECT_EQ(method.status, 405);
  EXPECT_EQ(method.headers["Allow"], "GET, PUT");
  EXPECT_EQ(Call(Verb::get, "estop").status, 405);
}

TEST_F(HttpApi, OversizedBodyIs413AndHugeHeaderIs431) {
  const auto big = Call(Verb::put, "config", std::string(2 * 1024 * 1024, ' '));
  EXPECT_EQ(big.status, 413);
  EXPECT_EQ(big.Json()["error"]["code"], "too_large");
  const std::string header(40 * 1024, 'a');
  const int status = testing::RawStatus(
      served_.port(), "GET /api/v1/state HTTP/1.1\r\nHost: x\r\nX-Big: " + header + "\r\n\r\n");
  EXPECT_EQ(status, 431);
  EXPECT_TRUE(controller_.Calls().empty());
  EXPECT_EQ(Call(Verb::get, "state").status, 200);  // the server is still up
}

TEST_F(HttpApi, RobotUrdfIsServedWithRewrittenMeshPaths) {
  const auto urdf = Call(Verb::get, "robot/urdf", "", "");
  ASSERT_EQ(urdf.status, 200);
  EXPECT_EQ(urdf.headers["Content-Type"], "application/xml");
  EXPECT_EQ(urdf.body.find("package://"), std::string::npos);
  EXPECT_NE(urdf.body.find(R"(filename="/api/v1/robot/files/meshes/palm.stl")"), std::string::npos);
  const auto mesh = Request(served_.port(), Verb::get, "/api/v1/robot/files/meshes/palm.stl");
  EXPECT_EQ(mesh.status, 200);
  EXPECT_EQ(mesh.headers["Content-Type"], "model/stl");
  EXPECT_EQ(mesh.body, "solid palm\nendsolid palm\n");
  EXPECT_EQ(Request(served_.port(), Verb::get, "/api/v1/robot/files/../secret.txt").status, 404);
  EXPECT_EQ(Request(served_.port(), Verb::get, "/api/v1/robot/files/%2e%2e/secret.txt").status,
            404);
  EXPECT_EQ(Request(served_.port(), Verb::get, "/api/v1/robot/files/meshes/none.stl").status, 404);
}

TEST_F(HttpApi, MetricsArePrometheusText) {
  Call(Verb::get, "state", "", "");
  const auto metrics = Request(served_.port(), Verb::get, "/metrics");
  ASSERT_EQ(metrics.status, 200);
  EXPECT_EQ(metrics.headers["Content-Type"], "text/plain; version=0.0.4; charset=utf-8");
  EXPECT_NE(metrics.body.find("# TYPE teleop_ws_drops_total counter\nteleop_ws_drops_total 0"),
            std::string::npos);
  EXPECT_NE(metrics.body.find("teleop_http_responses_total{code=\"2xx\"} "), std::string::npos);
  EXPECT_NE(metrics.body.find("teleop_ws_clients 0"), std::string::npos);
}

TEST(HttpRewrite, PackageAndRelativePathsOnly) {
  EXPECT_EQ(RewriteUrdfMeshPaths(R"(<mesh filename="package://p/meshes/a.stl"/>)"),
            R"(<mesh filename="/api/v1/robot/files/meshes/a.stl"/>)");
  EXPECT_EQ(RewriteUrdfMeshPaths(R"(<mesh filename="m/b.obj" scale="1 1 1"/>)"),
            R"(<mesh filename="/api/v1/robot/files/m/b.obj" scale="1 1 1"/>)");
  EXPECT_EQ(RewriteUrdfMeshPaths(R"(<mesh filename="/abs/c.stl"/>)"),
            R"(<mesh filename="/abs/c.stl"/>)");
}

}  // namespace
}  // namespace teleop::server::net
