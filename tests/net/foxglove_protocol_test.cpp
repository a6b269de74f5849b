// The Foxglove WebSocket protocol (foxglove.websocket.v1) without sockets: the greeting, the
// subscriptions, service call requests and their binary responses, parameters, assets (and
// the robot files a mesh URI may name), bad input.
// tests/browser/foxglove.test.mjs runs @foxglove/ws-protocol's client against the server.
#include "server/net/foxglove_protocol.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "server/api/services.h"
#include "server/net/hub.h"
#include "server/net/static_files.h"

namespace teleop::server::net {
namespace {

using json = nlohmann::json;

class FakePeer : public FoxglovePeer {
 public:
  void Send(const json& message) override { sent.push_back(message); }
  void SendBinary(std::string bytes) override { binary.push_back(std::move(bytes)); }
  void SetChannelSubscription(size_t topic, std::optional<uint32_t> subscription) override {
    channels.push_back({topic, subscription});
  }
  void CallService(const std::string& name, const json& args,
                   std::function<void(const ServiceResult&)> done) override {
    calls.push_back({name, args});
    done(answer);
  }
  void CountBadMessage() override { ++bad; }

  std::vector<json> sent;
  std::vector<std::string> binary;
  std::vector<std::pair<size_t, std::optional<uint32_t>>> channels;
  std::vector<std::pair<std::string, json>> calls;
  ServiceResult answer = ServiceResult::Ok({{"estop", true}});
  int bad = 0;
};

void PutU32(std::string& out, uint32_t value) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((value >> (8 * i)) & 0xFF);
}

uint32_t U32At(const std::string& data, size_t offset) {
  uint32_t value = 0;
  for (int i = 0; i < 4; ++i)
    value |= static_cast<uint32_t>(static_cast<unsigned char>(data[offset + i])) << (8 * i);
  return value;
}

// A client's service call request: opcode 2, service id, call id, encoding, payload.
std::string CallRequest(uint32_t service, uint32_t call, const std::string& encoding,
                        const std::string& payload) {
  std::string request(1, '\x02');
  PutU32(request, service);
  PutU32(request, call);
  PutU32(request, static_cast<uint32_t>(encoding.size()));
  return request + encoding + payload;
}

uint32_t ServiceId(const json& advertised, const std::string& name) {
  for (const json& service : advertised["services"])
    if (service["name"] == name) return service["id"];
  return 0;
}

TEST(Foxglove, GreetingAdvertisesEveryJsonTopicAndService) {
  FakePeer peer;
  FoxgloveProtocol(false, nullptr).Greet(peer);
  ASSERT_EQ(peer.sent.size(), 3u);
  EXPECT_EQ(peer.sent[0]["op"], "serverInfo");
  EXPECT_EQ(peer.sent[0]["capabilities"], json({"services", "parameters"}));
  EXPECT_EQ(peer.sent[0]["supportedEncodings"], json({"json"}));
  const json& channels = peer.sent[1]["channels"];
  EXPECT_EQ(peer.sent[1]["op"], "advertise");
  std::map<std::string, json> by_topic;
  for (const json& channel : channels) by_topic[channel["topic"]] = channel;
  for (const TopicSpec& topic : Topics())
    EXPECT_EQ(by_topic.count(topic.name), topic.binary ? 0u : 1u);
  const json& joints = by_topic["/hand/joint_states"];
  EXPECT_EQ(joints["encoding"], "json");
  EXPECT_EQ(joints["schemaName"], "sensor_msgs/msg/JointState");
  EXPECT_EQ(joints["schemaEncoding"], "jsonschema");
  EXPECT_EQ(joints["id"], FoxgloveProtocol::ChannelId(Hub::TopicIndex("/hand/joint_states")));
  EXPECT_TRUE(json::parse(joints["schema"].get<std::string>()).is_object());
  const json image =
      json::parse(by_topic["/camera/left/image_raw/compressed"]["schema"].get<std::string>());
  EXPECT_EQ(image["properties"]["data"]["contentEncoding"], "base64");
  EXPECT_EQ(by_topic["/tf"]["schemaName"], "tf2_msgs/msg/TFMessage");
  for (const char* camera_info : {"/camera/left/camera_info", "/camera/right/camera_info"}) {
    EXPECT_EQ(by_topic[camera_info]["schemaName"], "sensor_msgs/msg/CameraInfo");
    const json schema = json::parse(by_topic[camera_info]["schema"].get<std::string>());
    EXPECT_EQ(schema["properties"]["k"]["type"], "array");
  }
  EXPECT_EQ(peer.sent[2]["op"], "advertiseServices");
  EXPECT_EQ(peer.sent[2]["services"].size(), Services().size());
  EXPECT_NE(ServiceId(peer.sent[2], "/estop"), 0u);
}

TEST(Foxglove, SubscriptionsTurnTopicsOnAndOffAndBadOnesAreStatusErrors) {
  FakePeer peer;
  FoxgloveProtocol protocol(false, nullptr);
  const size_t joints = static_cast<size_t>(Hub::TopicIndex("/hand/joint_states"));
  const uint32_t channel = FoxgloveProtocol::ChannelId(joints);
  protocol.Handle(
      json{{"op", "subscribe"}, {"subscriptions", {{{"id", 7}, {"channelId", channel}}}}}.dump(),
      true, peer);
  ASSERT_EQ(peer.channels.size(), 1u);
  EXPECT_EQ(peer.channels[0].first, joints);
  EXPECT_EQ(peer.channels[0].second, 7u);
  // An id in use, a channel that does not exist, a binary page topic: refused.
  const size_t camera = static_cast<size_t>(Hub::TopicIndex("/camera/left"));
  protocol.Handle(json{{"op", "subscribe"},
                       {"subscriptions",
                        {{{"id", 7}, {"channelId", channel}},
                         {{"id", 8}, {"channelId", 999}},
                         {{"id", 9}, {"channelId", FoxgloveProtocol::ChannelId(camera)}}}}}
                      .dump(),
                  true, peer);
  EXPECT_EQ(peer.channels.size(), 1u);
  EXPECT_EQ(peer.bad, 3);
  EXPECT_EQ(peer.sent.back()["op"], "status");
  EXPECT_EQ(peer.sent.back()["level"], 2);
  protocol.Handle(R"({"op":"unsubscribe","subscriptionIds":[7]})", true, peer);
  ASSERT_EQ(peer.channels.size(), 2u);
  EXPECT_EQ(peer.channels[1].first, joints);
  EXPECT_FALSE(peer.channels[1].second.has_value());
  protocol.Handle(R"({"op":"unsubscribe","subscriptionIds":[7]})", true, peer);
  EXPECT_EQ(peer.bad, 4);
  for (const std::string garbage : {"not json", "[1]", R"({"op":"advertise","channels":[]})",
                                    R"({"op":"nope"})", R"({"op":"subscribe"})"}) {
    protocol.Handle(garbage, true, peer);
  }
  protocol.Handle(std::string("\x01\x00\x00", 3), false, peer);  // client publishing
  EXPECT_EQ(peer.bad, 10);
}

TEST(Foxglove, MessageDataIsOpcodeSubscriptionStampPayload) {
  const std::string frame = FoxgloveProtocol::MessageFrame(0x01020304, 0x1122334455667788, "{}");
  ASSERT_EQ(frame.size(), 15u);
  EXPECT_EQ(frame[0], '\x01');
  EXPECT_EQ(U32At(frame, 1), 0x01020304u);
  EXPECT_EQ(U32At(frame, 5), 0x55667788u);
  EXPECT_EQ(U32At(frame, 9), 0x11223344u);
  EXPECT_EQ(frame.substr(13), "{}");
}

TEST(Foxglove, ServiceCallsAnswerBinaryJsonOrAFailureAndTheRoleIsChecked) {
  FakePeer greet;
  FoxgloveProtocol(true, nullptr).Greet(greet);
  const uint32_t estop = ServiceId(greet.sent[2], "/estop");
  const uint32_t state = ServiceId(greet.sent[2], "/bh4/state/get");
  ASSERT_NE(state, 0u);

  FakePeer peer;
  FoxgloveProtocol observer(false, nullptr);
  observer.Handle(CallRequest(estop, 41, "json", "{}"), false, peer);
  EXPECT_TRUE(peer.calls.empty());
  ASSERT_EQ(peer.sent.size(), 1u);
  EXPECT_EQ(peer.sent[0]["op"], "serviceCallFailure");
  EXPECT_EQ(peer.sent[0]["callId"], 41);
  EXPECT_NE(peer.sent[0]["message"].get<std::string>().find("operator"), std::string::npos);
  peer.answer = ServiceResult::Ok({{"calibrated", false}});
  observer.Handle(CallRequest(state, 42, "json", ""), false, peer);  // readers may read
  ASSERT_EQ(peer.calls.size(), 1u);
  EXPECT_EQ(peer.calls[0].first, "state.get");

  FoxgloveProtocol operator_protocol(true, nullptr);
  peer.answer = ServiceResult::Ok({{"estop", true}});
  operator_protocol.Handle(CallRequest(estop, 43, "json", "{}"), false, peer);
  ASSERT_EQ(peer.calls.size(), 2u);
  EXPECT_EQ(peer.calls[1].first, "estop");
  ASSERT_EQ(peer.binary.size(), 2u);
  const std::string& response = peer.binary[1];
  EXPECT_EQ(response[0], '\x03');
  EXPECT_EQ(U32At(response, 1), estop);
  EXPECT_EQ(U32At(response, 5), 43u);
  EXPECT_EQ(U32At(response, 9), 4u);
  EXPECT_EQ(response.substr(13, 4), "json");
  const json values = json::parse(response.substr(17));
  EXPECT_EQ(values["success"], true);  // std_srvs/Trigger
  EXPECT_EQ(values["estop"], true);
  // A failed call, an unknown service, another encoding, a bad payload, a short request.
  peer.answer = ServiceResult::Error(409, "no_lease", "another operator holds control");
  operator_protocol.Handle(CallRequest(estop, 44, "json", "{}"), false, peer);
  EXPECT_EQ(peer.sent.back()["op"], "serviceCallFailure");
  EXPECT_NE(peer.sent.back()["message"].get<std::string>().find("holds control"),
            std::string::npos);
  operator_protocol.Handle(CallRequest(9999, 45, "json", "{}"), false, peer);
  EXPECT_EQ(peer.sent.back()["callId"], 45);
  operator_protocol.Handle(CallRequest(estop, 46, "cbor", "{}"), false, peer);
  EXPECT_EQ(peer.sent.back()["callId"], 46);
  operator_protocol.Handle(CallRequest(estop, 47, "json", "[1"), false, peer);
  EXPECT_EQ(peer.sent.back()["callId"], 47);
  operator_protocol.Handle(std::string("\x02\x01", 2), false, peer);
  EXPECT_EQ(peer.sent.back()["op"], "status");
  EXPECT_EQ(peer.calls.size(), 3u);
}

TEST(Foxglove, GetParametersAnswersTheRobotDescription) {
  FakePeer peer;
  FoxgloveProtocol protocol(false, [] { return std::string("<robot name=\"r\"/>"); });
  protocol.Handle(R"({"op":"getParameters","parameterNames":["/robot_description","/x"],"id":"p"})",
                  true, peer);
  ASSERT_EQ(peer.sent.size(), 1u);
  EXPECT_EQ(peer.sent[0]["op"], "parameterValues");
  EXPECT_EQ(peer.sent[0]["id"], "p");
  ASSERT_EQ(peer.sent[0]["parameters"].size(), 1u);
  EXPECT_EQ(peer.sent[0]["parameters"][0]["name"], "/robot_description");
  EXPECT_EQ(peer.sent[0]["parameters"][0]["value"], "<robot name=\"r\"/>");
  protocol.Handle(R"({"op":"getParameters","parameterNames":[]})", true, peer);
  EXPECT_EQ(peer.sent[1]["parameters"].size(), 1u);  // none named: all
  protocol.Handle(R"({"op":"setParameters","parameters":[]})", true, peer);
  EXPECT_EQ(peer.sent.back()["op"], "status");
}

TEST(Foxglove, FetchAssetAnswersBytesOrAnErrorByRequestId) {
  FakePeer peer;
  std::vector<std::string> asked;
  FoxgloveProtocol protocol(false, nullptr, [&](const std::string& uri) {
    asked.push_back(uri);
    return uri == "package://hand/meshes/a.stl" ? AssetReply{true, std::string("so\0lid", 6)}
                                                : AssetReply{false, "no such file"};
  });
  protocol.Greet(peer);
  const json capabilities = peer.sent[0]["capabilities"];
  EXPECT_NE(std::find(capabilities.begin(), capabilities.end(), "assets"), capabilities.end());

  protocol.Handle(R"({"op":"fetchAsset","uri":"package://hand/meshes/a.stl","requestId":7})", true,
                  peer);
  protocol.Handle(R"({"op":"fetchAsset","uri":"http://elsewhere/x.stl","requestId":8})", true,
                  peer);
  ASSERT_EQ(peer.binary.size(), 2u);
  // Success: 0x04, request id 7, status 0, an empty error, then the bytes (a NUL inside).
  const std::string ok = peer.binary[0];
  ASSERT_EQ(ok.size(), 1u + 4 + 1 + 4 + 6);
  EXPECT_EQ(ok[0], '\x04');
  EXPECT_EQ(U32At(ok, 1), 7u);
  EXPECT_EQ(ok[5], '\0');
  EXPECT_EQ(U32At(ok, 6), 0u);
  EXPECT_EQ(ok.substr(10), std::string("so\0lid", 6));
  // Error: status 1 and the message, no data.
  const std::string error = peer.binary[1];
  EXPECT_EQ(U32At(error, 1), 8u);
  EXPECT_EQ(error[5], '\x01');
  EXPECT_EQ(U32At(error, 6), 12u);
  EXPECT_EQ(error.substr(10), "no such file");
  EXPECT_EQ(asked.size(), 2u);

  // Malformed requests are status errors and fetch nothing.
  protocol.Handle(R"({"op":"fetchAsset","uri":5,"requestId":1})", true, peer);
  protocol.Handle(R"({"op":"fetchAsset","uri":"a.stl","requestId":-1})", true, peer);
  EXPECT_EQ(peer.bad, 2);
  EXPECT_EQ(asked.size(), 2u);
  EXPECT_EQ(peer.binary.size(), 2u);
}

TEST(Foxglove, WithoutAnAssetSourceThereIsNoAssetsCapabilityAndFetchesFail) {
  FakePeer peer;
  FoxgloveProtocol protocol(false, nullptr);
  protocol.Greet(peer);
  const json capabilities = peer.sent[0]["capabilities"];
  EXPECT_EQ(std::find(capabilities.begin(), capabilities.end(), "assets"), capabilities.end());
  protocol.Handle(R"({"op":"fetchAsset","uri":"a.stl","requestId":3})", true, peer);
  ASSERT_EQ(peer.binary.size(), 1u);
  EXPECT_EQ(peer.binary[0][5], '\x01');
}

TEST(RobotAssets, PackageRelativeAndFileUrisResolveUnderTheUrdfFolderOnly) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("bh4_assets_" + std::to_string(::getpid()));
  fs::create_directories(dir / "meshes");
  { std::ofstream(dir / "meshes" / "a.stl") << "solid"; }
  { std::ofstream(dir.parent_path() / ("bh4_outside_" + std::to_string(::getpid()))) << "x"; }
  const fs::path urdf = dir / "hand.urdf";
  const fs::path mesh = fs::canonical(dir / "meshes" / "a.stl");
  EXPECT_EQ(ResolveRobotAsset(urdf, "package://any_pkg/meshes/a.stl"), mesh);
  EXPECT_EQ(ResolveRobotAsset(urdf, "meshes/a.stl"), mesh);
  EXPECT_EQ(ResolveRobotAsset(urdf, "file://" + (dir / "meshes" / "a.stl").string()), mesh);
  EXPECT_FALSE(ResolveRobotAsset(urdf, "package://any_pkg/meshes/b.stl"));  // absent
  EXPECT_FALSE(ResolveRobotAsset(urdf, "package://nopath"));
  EXPECT_FALSE(ResolveRobotAsset(urdf, "../bh4_outside_" + std::to_string(::getpid())));
  EXPECT_FALSE(ResolveRobotAsset(
      urdf,
      "file://" + (dir.parent_path() / ("bh4_outside_" + std::to_string(::getpid()))).string()));
  EXPECT_FALSE(ResolveRobotAsset(urdf, "http://example.com/meshes/a.stl"));
  EXPECT_FALSE(ResolveRobotAsset(urdf, (dir / "meshes" / "a.stl").string()));  // bare absolute
  fs::remove_all(dir);
  fs::remove(dir.parent_path() / ("bh4_outside_" + std::to_string(::getpid())));
}

}  // namespace
}  // namespace teleop::server::net
