// BridgeRobotOutput over a fake link: the messages a Foxglove bridge and a rosbridge server
// get, in the configured type, joint order and offset/scale; the config section's refusals.
#include "server/app/robot_output_bridge.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include "server/app/config.h"
#include "tests/support/wait.h"

namespace teleop::server::app {
namespace {

using nlohmann::json;
using server::testing::WaitFor;

/// A WsLink that is connected once the test says so and keeps what is sent.
class FakeLink : public WsLink {
 public:
  explicit FakeLink(Handlers handlers) : handlers_(std::move(handlers)) {}
  void Start() override {}
  void SendText(std::string text) override { Keep(std::move(text), false); }
  void SendBinary(std::string bytes) override { Keep(std::move(bytes), true); }
  bool connected() const override { return connected_.load(); }
  json Stats() const override { return {{"fake", true}}; }

  /// Connects and runs the open handler, as the link's thread would.
  void Open() {
    connected_ = true;
    handlers_.on_open();
  }
  void Receive(const std::string& payload, bool binary) { handlers_.on_message(payload, binary); }
  std::vector<std::pair<std::string, bool>> sent() {
    std::lock_guard lock(mutex_);
    return sent_;
  }

 private:
  void Keep(std::string payload, bool binary) {
    std::lock_guard lock(mutex_);
    sent_.emplace_back(std::move(payload), binary);
  }
  Handlers handlers_;
  std::atomic<bool> connected_{false};
  std::mutex mutex_;
  std::vector<std::pair<std::string, bool>> sent_;
};

/// Makes a bridge over a FakeLink and keeps the link and the URL/subprotocol it was given.
struct Rig {
  FakeLink* link = nullptr;
  std::string url, subprotocol;
  std::unique_ptr<BridgeRobotOutput> Open(BridgeProtocol protocol, const RobotOutputConfig& c) {
    const WsLinkFactory factory = [this](const std::string& u, const std::string& s,
                                         WsLink::Handlers h) {
      url = u;
      subprotocol = s;
      auto fake = std::make_unique<FakeLink>(std::move(h));
      link = fake.get();
      return std::unique_ptr<WsLink>(std::move(fake));
    };
    return std::make_unique<BridgeRobotOutput>(protocol, "ws://127.0.0.1:8765", "/hand/commands", c,
                                               factory);
  }
};

JointCommand Command(double a, double b, double c) {
  JointCommand command;
  command.stamp_ns = 5;
  command.name = {"j_a", "j_b", "j_c"};
  command.position = {a, b, c};
  command.velocity = {0.1, 0.2, 0.3};
  return command;
}

RobotOutputConfig Reordered(const std::string& type) {
  RobotOutputConfig c;
  c.type = type;
  c.joints = {"j_c", "j_a"};
  c.offset = {{"j_c", 3.14159}};
  c.scale = {{"j_a", -2.0}};
  c.rate_hz = 200;
  return c;
}

TEST(DriverMessage, JointStateInTheConfiguredOrderWithOffsetAndScale) {
  const json m = DriverMessage(Command(0.5, 0.25, -0.1), Reordered("sensor_msgs/msg/JointState"), 7,
                               1'700'000'000'123'456'789);
  EXPECT_EQ(m["name"], json({"j_c", "j_a"}));
  EXPECT_DOUBLE_EQ(m["position"][0].get<double>(), 3.14159 - 0.1);
  EXPECT_DOUBLE_EQ(m["position"][1].get<double>(), -1.0);
  EXPECT_DOUBLE_EQ(m["velocity"][0].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(m["velocity"][1].get<double>(), -0.2);
  EXPECT_EQ(m["header"]["stamp"]["sec"], 1'700'000'000);
  EXPECT_EQ(m["header"]["stamp"]["nanosec"], 123'456'789);
  EXPECT_EQ(m["effort"], json::array());
}

TEST(DriverMessage, Float64MultiArrayCarriesTheSequenceInItsLayout) {
  const json m =
      DriverMessage(Command(0.5, 0.25, -0.1), Reordered("std_msgs/msg/Float64MultiArray"), 42, 0);
  ASSERT_EQ(m["data"].size(), 2u);
  EXPECT_DOUBLE_EQ(m["data"][0].get<double>(), 3.14159 - 0.1);
  EXPECT_DOUBLE_EQ(m["data"][1].get<double>(), -1.0);
  EXPECT_EQ(m["layout"]["dim"][0]["label"], "seq=42");
  EXPECT_EQ(m["layout"]["dim"][0]["size"], 2);
  EXPECT_EQ(m["layout"]["data_offset"], 0);
}

TEST(DriverMessage, AllJointsWhenNoneAreConfiguredAndARefusalForAMissingOne) {
  const json m = DriverMessage(Command(1, 2, 3), RobotOutputConfig{}, 1, 0);
  EXPECT_EQ(m["name"], json({"j_a", "j_b", "j_c"}));
  EXPECT_EQ(m["position"], json({1.0, 2.0, 3.0}));
  RobotOutputConfig c;
  c.joints = {"j_z"};
  EXPECT_THROW(DriverMessage(Command(1, 2, 3), c, 1, 0), std::invalid_argument);
}

TEST(BridgeRobotOutput, FoxgloveAdvertisesAfterServerInfoThenSendsClientMessageData) {
  Rig rig;
  auto out = rig.Open(BridgeProtocol::kFoxglove, Reordered("std_msgs/msg/Float64MultiArray"));
  EXPECT_EQ(rig.subprotocol, "foxglove.websocket.v1");
  EXPECT_EQ(rig.url, "ws://127.0.0.1:8765");
  EXPECT_EQ(out->Describe(), "foxglove:ws://127.0.0.1:8765/hand/commands");
  out->Send(Command(0.5, 0.25, -0.1));
  rig.link->Open();
  EXPECT_TRUE(rig.link->sent().empty());  // nothing before serverInfo
  rig.link->Receive(R"({"op":"serverInfo","name":"bridge","capabilities":["clientPublish"],
                        "supportedEncodings":["json","cdr"]})",
                    false);
  ASSERT_TRUE(WaitFor([&] { return rig.link->sent().size() >= 3; }));
  const auto sent = rig.link->sent();
  const json advertise = json::parse(sent[0].first);
  EXPECT_FALSE(sent[0].second);
  EXPECT_EQ(advertise["op"], "advertise");
  const json channel = advertise["channels"][0];
  EXPECT_EQ(channel["topic"], "/hand/commands");
  EXPECT_EQ(channel["encoding"], "json");
  EXPECT_EQ(channel["schemaName"], "std_msgs/msg/Float64MultiArray");
  uint64_t previous = 0;
  for (size_t i = 1; i < sent.size(); ++i) {
    const std::string& frame = sent[i].first;
    ASSERT_TRUE(sent[i].second);
    ASSERT_GT(frame.size(), 5u);
    EXPECT_EQ(frame[0], '\x01');  // clientMessageData (0x02 is a service call request)
    const uint32_t id =
        static_cast<unsigned char>(frame[1]) | (static_cast<unsigned char>(frame[2]) << 8) |
        (static_cast<unsigned char>(frame[3]) << 16) | (static_cast<unsigned char>(frame[4]) << 24);
    EXPECT_EQ(id, channel["id"].get<uint32_t>());
    const json m = json::parse(frame.substr(5));
    EXPECT_DOUBLE_EQ(m["data"][1].get<double>(), -1.0);
    const uint64_t seq = std::stoull(m["layout"]["dim"][0]["label"].get<std::string>().substr(4));
    EXPECT_EQ(seq, previous + 1);
    previous = seq;
  }
}

TEST(BridgeRobotOutput, FoxgloveWithoutClientPublishNeverPublishes) {
  Rig rig;
  auto out = rig.Open(BridgeProtocol::kFoxglove, Reordered("sensor_msgs/msg/JointState"));
  out->Send(Command(0, 0, 0));
  rig.link->Open();
  rig.link->Receive(R"({"op":"serverInfo","name":"b","capabilities":[]})", false);
  ASSERT_TRUE(WaitFor([&] { return out->errors() >= 3; }));
  EXPECT_TRUE(rig.link->sent().empty());
  EXPECT_NE(out->Json()["last_error"].get<std::string>().find("clientPublish"), std::string::npos);
}

TEST(BridgeRobotOutput, FoxgloveSubscribesToTheMeasuredTopicAndReadsIt) {
  Rig rig;
  RobotOutputConfig c = Reordered("sensor_msgs/msg/JointState");
  c.measured_topic = "/hand/measured";
  auto out = rig.Open(BridgeProtocol::kFoxglove, c);
  rig.link->Open();
  rig.link->Receive(R"({"op":"serverInfo","name":"b","capabilities":["clientPublish"]})", false);
  rig.link->Receive(R"({"op":"advertise","channels":[
      {"id":4,"topic":"/other","encoding":"json","schemaName":"x"},
      {"id":9,"topic":"/hand/measured","encoding":"json","schemaName":"sensor_msgs/msg/JointState"}]})",
                    false);
  const auto sent = rig.link->sent();
  ASSERT_GE(sent.size(), 2u);
  const json subscribe = json::parse(sent[1].first);
  EXPECT_EQ(subscribe["op"], "subscribe");
  EXPECT_EQ(subscribe["subscriptions"][0]["channelId"], 9);
  const uint32_t sub = subscribe["subscriptions"][0]["id"].get<uint32_t>();
  std::string data(13, '\0');
  data[0] = '\x01';
  for (int i = 0; i < 4; ++i) data[1 + i] = static_cast<char>((sub >> (8 * i)) & 0xff);
  data +=
      R"({"header":{"stamp":{"sec":2,"nanosec":5}},"name":["j_c","j_a"],"position":[3.0,-0.5]})";
  rig.link->Receive(data, true);
  const json measured = out->Json()["measured"];
  EXPECT_EQ(measured["name"], json({"j_c", "j_a"}));
  EXPECT_EQ(measured["position"], json({3.0, -0.5}));
  EXPECT_EQ(measured["stamp_ns"], 2'000'000'005);
}

TEST(BridgeRobotOutput, RosbridgeAdvertisesSubscribesAndPublishesAtTheRate) {
  Rig rig;
  RobotOutputConfig c = Reordered("sensor_msgs/msg/JointState");
  c.measured_topic = "/joint_states";
  c.rate_hz = 100;
  auto out = rig.Open(BridgeProtocol::kRosbridge, c);
  EXPECT_EQ(rig.subprotocol, "");
  out->Send(Command(0.5, 0.25, -0.1));
  rig.link->Open();
  ASSERT_TRUE(WaitFor([&] { return rig.link->sent().size() >= 6; }));
  const auto sent = rig.link->sent();
  const json advertise = json::parse(sent[0].first);
  EXPECT_EQ(advertise["op"], "advertise");
  EXPECT_EQ(advertise["topic"], "/hand/commands");
  EXPECT_EQ(advertise["type"], "sensor_msgs/msg/JointState");
  const json subscribe = json::parse(sent[1].first);
  EXPECT_EQ(subscribe["op"], "subscribe");
  EXPECT_EQ(subscribe["topic"], "/joint_states");
  int64_t previous = 0;
  for (size_t i = 2; i < sent.size(); ++i) {
    const json publish = json::parse(sent[i].first);
    EXPECT_EQ(publish["op"], "publish");
    EXPECT_EQ(publish["topic"], "/hand/commands");
    EXPECT_EQ(publish["msg"]["name"], json({"j_c", "j_a"}));
    const json stamp = publish["msg"]["header"]["stamp"];
    const int64_t ns =
        stamp["sec"].get<int64_t>() * 1'000'000'000 + stamp["nanosec"].get<int64_t>();
    EXPECT_GT(ns, previous);
    previous = ns;
  }
  rig.link->Receive(
      R"({"op":"publish","topic":"/joint_states","msg":{"name":["j_c"],"position":[1.5]}})", false);
  EXPECT_EQ(out->Json()["measured"]["position"], json({1.5}));
  rig.link->Receive(R"({"op":"status","level":"error","msg":"unknown type"})", false);
  EXPECT_EQ(out->Json()["last_error"], "rosbridge: unknown type");
  rig.link->Receive(R"({"op":"publish","topic":"/joint_states","msg":7})", false);  // ignored
  rig.link->Receive(R"({"op":5})", false);  // not understood: an error, never a throw
  EXPECT_NE(out->Json()["last_error"].get<std::string>().find("not understood"), std::string::npos);
}

TEST(BridgeRobotOutput, RosbridgeSpeaksTheRos1SpellingOfARos1Type) {
  Rig rig;
  RobotOutputConfig c = Reordered("sensor_msgs/JointState");
  c.measured_topic = "/allegroHand_0/joint_states";
  auto out = rig.Open(BridgeProtocol::kRosbridge, c);
  rig.link->Open();
  const auto sent = rig.link->sent();
  ASSERT_GE(sent.size(), 2u);
  EXPECT_EQ(json::parse(sent[0].first)["type"], "sensor_msgs/JointState");
  EXPECT_EQ(json::parse(sent[1].first)["type"], "sensor_msgs/JointState");
}

TEST(BridgeRobotOutput, HoldsTheLastCommandAndCountsWhatItCouldNotSend) {
  Rig rig;
  auto out = rig.Open(BridgeProtocol::kRosbridge, Reordered("std_msgs/msg/Float64MultiArray"));
  out->Send(Command(0.5, 0.25, -0.1));
  ASSERT_TRUE(WaitFor([&] { return out->errors() >= 2; }));  // not connected yet
  EXPECT_EQ(out->sent(), 0u);
  rig.link->Open();
  ASSERT_TRUE(WaitFor([&] { return out->sent() >= 5; }));  // one command, held
  for (const auto& [text, binary] : rig.link->sent()) {
    const json m = json::parse(text);
    if (m["op"] == "publish") {
      EXPECT_DOUBLE_EQ(m["msg"]["data"][1].get<double>(), -1.0);
    }
  }
  EXPECT_EQ(out->Json()["commanded"]["name"], json({"j_c", "j_a"}));
}

TEST(RobotOutputSpec, BridgeSpecsAreParsedAndBadOnesRefused) {
  Rig rig;
  const WsLinkFactory none;
  EXPECT_THROW(OpenRobotOutput("foxglove:ws://127.0.0.1:8765/t"), std::invalid_argument);
  for (const char* bad :
       {"foxglove:127.0.0.1:8765/t", "foxglove:ws://127.0.0.1:8765",
        "rosbridge:ws://127.0.0.1:9090/", "rosbridge:ws:///t", "rosbridge:http://h:1/t"}) {
    EXPECT_THROW(OpenRobotOutput(bad, {},
                                 [](const std::string&, const std::string&,
                                    WsLink::Handlers) -> std::unique_ptr<WsLink> {
                                   ADD_FAILURE() << "no link for a bad spec";
                                   return nullptr;
                                 }),
                 std::invalid_argument)
        << bad;
  }
}

TEST(RobotOutputConfig, TheSectionIsReadAndRoundTrips) {
  const json patch = {{"robot_output",
                       {{"type", "std_msgs/msg/Float64MultiArray"},
                        {"joints", {"index_proximal", "thumb_rotation"}},
                        {"offset", {{"index_proximal", 0.5}}},
                        {"scale", {{"thumb_rotation", -1.0}}},
                        {"rate_hz", 100},
                        {"measured_topic", "/joint_states"}}}};
  const TeleopConfig c = ApplyConfigJson(DefaultConfig(), patch);
  EXPECT_EQ(c.robot_output.type, "std_msgs/msg/Float64MultiArray");
  EXPECT_EQ(c.robot_output.joints.size(), 2u);
  EXPECT_DOUBLE_EQ(c.robot_output.offset.at("index_proximal"), 0.5);
  EXPECT_DOUBLE_EQ(c.robot_output.scale.at("thumb_rotation"), -1.0);
  EXPECT_DOUBLE_EQ(c.robot_output.rate_hz, 100);
  EXPECT_EQ(c.robot_output.measured_topic, "/joint_states");
  const TeleopConfig again = ApplyConfigJson(DefaultConfig(), ConfigToJson(c));
  EXPECT_EQ(ConfigToJson(again)["robot_output"], ConfigToJson(c)["robot_output"]);
}

TEST(RobotOutputConfig, BadValuesAreRefusedNamingTheKey) {
  const auto refusal = [](const json& section) {
    try {
      ApplyConfigJson(DefaultConfig(), {{"robot_output", section}});
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refusal({{"type", "std_msgs/String"}}).find("robot_output.type"), std::string::npos);
  EXPECT_NE(refusal({{"joints", {"a", "a"}}}).find("twice"), std::string::npos);
  EXPECT_NE(refusal({{"joints", "a"}}).find("robot_output.joints"), std::string::npos);
  EXPECT_NE(refusal({{"scale", {{"a", 0}}}}).find("robot_output.scale.a"), std::string::npos);
  EXPECT_NE(refusal({{"offset", {{"a", "x"}}}}).find("robot_output.offset.a"), std::string::npos);
  EXPECT_NE(refusal({{"rate_hz", 0}}).find("robot_output.rate_hz"), std::string::npos);
  EXPECT_NE(refusal({{"rate_hz", 5000}}).find("robot_output.rate_hz"), std::string::npos);
  EXPECT_NE(refusal({{"measured_topic", ""}}).find("measured_topic"), std::string::npos);
  EXPECT_NE(refusal({{"speed", 1}}).find("unknown key 'robot_output.speed'"), std::string::npos);
}

TEST(RobotOutputConfig, JointsOffsetAndScaleMustNameIndependentJointsOfTheHand) {
  const urdf::HandModel model =
      urdf::HandModel::FromFile(std::string(TELEOP_TEST_DATA_DIR) + "/mimic_hand.urdf",
                                {{"thumb", "thumb_tip"}, {"index", "index_tip"}});
  const auto refusal = [&](const json& section) {
    try {
      CheckRobotOutputJoints(ApplyRobotOutputJson({}, section), model);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  std::vector<std::string> independent, mimic;
  for (const auto& joint : model.joints()) {
    if (joint.independent_index >= 0) independent.push_back(joint.name);
    if (joint.independent_index < 0 && joint.mimic) mimic.push_back(joint.name);
  }
  ASSERT_FALSE(mimic.empty());
  EXPECT_EQ(refusal({{"joints", {independent[1], independent[0]}}}), "accepted");
  EXPECT_NE(refusal({{"joints", {independent[0], "no_such_joint"}}}).find("robot_output.joints[1]"),
            std::string::npos);
  EXPECT_NE(refusal({{"joints", {mimic[0]}}}).find("not an independent joint"), std::string::npos);
  EXPECT_NE(
      refusal({{"offset", {{"no_such_joint", 1.0}}}}).find("robot_output.offset.no_such_joint"),
      std::string::npos);
  EXPECT_NE(refusal({{"joints", {independent[0]}}, {"scale", {{independent[1], 2.0}}}})
                .find("does not send"),
            std::string::npos);
}

}  // namespace
}  // namespace teleop::server::app
