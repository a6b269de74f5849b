#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

#include "server/api/services.h"
#include "server/net/http_server.h"
#include "tests/support/http_client_test.h"

namespace teleop::server::net {
namespace {

using testing::FakeController;
using testing::FakeServed;
using testing::WithToken;
using testing::WsClient;

constexpr const char* kToken = "fedcba9876543210fedcba9876543210";

class WsSession : public ::testing::Test {
 protected:
  unsigned short port() const { return served_.port(); }
  std::string Origin() const { return "http://127.0.0.1:" + std::to_string(port()); }
  void WaitClients(size_t count) { ASSERT_TRUE(served_.WaitClients(count)); }

  FakeServed served_{WithToken(kToken)};
  FakeController& controller_ = served_.controller();
  Hub* const hub_ = &served_.hub();
};

TEST_F(WsSession, ObserverReceivesPublishedTopicsWithStamps) {
  WsClient client(port(), "/ws");
  ASSERT_EQ(client.handshake_status, 101);
  const auto hello = client.ReadOp("hello");
  ASSERT_TRUE(hello);
  EXPECT_EQ((*hello)["role"], "observer");
  EXPECT_EQ((*hello)["subscribed"], nlohmann::json::array());
  ASSERT_TRUE(client.Subscribe({"/hand/joint_states"}));
  WaitClients(1);
  hub_->Publish("/hand/joint_states", {{"name", {"j1"}}, {"position", {0.5}}}, 123456789);
  const auto message = client.ReadOp("publish");
  ASSERT_TRUE(message);
  EXPECT_EQ((*message)["topic"], "/hand/joint_states");
  EXPECT_EQ((*message)["stamp_ns"], 123456789);
  EXPECT_EQ((*message)["msg"]["position"][0], 0.5);
}

TEST_F(WsSession, QueueLengthKeepsThatManyNewestMessagesOfATopic) {
  WsClient queued(port(), "/ws");
  WsClient newest(port(), "/ws");
  ASSERT_TRUE(queued.ReadOp("hello"));
  ASSERT_TRUE(newest.ReadOp("hello"));
  queued.SendJson({{"op", "subscribe"}, {"topic", "/status"}, {"queue_length", 3}, {"id", "q"}});
  ASSERT_TRUE(queued.ReadOp("subscribed", "q"));
  ASSERT_TRUE(newest.Subscribe({"/status"}));
  WaitClients(2);
  {
    const Hub::FrameBatch batch(*hub_);  // nothing goes out until it ends: all five queue
    for (int n = 1; n <= 5; ++n) hub_->Publish("/status", {{"n", n}}, n);
  }
  const auto read = [](WsClient& client, size_t count) {
    std::vector<int> got;
    while (got.size() < count) {
      const auto m = client.ReadUntil([](const nlohmann::json& j) { return j.contains("msg"); });
      if (!m) break;
      got.push_back((*m)["msg"]["n"]);
    }
    return got;
  };
  EXPECT_EQ(read(queued, 3), (std::vector<int>{3, 4, 5}));  // the 3 newest, in order
  EXPECT_EQ(read(newest, 1), (std::vector<int>{5}));
  // Drops: 2 for the queue of 3, 4 for the newest-only client.
  EXPECT_EQ(hub_->Stats()["drops"], 6);
  hub_->Publish("/status", {{"n", 6}}, 6);  // nothing else was left queued
  EXPECT_EQ(read(queued, 1), (std::vector<int>{6}));
  EXPECT_EQ(read(newest, 1), (std::vector<int>{6}));
}

TEST_F(WsSession, CameraFramesGoOnlyToSubscribersAsBinary) {
  WsClient subscriber(port(), "/ws");
  WsClient other(port(), "/ws");
  ASSERT_TRUE(subscriber.ReadOp("hello"));
  ASSERT_TRUE(other.ReadOp("hello"));
  WaitClients(2);
  EXPECT_FALSE(hub_->HasSubscribers("/camera/left"));
  ASSERT_TRUE(other.Subscribe({"/status"}));
  subscriber.SendJson({{"op", "subscribe"}, {"topic", "/camera/left"}});
  ASSERT_TRUE(subscriber.ReadOp("subscribed"));
  EXPECT_TRUE(hub_->HasSubscribers("/camera/left"));
  hub_->PublishImage("left", std::string("\xff\xd8jpegbytes\xff\xd9", 13), 42);
  hub_->Publish("/status", {{"marker", 1}}, 43);
  bool binary = false;
  const auto frame = subscriber.Read(std::chrono::seconds(5), &binary);
  ASSERT_TRUE(frame);
  ASSERT_TRUE(binary);
  const size_t newline = frame->find('\n');
  ASSERT_NE(newline, std::string::npos);
  const auto header = nlohmann::json::parse(frame->substr(0, newline));
  EXPECT_EQ(header["topic"], "/camera/left");
  EXPECT_EQ(header["camera"], "left");
  EXPECT_EQ(header["stamp_ns"], 42);
  EXPECT_EQ(frame->substr(newline + 1), std::string("\xff\xd8jpegbytes\xff\xd9", 13));
  // The other client gets the status but never a binary frame.
  const auto status = other.Read(std::chrono::seconds(5), &binary);
  ASSERT_TRUE(status);
  EXPECT_FALSE(binary);
  EXPECT_EQ(nlohmann::json::parse(*status)["topic"], "/status");
}

TEST_F(WsSession, UnsubscribeStopsATopic) {
  WsClient client(port(), "/ws");
  ASSERT_TRUE(client.ReadOp("hello"));
  ASSERT_TRUE(client.Subscribe({"/scene", "/status"}));
  client.SendJson({{"op", "unsubscribe"}, {"topic", "/scene"}, {"id", 7}});
  const auto ack = client.ReadOp("unsubscribed", 7);
  ASSERT_TRUE(ack);
  hub_->Publish("/scene", {{"x", 1}}, 1);
  hub_->Publish("/status", {{"x", 2}}, 2);
  const auto next = client.ReadOp("publish");
  ASSERT_TRUE(next);
  EXPECT_EQ((*next)["topic"], "/status");
}

TEST_F(WsSession, NothingArrivesUntilSubscribed) {
  WsClient quiet(port(), "/ws");
  WsClient listening(port(), "/ws");
  ASSERT_TRUE(quiet.ReadOp("hello"));
  ASSERT_TRUE(listening.ReadOp("hello"));
  ASSERT_TRUE(listening.Subscribe({"/status"}));
  WaitClients(2);
  for (const auto& topic : Hub::Topics())
    if (!FindTopic(topic)->binary) hub_->Publish(topic, {{"x", 1}}, 1);
  const auto status = listening.ReadOp("publish");
  ASSERT_TRUE(status);
  EXPECT_EQ((*status)["topic"], "/status");
  // A reply to the quiet client comes after anything published before it: none was.
  quiet.SendJson({{"op", "call_service"}, {"service", "state.get"}, {"id", "after"}});
  const auto first = quiet.ReadUntil([](const nlohmann::json&) { return true; });
  ASSERT_TRUE(first);
  EXPECT_EQ((*first)["op"], "service_response");
}

TEST_F(WsSession, ThrottleRateDropsMessagesWithinTheInterval) {
  WsClient throttled(port(), "/ws");
  WsClient full(port(), "/ws");
  ASSERT_TRUE(throttled.ReadOp("hello"));
  ASSERT_TRUE(full.ReadOp("hello"));
  throttled.SendJson({{"op", "subscribe"},
                      {"topic", "/scene"},
                      {"throttle_rate", 5000},
                      {"queue_length", 1},
                      {"id", "t"}});
  ASSERT_TRUE(throttled.ReadOp("subscribed", "t"));
  ASSERT_TRUE(throttled.Subscribe({"/status"}));
  ASSERT_TRUE(full.Subscribe({"/scene"}));
  WaitClients(2);
  for (int i = 1; i <= 5; ++i) hub_->Publish("/scene", {{"n", i}}, i);  // well within 5 s
  hub_->Publish("/status", {{"end", true}}, 6);
  std::vector<int> seen;
  const auto end = throttled.ReadUntil([&seen](const nlohmann::json& m) {
    if (m.value("topic", "") == "/scene") seen.push_back(m["msg"]["n"]);
    return m.value("topic", "") == "/status";
  });
  ASSERT_TRUE(end);
  EXPECT_EQ(seen, std::vector<int>{1});
  const auto last = full.ReadUntil([](const nlohmann::json& m) {
    return m.value("topic", "") == "/scene" && m["msg"]["n"] == 5;
  });
  EXPECT_TRUE(last);
}

TEST_F(WsSession, OperatorCallsTakeEffectObserverCallsAreRefused) {
  WsClient observer(port(), "/ws");
  ASSERT_TRUE(observer.ReadOp("hello"));
  observer.SendJson({{"op", "call_service"},
                     {"service", "estop"},
                     {"args", nlohmann::json::object()},
                     {"id", "o1"}});
  const auto refused = observer.ReadOp("service_response", "o1");
  ASSERT_TRUE(refused);
  EXPECT_EQ((*refused)["status"], 403);
  EXPECT_EQ((*refused)["result"], false);
  EXPECT_EQ((*refused)["error"]["code"], "forbidden");
  EXPECT_FALSE(controller_.estop());
  observer.SendJson({{"op", "call_service"}, {"service", "state.get"}, {"id", 2}});
  const auto state = observer.ReadOp("service_response", 2);
  ASSERT_TRUE(state);
  EXPECT_EQ((*state)["status"], 200);

  WsClient operator_client(port(), std::string("/ws?token=") + kToken, Origin());
  ASSERT_EQ(operator_client.handshake_status, 101);
  const auto hello = operator_client.ReadOp("hello");
  ASSERT_TRUE(hello);
  EXPECT_EQ((*hello)["role"], "operator");
  operator_client.SendJson({{"op", "call_service"},
                            {"service", "estop"},
                            {"args", nlohmann::json::object()},
                            {"id", 9}});
  const auto done = operator_client.ReadOp("service_response", 9);
  ASSERT_TRUE(done);
  EXPECT_EQ((*done)["status"], 200);
  EXPECT_TRUE(controller_.estop());
  operator_client.SendJson({{"op", "call_service"}, {"service", "no.such"}, {"id", 10}});
  const auto unknown = operator_client.ReadOp("service_response", 10);
  ASSERT_TRUE(unknown);
  EXPECT_EQ((*unknown)["status"], 404);
}

TEST_F(WsSession, RosNamesReachTheSameServices) {
  WsClient observer(port(), "/ws");
  ASSERT_TRUE(observer.ReadOp("hello"));
  observer.SendJson({{"op", "call_service"}, {"service", "/estop"}, {"id", "o"}});
  const auto refused = observer.ReadOp("service_response", "o");
  ASSERT_TRUE(refused);
  EXPECT_EQ((*refused)["status"], 403);
  EXPECT_EQ((*refused)["error"]["code"], "forbidden");
  observer.SendJson({{"op", "call_service"}, {"service", "/bh4/state/get"}, {"id", "s"}});
  const auto state = observer.ReadOp("service_response", "s");
  ASSERT_TRUE(state);
  EXPECT_EQ((*state)["status"], 200);
  EXPECT_EQ((*state)["service"], "/bh4/state/get");
  EXPECT_EQ(controller_.Calls(), std::vector<std::string>{"state.get"});

  WsClient operator_client(port(), std::string("/ws?token=") + kToken, Origin());
  ASSERT_TRUE(operator_client.ReadOp("hello"));
  operator_client.SendJson({{"op", "call_service"}, {"service", "/estop"}, {"id", 1}});
  const auto stopped = operator_client.ReadOp("service_response", 1);
  ASSERT_TRUE(stopped);
  EXPECT_EQ((*stopped)["status"], 200);
  EXPECT_EQ((*stopped)["service"], "/estop");
  EXPECT_TRUE(controller_.estop());
  operator_client.SendJson({{"op", "call_service"}, {"service", "/bh4/resume"}, {"id", 2}});
  const auto resumed = operator_client.ReadOp("service_response", 2);
  ASSERT_TRUE(resumed);
  EXPECT_EQ((*resumed)["status"], 200);
  EXPECT_FALSE(controller_.estop());
  for (const std::string unknown : {"/state.get", "/bh4/nothing", "/"}) {
    operator_client.SendJson({{"op", "call_service"}, {"service", unknown}, {"id", unknown}});
    const auto reply = operator_client.ReadOp("service_response", unknown);
    ASSERT_TRUE(reply) << unknown;
    EXPECT_EQ((*reply)["status"], 404) << unknown;
    EXPECT_EQ((*reply)["error"]["code"], "unknown_service") << unknown;
  }
  EXPECT_EQ(controller_.Calls(), (std::vector<std::string>{"state.get", "estop", "resume"}));
}

TEST_F(WsSession, EveryControlServiceIsRefusedToObservers) {
  WsClient observer(port(), "/ws");
  ASSERT_TRUE(observer.ReadOp("hello"));
  const std::vector<std::string> services = {"config.put",
                                             "mapping.put",
                                             "init",
                                             "estop",
                                             "resume",
                                             "clutch",
                                             "calibration.put",
                                             "calibration.capture",
                                             "calibration.solve",
                                             "calibration.save",
                                             "record.start",
                                             "record.stop",
                                             "source.put",
                                             "config.save",
                                             "control.acquire",
                                             "control.heartbeat",
                                             "control.release",
                                             "control.takeover",
                                             "control.grant",
                                             "audit.get",
                                             "grasps.save",
                                             "grasps.delete",
                                             "grasps.execute",
                                             "grasps.cancel"};
  for (const auto& spec : Services()) {  // the table agrees with the list above
    const bool listed = std::find(services.begin(), services.end(), spec.name) != services.end();
    EXPECT_EQ(spec.role == Role::kOperator, listed) << spec.name;
  }
  int id = 100;
  for (const auto& service : services) {
    observer.SendJson({{"op", "call_service"}, {"service", service}, {"id", ++id}});
    const auto reply = observer.ReadOp("service_response", id);
    ASSERT_TRUE(reply) << service;
    EXPECT_EQ((*reply)["status"], 403) << service;
  }
  EXPECT_TRUE(controller_.Calls().empty());
}

TEST_F(WsSession, WrongTokenOrForeignOriginIsRefusedAtUpgrade) {
  WsClient wrong(port(), "/ws?token=nope");
  EXPECT_EQ(wrong.handshake_status, 403);
  WsClient foreign(port(), std::string("/ws?token=") + kToken, "http://evil.example");
  EXPECT_EQ(foreign.handshake_status, 403);
  WsClient null_origin(port(), std::string("/ws?token=") + kToken, "null");
  EXPECT_EQ(null_origin.handshake_status, 403);
  WsClient other_port(port(), std::string("/ws?token=") + kToken, "http://127.0.0.1:1");
  EXPECT_EQ(other_port.handshake_status, 403);
  WsClient same_origin(port(), std::string("/ws?token=") + kToken, Origin());
  EXPECT_EQ(same_origin.handshake_status, 101);
  WsClient no_origin(port(), std::string("/ws?token=") + kToken);
  EXPECT_EQ(no_origin.handshake_status, 101);
  WsClient foreign_observer(port(), "/ws", "http://evil.example");
  ASSERT_EQ(foreign_observer.handshake_status, 101);
  const auto hello = foreign_observer.ReadOp("hello");
  ASSERT_TRUE(hello);
  EXPECT_EQ((*hello)["role"], "observer");
  WsClient elsewhere(port(), "/other");
  EXPECT_EQ(elsewhere.handshake_status, 404);
}

TEST_F(WsSession, BadMessagesGetErrorRepliesAndTheConnectionStays) {
  WsClient client(port(), std::string("/ws?token=") + kToken);
  ASSERT_TRUE(client.ReadOp("hello"));
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"not json", "bad_json"},
      {"[1,2,3]", "bad_request"},
      {R"({"op":5})", "bad_request"},
      {R"({"op":"launch"})", "unknown_op"},
      {R"({"op":"subscribe"})", "bad_request"},
      {R"({"op":"subscribe","topic":7})", "bad_request"},
      {R"({"op":"subscribe","topic":"/nope"})", "unknown_topic"},
      {R"({"op":"call_service"})", "bad_request"},
      {R"({"op":"call_service","service":"estop","args":[1]})", "bad_request"},
      {R"({"op":"call_service","service":"x","args":"\ud800"})", "bad_json"},
      {std::string(70 * 1024, ' '), "too_large"},
  };
  for (const auto& [text, code] : bad) {
    client.Send(text);
    const auto error = client.ReadOp("status");
    ASSERT_TRUE(error) << text.substr(0, 40);
    EXPECT_EQ((*error)["error"]["code"], code) << text.substr(0, 40);
    EXPECT_TRUE((*error)["error"]["message"].is_string());
  }
  client.Send(std::string("\x00\xff\xfe garbage", 11), true);
  const auto binary_error = client.ReadOp("status");
  ASSERT_TRUE(binary_error);
  EXPECT_EQ((*binary_error)["error"]["code"], "binary_not_supported");
  client.SendJson({{"op", "call_service"}, {"service", "resume"}, {"id", "still"}});
  const auto alive = client.ReadOp("service_response", "still");
  ASSERT_TRUE(alive);
  EXPECT_EQ((*alive)["status"], 200);
  EXPECT_FALSE(controller_.estop());
}

}  // namespace
}  // namespace teleop::server::net
