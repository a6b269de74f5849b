#include "server/net/rosbridge_protocol.h"

#include <gtest/gtest.h>

#include <vector>

#include "server/api/services.h"
#include "server/net/hub.h"
#include "server/net/rosapi.h"

namespace teleop::server::net {
namespace {

using nlohmann::json;

/// Records what the protocol asks; CallService answers at once with `answer`.
class FakePeer : public RosbridgePeer {
 public:
  void Send(const json& message) override { sent.push_back(message); }
  void SetSubscription(size_t topic, bool on, int64_t throttle_ns, size_t queue_length) override {
    subscriptions.push_back({topic, on, throttle_ns, queue_length});
  }
  void CallService(const std::string& name, const json& args,
                   std::function<void(const ServiceResult&)> done) override {
    calls.push_back({name, args});
    done(answer);
  }
  void CountBadMessage() override { ++bad; }
  Access::Check Authenticate(const Access::RosAuth& auth) override {
    auths.push_back(auth);
    return auth_answer;
  }

  struct Subscription {
    size_t topic;
    bool on;
    int64_t throttle_ns;
    size_t queue_length;
  };
  std::vector<json> sent;
  std::vector<Subscription> subscriptions;
  std::vector<std::pair<std::string, json>> calls;
  ServiceResult answer = ServiceResult::Ok({{"estop", true}});
  std::vector<Access::RosAuth> auths;
  Access::Check auth_answer;
  int bad = 0;
};

class Rosbridge : public ::testing::Test {
 protected:
  void Handle(const json& message) { protocol_.Handle(message.dump(), true, peer_); }
  size_t Index(const std::string& topic) { return static_cast<size_t>(Hub::TopicIndex(topic)); }

  RosbridgeProtocol observer_{Access::Grant::kObserver,
                              [] { return std::string("<robot name=\"r\"/>"); }, 1000};
  RosbridgeProtocol& protocol_ = observer_;
  FakePeer peer_;
};

TEST_F(Rosbridge, SubscribeWithRosFieldsSetsTheThrottle) {
  Handle({{"op", "subscribe"},
          {"id", "subscribe:/hand/joint_states:1"},
          {"topic", "hand/joint_states"},  // a relative name, as roslib may send one
          {"type", "sensor_msgs/JointState"},
          {"compression", "none"},
          {"throttle_rate", 100},
          {"queue_length", 1}});
  ASSERT_EQ(peer_.subscriptions.size(), 1u);
  EXPECT_EQ(peer_.subscriptions[0].topic, Index("/hand/joint_states"));
  EXPECT_TRUE(peer_.subscriptions[0].on);
  EXPECT_EQ(peer_.subscriptions[0].throttle_ns, 100'000'000);
  EXPECT_EQ(peer_.bad, 0);
  // A second subscriber (another id) without throttle: the topic goes at full rate.
  Handle({{"op", "subscribe"}, {"id", "b"}, {"topic", "/hand/joint_states"}});
  EXPECT_EQ(peer_.subscriptions.back().throttle_ns, 0);
  // The first one leaving keeps the topic on for the second.
  Handle({{"op", "unsubscribe"},
          {"id", "subscribe:/hand/joint_states:1"},
          {"topic", "/hand/joint_states"}});
  EXPECT_TRUE(peer_.subscriptions.back().on);
  Handle({{"op", "unsubscribe"}, {"id", "b"}, {"topic", "/hand/joint_states"}});
  EXPECT_FALSE(peer_.subscriptions.back().on);
}

TEST_F(Rosbridge, QueueLengthIsTheLongestSubscribersAndBounded) {
  Handle({{"op", "subscribe"}, {"id", "a"}, {"topic", "/status"}});
  EXPECT_EQ(peer_.subscriptions.back().queue_length, 1u);  // default: the newest only
  Handle({{"op", "subscribe"}, {"id", "b"}, {"topic", "/status"}, {"queue_length", 0}});
  EXPECT_EQ(peer_.subscriptions.back().queue_length, 1u);  // roslib's default 0 is 1
  Handle({{"op", "subscribe"}, {"id", "c"}, {"topic", "/status"}, {"queue_length", 5}});
  EXPECT_EQ(peer_.subscriptions.back().queue_length, 5u);
  Handle({{"op", "subscribe"}, {"id", "d"}, {"topic", "/status"}, {"queue_length", 1000000}});
  EXPECT_EQ(peer_.subscriptions.back().queue_length, RosbridgeProtocol::kMaxQueueLength);
  Handle({{"op", "unsubscribe"}, {"id", "d"}, {"topic", "/status"}});
  EXPECT_EQ(peer_.subscriptions.back().queue_length, 5u);  // c's is now the longest
  Handle({{"op", "subscribe"}, {"id", "e"}, {"topic", "/status"}, {"queue_length", -1}});
  EXPECT_EQ(peer_.sent.back()["error"]["code"], "bad_request");
  EXPECT_EQ(peer_.subscriptions.back().queue_length, 5u);  // refused: nothing changed
}

TEST_F(Rosbridge, BadSubscriptionsGetStatusErrors) {
  const std::vector<std::pair<json, std::string>> cases = {
      {{{"op", "subscribe"}, {"id", 1}, {"topic", "/nope"}}, "unknown_topic"},
      {{{"op", "subscribe"}, {"id", 1}, {"topic", "/status"}, {"type", "std_msgs/String"}},
       "type_mismatch"},
      {{{"op", "subscribe"}, {"id", 1}, {"topic", "/status"}, {"throttle_rate", -5}},
       "bad_request"},
      {{{"op", "subscribe"}, {"id", 1}, {"topic", "/status"}, {"compression", "cbor"}},
       "unsupported_compression"},
      {{{"op", "advertise"}, {"id", 1}, {"topic", "/hand/joint_states"}, {"type", "x/Y"}},
       "read_only_topic"},
      {{{"op", "publish"}, {"id", 1}, {"topic", "/status"}, {"msg", json::object()}},
       "read_only_topic"},
      {{{"op", "launch"}, {"id", 1}}, "unknown_op"},
  };
  for (const auto& [message, code] : cases) {
    peer_.sent.clear();
    Handle(message);
    ASSERT_EQ(peer_.sent.size(), 1u) << message.dump();
    EXPECT_EQ(peer_.sent[0]["op"], "status") << message.dump();
    EXPECT_EQ(peer_.sent[0]["level"], "error");
    EXPECT_EQ(peer_.sent[0]["id"], 1);
    EXPECT_EQ(peer_.sent[0]["error"]["code"], code) << message.dump();
    EXPECT_TRUE(peer_.sent[0]["msg"].is_string());
  }
  EXPECT_TRUE(peer_.subscriptions.empty());
  EXPECT_EQ(peer_.bad, static_cast<int>(cases.size()));
}

TEST_F(Rosbridge, ObserverEstopIsAFailedCallAndNeverRuns) {
  Handle({{"op", "call_service"}, {"id", "c1"}, {"service", "/estop"}, {"args", json::array()}});
  ASSERT_EQ(peer_.sent.size(), 1u);
  const json& reply = peer_.sent[0];
  EXPECT_EQ(reply["op"], "service_response");
  EXPECT_EQ(reply["id"], "c1");
  EXPECT_EQ(reply["result"], false);
  EXPECT_TRUE(reply["values"].is_string());
  EXPECT_NE(reply["values"].get<std::string>().find("operator"), std::string::npos);
  EXPECT_EQ(reply["status"], 403);
  EXPECT_TRUE(peer_.calls.empty());
}

TEST_F(Rosbridge, OperatorTriggerCallAnswersValuesWithSuccess) {
  RosbridgeProtocol operator_protocol(Access::Grant::kOperator, nullptr, 1000);
  operator_protocol.Handle(R"({"op":"call_service","id":"c2","service":"estop","args":[]})", true,
                           peer_);
  ASSERT_EQ(peer_.calls.size(), 1u);
  EXPECT_EQ(peer_.calls[0].first, "estop");
  EXPECT_EQ(peer_.calls[0].second, json::object());
  ASSERT_EQ(peer_.sent.size(), 1u);
  EXPECT_EQ(peer_.sent[0]["result"], true);
  EXPECT_EQ(peer_.sent[0]["values"]["estop"], true);
  EXPECT_EQ(peer_.sent[0]["values"]["success"], true);
  EXPECT_TRUE(peer_.sent[0]["values"]["message"].is_string());
  // A refused init answers 200 with started false: the Trigger says success false.
  peer_.answer = ServiceResult::Ok({{"started", false}, {"reason", "not calibrated"}});
  operator_protocol.Handle(R"({"op":"call_service","id":"c3","service":"bh4/init"})", true, peer_);
  EXPECT_EQ(peer_.calls.back().first, "init");
  EXPECT_EQ(peer_.sent.back()["result"], true);
  EXPECT_EQ(peer_.sent.back()["values"]["success"], false);
  EXPECT_EQ(peer_.sent.back()["values"]["message"], "not calibrated");
  // A failed call (the service answered an error) is result false with the reason.
  peer_.answer = ServiceResult::Error(409, "no_lease", "another operator holds control");
  operator_protocol.Handle(R"({"op":"call_service","id":"c4","service":"/resume"})", true, peer_);
  EXPECT_EQ(peer_.sent.back()["result"], false);
  EXPECT_EQ(peer_.sent.back()["values"], "another operator holds control");
  EXPECT_EQ(peer_.sent.back()["error"]["code"], "no_lease");
}

TEST_F(Rosbridge, UnknownServiceAndBadArgsAreRefused) {
  Handle({{"op", "call_service"}, {"id", 5}, {"service", "/no/such"}});
  EXPECT_EQ(peer_.sent.back()["op"], "service_response");
  EXPECT_EQ(peer_.sent.back()["result"], false);
  EXPECT_EQ(peer_.sent.back()["status"], 404);
  Handle({{"op", "call_service"}, {"id", 6}, {"service", "state.get"}, {"args", {1, 2}}});
  EXPECT_EQ(peer_.sent.back()["op"], "status");
  EXPECT_EQ(peer_.sent.back()["error"]["code"], "bad_request");
  EXPECT_TRUE(peer_.calls.empty());
}

TEST_F(Rosbridge, FragmentsReassembleInAnyOrder) {
  const std::string whole = json({{"op", "subscribe"}, {"id", "s"}, {"topic", "/scene"}}).dump();
  const size_t third = whole.size() / 3;
  const std::vector<std::string> parts = {whole.substr(0, third), whole.substr(third, third),
                                          whole.substr(2 * third)};
  for (const size_t num : {2u, 0u, 1u}) {
    EXPECT_TRUE(peer_.subscriptions.empty());
    Handle({{"op", "fragment"}, {"id", "f1"}, {"data", parts[num]}, {"num", num}, {"total", 3}});
  }
  ASSERT_EQ(peer_.subscriptions.size(), 1u);
  EXPECT_EQ(peer_.subscriptions[0].topic, Index("/scene"));
  EXPECT_EQ(peer_.bad, 0);
}

TEST_F(Rosbridge, BadOrOversizedFragmentsAreRefused) {
  Handle({{"op", "fragment"}, {"id", "f"}, {"data", "x"}, {"num", 3}, {"total", 3}});
  EXPECT_EQ(peer_.sent.back()["error"]["code"], "bad_fragment");
  Handle({{"op", "fragment"},
          {"id", "big"},
          {"data", std::string(600, 'a')},
          {"num", 0},
          {"total", 3}});
  Handle({{"op", "fragment"},
          {"id", "big"},
          {"data", std::string(600, 'a')},
          {"num", 1},
          {"total", 3}});
  EXPECT_EQ(peer_.sent.back()["error"]["code"], "too_large");  // over the 1000-byte limit
  for (int i = 0; i < 4; ++i)
    Handle({{"op", "fragment"},
            {"id", "p" + std::to_string(i)},
            {"data", "{"},
            {"num", 0},
            {"total", 2}});
  Handle({{"op", "fragment"}, {"id", "p9"}, {"data", "{"}, {"num", 0}, {"total", 2}});
  EXPECT_EQ(peer_.sent.back()["error"]["code"], "too_many_fragments");
  Handle({{"op", "fragment"}, {"id", "p0"}, {"data", "]"}, {"num", 1}, {"total", 2}});
  EXPECT_EQ(peer_.sent.back()["error"]["code"], "bad_json");
}

TEST_F(Rosbridge, SetLevelNoneSilencesStatusErrors) {
  Handle({{"op", "set_level"}, {"level", "none"}});
  Handle({{"op", "subscribe"}, {"topic", "/nope"}});
  EXPECT_TRUE(peer_.sent.empty());
  EXPECT_EQ(peer_.bad, 1);
}

TEST_F(Rosbridge, RosapiListsEveryTopicWithTypeAndDefinition) {
  Handle({{"op", "call_service"}, {"id", 1}, {"service", "rosapi/topics_and_raw_types"}});
  const json& values = peer_.sent.back()["values"];
  ASSERT_EQ(values["topics"].size(), server::Topics().size());
  for (size_t i = 0; i < server::Topics().size(); ++i) {
    EXPECT_EQ(values["topics"][i], server::Topics()[i].name);
    EXPECT_EQ(values["types"][i], server::Topics()[i].type);
    EXPECT_FALSE(values["typedefs_full_text"][i].get<std::string>().empty());
  }
  const std::string joint_state = MessageDefinition("sensor_msgs/msg/JointState");
  EXPECT_EQ(joint_state.substr(0, joint_state.find('\n')), "std_msgs/Header header");
  EXPECT_NE(joint_state.find("float64[] effort\n"), std::string::npos);
  EXPECT_NE(joint_state.find("MSG: std_msgs/Header\n"), std::string::npos);
  EXPECT_NE(joint_state.find("MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"),
            std::string::npos);
  EXPECT_EQ(MessageDefinition("nope/msg/Nope"), "");
}

TEST_F(Rosbridge, CameraInfoTopicsHaveTheirTypeAndFullDefinition) {
  for (const char* topic : {"/camera/left/camera_info", "/camera/right/camera_info"}) {
    Handle({{"op", "call_service"},
            {"id", 1},
            {"service", "/rosapi/topic_type"},
            {"args", {{"topic", topic}}}});
    EXPECT_EQ(peer_.sent.back()["values"]["type"], "sensor_msgs/msg/CameraInfo") << topic;
  }
  const std::string info = MessageDefinition("sensor_msgs/msg/CameraInfo");
  EXPECT_NE(info.find("float64[9] k\n"), std::string::npos);
  EXPECT_NE(info.find("float64[12] p\n"), std::string::npos);
  EXPECT_NE(info.find("MSG: sensor_msgs/RegionOfInterest\n"), std::string::npos);
}

TEST_F(Rosbridge, RosapiTypesNodesServicesAndRobotDescription) {
  const auto call = [this](const std::string& service, const json& args) {
    Handle({{"op", "call_service"}, {"id", 1}, {"service", service}, {"args", args}});
    return peer_.sent.back()["values"];
  };
  EXPECT_EQ(call("/rosapi/topic_type", {{"topic", "/hand/joint_states"}})["type"],
            "sensor_msgs/msg/JointState");
  EXPECT_EQ(call("/rosapi/service_type", {{"service", "/estop"}})["type"], "std_srvs/Trigger");
  EXPECT_EQ(call("/rosapi/service_type", {{"service", "/rosapi/nodes"}})["type"], "rosapi/Nodes");
  const json services = call("/rosapi/services", json::array())["services"];
  EXPECT_NE(std::find(services.begin(), services.end(), "/bh4/state/get"), services.end());
  EXPECT_NE(std::find(services.begin(), services.end(), "/estop"), services.end());
  EXPECT_NE(std::find(services.begin(), services.end(), "/rosapi/get_param"), services.end());
  EXPECT_EQ(call("/rosapi/nodes", json::object())["nodes"][0], "/bh4_teleop");
  const json param = call("rosapi/get_param", {{"name", "/robot_description"}});
  EXPECT_EQ(json::parse(param["value"].get<std::string>()), "<robot name=\"r\"/>");
  EXPECT_EQ(call("/rosapi/get_param",
                 {{"name", "/robot_state_publisher:robot_description"}})["successful"],
            true);
  const json missing = call("/rosapi/get_param", {{"name", "/nope"}});
  EXPECT_EQ(missing["successful"], false);
  EXPECT_EQ(call("/rosapi/get_param", {{"name", "/nope"}, {"default", "3"}})["value"], "3");
  Handle({{"op", "call_service"}, {"id", 1}, {"service", "/rosapi/topic_type"}});
  EXPECT_EQ(peer_.sent.back()["result"], false);  // no 'topic'
}

}  // namespace
}  // namespace teleop::server::net

namespace teleop::server::net {
namespace {

// A session without a grant may only authenticate (and set its level); rosauth's fields,
// t and end as numbers or ROS times, go to the peer; what it grants is the protocol's role.
TEST(RosbridgeAuth, WithoutAGrantOnlyAuthPassesThenTheGrantHolds) {
  FakePeer peer;
  RosbridgeProtocol protocol(Access::Grant::kNone, nullptr, 1000);
  protocol.Handle(R"({"op":"subscribe","id":"s1","topic":"/hand/joint_states"})", true, peer);
  protocol.Handle(R"({"op":"call_service","id":"c1","service":"/rosapi/topics"})", true, peer);
  ASSERT_EQ(peer.sent.size(), 2u);
  EXPECT_EQ(peer.sent[0]["error"]["code"], "unauthenticated");
  EXPECT_EQ(peer.sent[1]["error"]["code"], "unauthenticated");
  EXPECT_TRUE(peer.subscriptions.empty());
  EXPECT_TRUE(peer.calls.empty());

  peer.auth_answer.status = 403;
  peer.auth_answer.message = "wrong MAC";
  protocol.Handle(R"({"op":"auth","mac":"ab","client":"c","dest":"d","rand":"r",
                      "t":{"secs":1700000000,"nsecs":5},"level":"admin","end":1700003600})",
                  true, peer);
  ASSERT_EQ(peer.auths.size(), 1u);
  EXPECT_EQ(peer.auths[0].mac, "ab");
  EXPECT_EQ(peer.auths[0].t_s, 1700000000);
  EXPECT_EQ(peer.auths[0].end_s, 1700003600);
  EXPECT_EQ(peer.auths[0].level, "admin");
  EXPECT_EQ(peer.sent.back()["error"]["code"], "unauthorized");
  protocol.Handle(R"({"op":"auth","id":"a2","mac":"ab","client":"c","dest":"d","rand":"r",
                      "t":1700000000,"level":"admin","end":1700003600})",
                  true, peer);
  EXPECT_EQ(peer.sent.back()["error"]["code"], "unauthorized");
  EXPECT_EQ(peer.sent.back()["id"], "a2");
  protocol.Handle(R"({"op":"auth","mac":"ab","client":"c"})", true, peer);
  EXPECT_EQ(peer.sent.back()["error"]["code"], "bad_request");

  peer.auth_answer = Access::Check{};
  peer.auth_answer.grant = Access::Grant::kOperator;
  protocol.Handle(R"({"op":"auth","id":"a3","mac":"ab","client":"c","dest":"d","rand":"r",
                      "t":1700000000,"level":"admin","end":1700003600})",
                  true, peer);
  EXPECT_EQ(peer.sent.back()["op"], "status");
  EXPECT_EQ(peer.sent.back()["level"], "info");
  EXPECT_EQ(peer.sent.back()["role"], "operator");
  protocol.Handle(R"({"op":"call_service","id":"c2","service":"estop"})", true, peer);
  ASSERT_EQ(peer.calls.size(), 1u);
  EXPECT_EQ(peer.calls[0].first, "estop");
  // A later observer credential does not lower it.
  peer.auth_answer.grant = Access::Grant::kObserver;
  protocol.Handle(R"({"op":"auth","mac":"ab","client":"c","dest":"d","rand":"r",
                      "t":1700000000,"level":"user","end":1700003600})",
                  true, peer);
  EXPECT_EQ(peer.sent.back()["role"], "operator");
}

}  // namespace
}  // namespace teleop::server::net
