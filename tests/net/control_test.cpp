// One operator in control, attempt limits and the audit trail, on the real server over
// loopback with REST and WebSocket clients.
#include <gtest/gtest.h>
#include <openssl/evp.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <vector>

#include "tests/support/http_client_test.h"

namespace teleop::server::testing {
namespace {

constexpr const char* kToken = "control-test-token";

nlohmann::json Call(WsClient& client, const std::string& service, const nlohmann::json& id,
                    const nlohmann::json& args = nlohmann::json::object()) {
  client.SendJson({{"op", "call_service"}, {"service", service}, {"args", args}, {"id", id}});
  const auto reply = client.ReadOp("service_response", id);
  return reply ? *reply : nlohmann::json();
}

std::filesystem::path TempAudit(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("bh4_control_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir / "audit.jsonl";
}

std::vector<nlohmann::json> ReadAudit(const std::filesystem::path& path) {
  std::vector<nlohmann::json> entries;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) entries.push_back(nlohmann::json::parse(line));
  return entries;
}

TEST(ControlLease, OnlyTheHolderCommandsTheOtherIsToldWhoHoldsItAndEstopAlwaysWorks) {
  net::ServerOptions options = WithToken(kToken);
  options.audit_path = TempAudit("lease");
  FakeServed served(options);
  WsClient first(served.port(), std::string("/ws?token=") + kToken);
  WsClient second(served.port(), std::string("/ws?token=") + kToken);
  ASSERT_EQ(first.handshake_status, 101);
  ASSERT_EQ(second.handshake_status, 101);

  EXPECT_EQ(Call(first, "control.acquire", 1)["status"], 200);
  EXPECT_EQ(Call(first, "clutch", 2, {{"engaged", true}})["status"], 200);
  const nlohmann::json refused = Call(second, "clutch", 3, {{"engaged", false}});
  EXPECT_EQ(refused["status"], 409);
  const std::string message = refused["error"]["message"];
  EXPECT_NE(message.find("ws:"), std::string::npos) << message;        // names the holder
  EXPECT_EQ(served.controller().LastArgs("clutch")["engaged"], true);  // nothing changed

  // REST with the token but without the lease: refused the same way; e-stop is not.
  const Reply rest = Request(served.port(), http::verb::post, "/api/v1/init", "{}",
                             {{"Authorization", std::string("Bearer ") + kToken}});
  EXPECT_EQ(rest.status, 409);
  EXPECT_EQ(Call(second, "estop", 4)["status"], 200);
  EXPECT_TRUE(served.controller().estop());

  // Takeover: asked by the second, granted by the first.
  EXPECT_EQ(Call(second, "control.takeover", 5)["values"]["you"], false);
  EXPECT_EQ(Call(first, "control.get", 6)["values"]["takeover_requested_by"].is_string(), true);
  EXPECT_EQ(Call(first, "control.grant", 7)["status"], 200);
  EXPECT_EQ(Call(second, "clutch", 8, {{"engaged", false}})["status"], 200);
  EXPECT_EQ(Call(first, "clutch", 9, {{"engaged", true}})["status"], 409);

  const auto audit = ReadAudit(options.audit_path);
  bool saw_refusal = false, saw_grant = false;
  for (const auto& entry : audit) {
    EXPECT_TRUE(entry.contains("stamp"));
    if (entry.value("service", "") == "clutch" && entry.value("status", 0) == 409) {
      saw_refusal = true;
      EXPECT_EQ(entry["role"], "operator");
      EXPECT_EQ(entry["transport"], "ws");
      EXPECT_EQ(entry["client"], "127.0.0.1");
      EXPECT_TRUE(entry["lease_holder"].is_string());
      EXPECT_EQ(entry["args"]["values"]["engaged"].is_boolean(), true);
    }
    if (entry.value("service", "") == "control.grant") saw_grant = true;
  }
  EXPECT_TRUE(saw_refusal);
  EXPECT_TRUE(saw_grant);
}

TEST(ControlLease, AHolderThatGoesQuietLosesItAtTheTimeoutAndADroppedOneAtOnce) {
  net::ServerOptions options = WithToken(kToken);
  // Long enough that the calls after `second` takes the lease all fall inside one timeout
  // on a loaded machine (at 300 ms CI saw `second` go quiet between them).
  options.lease_timeout = std::chrono::milliseconds(1000);
  FakeServed served(options);
  WsClient second(served.port(), std::string("/ws?token=") + kToken);
  {
    WsClient first(served.port(), std::string("/ws?token=") + kToken);
    ASSERT_EQ(Call(first, "control.acquire", 1)["status"], 200);
    EXPECT_EQ(Call(second, "control.acquire", 2)["status"], 409);
    EXPECT_TRUE(WaitFor([&] { return Call(second, "control.acquire", 3)["status"] == 200; }));
    EXPECT_EQ(Call(first, "clutch", 4, {{"engaged", true}})["status"], 409);
    ASSERT_EQ(Call(first, "control.takeover", 5)["status"], 200);
    EXPECT_EQ(Call(first, "control.grant", 6)["status"], 409);  // not the holder
  }
  // `first` held nothing when it left; `second` releases, then a REST script takes a named lease.
  EXPECT_EQ(Call(second, "control.release", 7)["status"], 200);
  const std::map<std::string, std::string> auth = {
      {"Authorization", std::string("Bearer ") + kToken}};
  const Reply acquired = Request(
      served.port(), http::verb::post, "/api/v1/control/acquire", "{}",
      {{"Authorization", std::string("Bearer ") + kToken}, {"X-Control-Lease", "script-7"}});
  EXPECT_EQ(acquired.status, 200);
  EXPECT_EQ(acquired.Json()["lease"], "script-7");
  EXPECT_EQ(Call(second, "clutch", 8, {{"engaged", true}})["status"], 409);
}

TEST(AttemptLimits, AThousandWrongTokensAreLimitedTheRightOneFromElsewhereWorksAtOnce) {
  net::ServerOptions options = WithToken(kToken);
  options.audit_path = TempAudit("limits");
  FakeServed served(options);
  int limited = 0, forbidden = 0;
  std::string retry_after;
  for (int i = 0; i < 1000; ++i) {
    const Reply reply = Request(served.port(), http::verb::post, "/api/v1/estop", "{}",
                                {{"Authorization", "Bearer wrong-" + std::to_string(i)}});
    if (reply.status == 429) {
      ++limited;
      retry_after = reply.headers["Retry-After"];
    }
    if (reply.status == 403) ++forbidden;
  }
  EXPECT_EQ(forbidden, options.max_failed_auth);
  EXPECT_EQ(limited, 1000 - options.max_failed_auth);
  EXPECT_FALSE(retry_after.empty());
  EXPECT_FALSE(served.controller().estop());
  // The right token from 127.0.0.1 is limited too; from 127.0.0.2 it works at once.
  EXPECT_EQ(Request(served.port(), http::verb::post, "/api/v1/estop", "{}",
                    {{"Authorization", std::string("Bearer ") + kToken}})
                .status,
            429);
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.socket().open(tcp::v4());
  stream.socket().bind(tcp::endpoint(asio::ip::make_address("127.0.0.2"), 0));
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), served.port()));
  http::request<http::string_body> request{http::verb::post, "/api/v1/estop", 11};
  request.set(http::field::host, "127.0.0.1");
  request.set(http::field::authorization, std::string("Bearer ") + kToken);
  request.body() = "{}";
  request.prepare_payload();
  http::write(stream, request);
  beast::flat_buffer buffer;
  http::response<http::string_body> response;
  http::read(stream, buffer, response);
  EXPECT_EQ(response.result_int(), 200);
  EXPECT_TRUE(served.controller().estop());

  // Every refusal is in the audit log, and no token text is.
  std::ifstream in(options.audit_path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.find("wrong-"), std::string::npos);
  EXPECT_EQ(text.find(kToken), std::string::npos);
  size_t refusals = 0;
  for (const auto& entry : ReadAudit(options.audit_path))
    if (entry.value("event", "") == "refused") ++refusals;
  EXPECT_GE(refusals, 1000u);
}

// Real sockets: the connection over the limit is closed before anything is read, and a slot
// freed by a closed connection is free at once.
TEST(AttemptLimits, ConnectionsPerAddressAreBoundedAndFreedOnClose) {
  net::ServerOptions options = WithToken(kToken);
  options.max_connections_per_address = 8;
  FakeServed served(options);
  std::vector<std::unique_ptr<WsClient>> held;
  for (int i = 0; i < 8; ++i) {
    held.push_back(std::make_unique<WsClient>(served.port(), "/ws"));
    ASSERT_EQ(held.back()->handshake_status, 101) << i;
  }
  ASSERT_TRUE(served.WaitClients(8));
  EXPECT_NE(WsClient(served.port(), "/ws").handshake_status, 101);
  EXPECT_EQ(Request(served.port(), http::verb::get, "/healthz").status, 0);  // closed, no reply
  held.pop_back();
  ASSERT_TRUE(served.WaitClients(7));
  // (A refused attempt holds no slot: the new connection gets the freed one.)
  std::unique_ptr<WsClient> again;
  EXPECT_TRUE(WaitFor([&] {
    again = std::make_unique<WsClient>(served.port(), "/ws");
    return again->handshake_status == 101;
  }));
  EXPECT_NE(WsClient(served.port(), "/ws").handshake_status, 101);  // full again
}

TEST(Sessions, ATokenBecomesAnHttpOnlyCookieThatWorksUntilLogout) {
  FakeServed served(WithToken(kToken));
  const Reply login =
      Request(served.port(), http::verb::post, "/api/v1/session/login",
              nlohmann::json{{"token", kToken}}.dump(), {{"Content-Type", "application/json"}});
  ASSERT_EQ(login.status, 200);
  const std::string set_cookie = login.headers["Set-Cookie"];
  EXPECT_NE(set_cookie.find("HttpOnly"), std::string::npos);
  EXPECT_NE(set_cookie.find("SameSite=Strict"), std::string::npos);
  EXPECT_EQ(set_cookie.find("Secure"), std::string::npos);  // plain HTTP
  const std::string cookie = set_cookie.substr(0, set_cookie.find(';'));
  EXPECT_EQ(cookie.find(kToken), std::string::npos);
  EXPECT_EQ(
      Request(served.port(), http::verb::post, "/api/v1/estop", "{}", {{"Cookie", cookie}}).status,
      200);
  // The cookie from another origin (another port of this host) is refused.
  EXPECT_EQ(Request(served.port(), http::verb::post, "/api/v1/resume", "{}",
                    {{"Cookie", cookie}, {"Origin", "http://127.0.0.1:1"}})
                .status,
            403);
  EXPECT_EQ(
      Request(served.port(), http::verb::post, "/api/v1/session/logout", "{}", {{"Cookie", cookie}})
          .Json()["ended"],
      true);
  EXPECT_EQ(
      Request(served.port(), http::verb::post, "/api/v1/resume", "{}", {{"Cookie", cookie}}).status,
      401);
}

TEST(Observers, WithObserverTokensNobodyElseSeesAnythingButTheHealthCheck) {
  net::ServerOptions options = WithToken(kToken);
  options.observers_open = false;
  options.observer_token = "observer-token";
  FakeServed served(options);
  EXPECT_EQ(Request(served.port(), http::verb::get, "/api/v1/state").status, 401);
  EXPECT_EQ(Request(served.port(), http::verb::get, "/metrics").status, 401);
  EXPECT_EQ(Request(served.port(), http::verb::get, "/api/v1/robot/urdf").status, 401);
  EXPECT_EQ(Request(served.port(), http::verb::get, "/healthz").status, 200);
  // A WebSocket without a credential is kept only to authenticate: it receives nothing.
  WsClient anonymous(served.port(), "/ws");
  ASSERT_EQ(anonymous.handshake_status, 101);
  EXPECT_EQ(anonymous.ReadOp("hello")->value("role", ""), "unauthenticated");
  anonymous.SendJson({{"op", "subscribe"}, {"id", "s"}, {"topic", "/hand/joint_states"}});
  EXPECT_EQ(anonymous.ReadOp("status", "s")->at("error").value("code", ""), "unauthenticated");
  const std::map<std::string, std::string> observer = {{"Authorization", "Bearer observer-token"}};
  EXPECT_EQ(Request(served.port(), http::verb::get, "/api/v1/state", "", observer).status, 200);
  EXPECT_EQ(Request(served.port(), http::verb::get, "/metrics", "", observer).status, 200);
  EXPECT_EQ(Request(served.port(), http::verb::post, "/api/v1/estop", "{}", observer).status, 403);
  WsClient reader(served.port(), "/ws?token=observer-token");
  ASSERT_EQ(reader.handshake_status, 101);
  EXPECT_EQ(reader.ReadOp("hello")->value("role", ""), "observer");
}

TEST(SecurityHeaders, EveryResponseCarriesThem) {
  FakeServed served(WithToken(kToken));
  for (const std::string target : {"/healthz", "/api/v1/state", "/nope"}) {
    Reply reply = Request(served.port(), http::verb::get, target);
    EXPECT_NE(reply.headers["Content-Security-Policy"].find("frame-ancestors 'none'"),
              std::string::npos)
        << target;
    EXPECT_EQ(reply.headers["X-Content-Type-Options"], "nosniff") << target;
    EXPECT_EQ(reply.headers["Referrer-Policy"], "no-referrer") << target;
  }
}

}  // namespace
}  // namespace teleop::server::testing

namespace teleop::server::testing {
namespace {

TEST(AuditTrail, EveryMutatingServiceOverRestAndWebSocketIsRecordedWithItsFields) {
  net::ServerOptions options = WithToken(kToken);
  options.audit_path = TempAudit("every");
  FakeServed served(options);
  WsClient client(served.port(), std::string("/ws?token=") + kToken);
  ASSERT_EQ(client.handshake_status, 101);
  std::vector<std::string> called;
  int id = 0;
  for (const auto& spec : Services()) {
    if (spec.role != Role::kOperator || spec.network) continue;
    nlohmann::json args = nlohmann::json::object();
    for (const auto& key : spec.request_schema.value("required", nlohmann::json::array())) {
      const std::string type = spec.request_schema["properties"][key.get<std::string>()]["type"];
      args[key.get<std::string>()] = type == "boolean" ? nlohmann::json(true) : nlohmann::json("x");
    }
    // Over the WebSocket (the connection then holds the lease), then over REST as the same
    // operator would from a script with no lease: refused while the socket holds it.
    EXPECT_FALSE(Call(client, spec.name, ++id, args).is_null()) << spec.name;
    std::string path = "/api/v1/" + spec.path;
    if (const size_t at = path.find("{id}"); at != std::string::npos) path.replace(at, 4, "x");
    const auto verb = spec.method == HttpMethod::kPut      ? http::verb::put
                      : spec.method == HttpMethod::kDelete ? http::verb::delete_
                                                           : http::verb::post;
    const std::string body = spec.body == BodyKind::kYaml ? "%YAML:1.0\n" : args.dump();
    Request(
        served.port(), verb, path, body,
        {{"Authorization", std::string("Bearer ") + kToken}, {"Content-Type", "application/json"}});
    called.push_back(spec.name);
  }
  std::map<std::string, std::set<std::string>> transports;
  for (const auto& entry : ReadAudit(options.audit_path)) {
    if (entry.value("event", "") != "call") continue;
    for (const char* field : {"stamp", "stamp_ns", "service", "args", "role", "caller", "client",
                              "transport", "lease_holder", "status", "ok"})
      EXPECT_TRUE(entry.contains(field)) << field << " in " << entry.dump();
    transports[entry["service"]].insert(entry["transport"].get<std::string>());
  }
  for (const auto& name : called)
    EXPECT_EQ(transports[name], (std::set<std::string>{"rest", "ws"})) << name;
}

}  // namespace
}  // namespace teleop::server::testing

namespace teleop::server::testing {
namespace {

// rosbridge's auth op as roslib's Ros.authenticate() sends it: rosauth's MAC of `secret`.
nlohmann::json RosAuthOp(const std::string& secret, const std::string& id) {
  const int64_t now = std::chrono::duration_cast<std::chrono::seconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  const std::string client = "10.1.1.1", dest = "127.0.0.1", rand = "r4nd", level = "admin";
  const std::string text =
      secret + client + dest + rand + std::to_string(now) + level + std::to_string(now + 60);
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_Digest(text.data(), text.size(), digest, &length, EVP_sha512(), nullptr);
  std::string mac;
  for (unsigned int i = 0; i < length; ++i) {
    static constexpr char kHex[] = "0123456789abcdef";
    mac += kHex[digest[i] >> 4];
    mac += kHex[digest[i] & 15];
  }
  return {{"op", "auth"}, {"id", id}, {"mac", mac},     {"client", client}, {"dest", dest},
          {"rand", rand}, {"t", now}, {"level", level}, {"end", now + 60}};
}

TEST(RosbridgeAuth, AnUnauthenticatedWebSocketEarnsTheRoleOfTheTokenItsMacWasMadeWith) {
  net::ServerOptions options = WithToken(kToken);
  options.observers_open = false;
  options.observer_token = "observer-token";
  FakeServed served(options);
  WsClient client(served.port(), "/ws");
  ASSERT_EQ(client.handshake_status, 101);
  ASSERT_EQ(client.ReadOp("hello")->value("role", ""), "unauthenticated");
  // A MAC of another secret: refused, and the connection is still unauthenticated.
  client.SendJson(RosAuthOp("not-the-token", "a1"));
  EXPECT_EQ(client.ReadOp("status", "a1")->at("error").value("code", ""), "unauthorized");
  client.SendJson({{"op", "call_service"}, {"id", "c1"}, {"service", "/estop"}});
  EXPECT_EQ(client.ReadOp("status", "c1")->at("error").value("code", ""), "unauthenticated");
  EXPECT_FALSE(served.controller().estop());

  client.SendJson(RosAuthOp("observer-token", "a2"));
  EXPECT_EQ(client.ReadOp("status", "a2")->value("role", ""), "observer");
  ASSERT_TRUE(client.Subscribe({"/status"}));
  client.SendJson({{"op", "call_service"}, {"id", "c2"}, {"service", "/estop"}});
  EXPECT_EQ(client.ReadOp("service_response", "c2")->value("status", 0), 403);

  client.SendJson(RosAuthOp(kToken, "a3"));
  EXPECT_EQ(client.ReadOp("status", "a3")->value("role", ""), "operator");
  client.SendJson({{"op", "call_service"}, {"id", "c3"}, {"service", "/estop"}});
  EXPECT_EQ(client.ReadOp("service_response", "c3")->value("result", false), true);
  EXPECT_TRUE(served.controller().estop());
}

TEST(RosbridgeAuth, AWebSocketThatNeverAuthenticatesIsClosedAtTheDeadline) {
  net::ServerOptions options = WithToken(kToken);
  options.observers_open = false;
  options.observer_token = "observer-token";
  options.ws_auth_deadline = std::chrono::milliseconds(300);
  options.write_timeout = std::chrono::milliseconds(200);  // swept every 50 ms
  FakeServed served(options);
  WsClient client(served.port(), "/ws");
  ASSERT_EQ(client.handshake_status, 101);
  ASSERT_TRUE(client.ReadOp("hello"));
  EXPECT_FALSE(client.Read(std::chrono::seconds(3)));  // closed, not timed out
  EXPECT_FALSE(client.timed_out());
  EXPECT_TRUE(served.WaitClients(0));
  // One that authenticated in time stays.
  WsClient authenticated(served.port(), "/ws");
  authenticated.SendJson(RosAuthOp("observer-token", "a"));
  EXPECT_EQ(authenticated.ReadOp("status", "a")->value("role", ""), "observer");
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  EXPECT_TRUE(served.WaitClients(1));
}

}  // namespace
}  // namespace teleop::server::testing
