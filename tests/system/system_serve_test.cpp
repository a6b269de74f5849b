#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "server/app/teleop_system.h"
#include "server/net/http_server.h"
#include "tests/support/http_client_test.h"
#include "tests/support/served_system_test.h"
#include "tests/support/wait.h"
#include "vision/stereo_calibration.h"

namespace teleop::server {
namespace {

using namespace app;  // NOLINT: the system tests drive the application behind the network
using namespace net;  // NOLINT

namespace fs = std::filesystem;
using testing::Request;
using testing::WsClient;
using Verb = testing::http::verb;

constexpr const char* kToken = "00112233445566778899aabbccddeeff";

/// The real TeleopSystem (synthetic source, BH4) behind the real server.
class SystemServe : public ::testing::Test {
 protected:
  void Launch(const std::string& source, const std::string& record_dir = "") {
    tmp_ = fs::temp_directory_path() / ("teleop_system_" + std::to_string(::getpid()));
    fs::remove_all(tmp_);
    fs::create_directories(tmp_);
    SystemOptions options;
    options.source = source;
    options.calibration_path = (tmp_ / "stereo.yml").string();
    options.record_dir = record_dir;
    served_ = std::make_unique<testing::ServedSystem>(options, kToken);
    system_ = &served_->system();
    server_ = &served_->server();
  }
  void TearDown() override {
    served_.reset();
    fs::remove_all(tmp_);
  }
  testing::Reply Api(Verb verb, const std::string& path, const std::string& body = "",
                     bool auth = true) {
    std::map<std::string, std::string> headers;
    if (auth) headers["Authorization"] = std::string("Bearer ") + kToken;
    return Request(server_->port(), verb, "/api/v1/" + path, body, headers);
  }
  /// Waits until the pipeline has processed `count` more frames.
  void WaitFrames(int64_t count) {
    const int64_t target = system_->frames() + count;
    ASSERT_TRUE(testing::WaitFor([&] { return system_->frames() >= target; }))
        << system_->frames() << " of " << target << " frames";
  }

  fs::path tmp_;
  std::unique_ptr<testing::ServedSystem> served_;
  TeleopSystem* system_ = nullptr;  // of served_
  HttpServer* server_ = nullptr;
};

// "At the source rate" against the frames the pipeline actually processed meanwhile, not
// the wall clock: a loaded machine slows the source and the observer alike.
TEST_F(SystemServe, ObserverReceivesJointStatesAtTheSourceRate) {
  Launch("synthetic:pinch");
  ASSERT_GT(Api(Verb::get, "source", "", false).Json()["fps"].get<double>(), 0.0);
  WsClient observer(server_->port(), "/ws");
  ASSERT_TRUE(observer.ReadOp("hello"));
  ASSERT_TRUE(observer.Subscribe({"/hand/joint_states"}));
  constexpr int kJointStates = 30;
  const int64_t frames_before = system_->frames();
  int64_t last_stamp = -1, offset_ns = 0;
  bool stamps_increase = true;
  for (int joint_states = 0; joint_states < kJointStates; ++joint_states) {
    const auto message = observer.ReadUntil(
        [](const nlohmann::json& m) { return m.value("topic", "") == "/hand/joint_states"; },
        std::chrono::seconds(10));
    ASSERT_TRUE(message) << "joint state " << joint_states << " of " << kJointStates;
    const auto& msg = (*message)["msg"];
    EXPECT_FALSE(msg["name"].empty());
    EXPECT_EQ(msg["name"].size(), msg["position"].size());
    const int64_t stamp = (*message)["stamp_ns"];
    // The header is on the Unix epoch: the capture stamp plus one offset for the run.
    const int64_t epoch_ns = msg["header"]["stamp"]["sec"].get<int64_t>() * 1000000000 +
                             msg["header"]["stamp"]["nanosec"].get<int64_t>();
    if (joint_states == 0) offset_ns = epoch_ns - stamp;
    EXPECT_EQ(epoch_ns - stamp, offset_ns);
    const int64_t wall_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                std::chrono::system_clock::now().time_since_epoch())
                                .count();
    EXPECT_LT(std::llabs(wall_ns - epoch_ns), int64_t{60} * 1000000000) << epoch_ns;
    EXPECT_EQ(msg["header"]["frame_id"], "palm");  // bh4.urdf's root link
    EXPECT_EQ(msg["velocity"].size(), msg["name"].size());
    EXPECT_TRUE(msg["effort"].is_array());
    if (stamp <= last_stamp) stamps_increase = false;
    last_stamp = stamp;
  }
  // Dropping more than every other joint state would take over 2 x kJointStates frames.
  const int64_t frames = system_->frames() - frames_before;
  EXPECT_LE(frames, 2 * kJointStates)
      << "the observer got " << kJointStates << " joint states of " << frames << " frames";
  EXPECT_TRUE(stamps_increase);
}

TEST_F(SystemServe, RosTopicsTfAndCompressedImagesOnSubscription) {
  Launch("synthetic:pinch");
  WsClient observer(server_->port(), "/ws");
  ASSERT_TRUE(observer.ReadOp("hello"));
  ASSERT_TRUE(observer.Subscribe({"/tf", "/camera/left/image_raw/compressed"}));
  const auto tf =
      observer.ReadUntil([](const nlohmann::json& m) { return m.value("topic", "") == "/tf"; },
                         std::chrono::seconds(10));
  ASSERT_TRUE(tf);
  // bh4.urdf has 21 links: one transform from the root (palm) to each of the other 20.
  const auto& transforms = (*tf)["msg"]["transforms"];
  EXPECT_EQ(transforms.size(), 20u);
  for (const auto& one : transforms) {
    EXPECT_EQ(one["header"]["frame_id"], "palm");
    const auto& q = one["transform"]["rotation"];
    double norm = 0;
    for (const char* axis : {"x", "y", "z", "w"})
      norm += q[axis].get<double>() * q[axis].get<double>();
    EXPECT_NEAR(norm, 1.0, 1e-9);
  }
  const auto image = observer.ReadUntil(
      [](const nlohmann::json& m) {
        return m.value("topic", "") == "/camera/left/image_raw/compressed";
      },
      std::chrono::seconds(10));
  ASSERT_TRUE(image);
  EXPECT_EQ((*image)["msg"]["format"], "jpeg");
  // A JPEG starts with FF D8 FF: "/9j/" in base64.
  EXPECT_EQ((*image)["msg"]["data"].get<std::string>().substr(0, 4), "/9j/");
}

TEST_F(SystemServe, OperatorCommandsTakeEffectObserverCommandsAreRefused) {
  Launch("synthetic:pinch");
  WaitFrames(2);
  EXPECT_EQ(Api(Verb::post, "estop", "", false).status, 401);
  WaitFrames(2);
  EXPECT_EQ(Api(Verb::get, "state", "", false).Json()["status"]["estop"], false);
  ASSERT_EQ(Api(Verb::post, "estop").status, 200);
  WaitFrames(2);
  EXPECT_EQ(Api(Verb::get, "state", "", false).Json()["status"]["estop"], true);
  ASSERT_EQ(Api(Verb::post, "resume").status, 200);
  WaitFrames(2);
  EXPECT_EQ(Api(Verb::get, "state", "", false).Json()["status"]["estop"], false);
  ASSERT_EQ(Api(Verb::post, "clutch", R"({"engaged":true})").status, 200);
  WaitFrames(2);
  EXPECT_EQ(Api(Verb::get, "state", "", false).Json()["status"]["clutch"], true);
  EXPECT_EQ(Api(Verb::post, "clutch", R"({"engaged":1})").status, 400);

  const auto init = Api(Verb::post, "init");
  EXPECT_EQ(init.status, 200) << init.body;
  EXPECT_EQ(init.Json()["started"], true);

  WsClient operator_client(server_->port(), std::string("/ws?token=") + kToken);
  ASSERT_TRUE(operator_client.ReadOp("hello"));
  ASSERT_TRUE(operator_client.Subscribe({"/status"}));
  operator_client.SendJson({{"op", "call_service"}, {"service", "estop"}, {"id", 1}});
  const auto reply = operator_client.ReadOp("service_response", 1);
  ASSERT_TRUE(reply);
  EXPECT_EQ((*reply)["status"], 200);
  const auto status = operator_client.ReadUntil([](const nlohmann::json& m) {
    return m.value("topic", "") == "/status" && m["msg"].value("estop", false);
  });
  EXPECT_TRUE(status);
}

TEST_F(SystemServe, StatsCarryTheErrorAgainstTruthAndStatusTheTargets) {
  Launch("synthetic:idle");
  WsClient observer(server_->port(), "/ws");
  ASSERT_TRUE(observer.ReadOp("hello"));
  ASSERT_TRUE(observer.Subscribe({"/stats", "/status"}));
  const auto stats = observer.ReadUntil(
      [](const nlohmann::json& m) {
        return m.value("topic", "") == "/stats" && m["msg"].contains("truth_error_mm");
      },
      std::chrono::seconds(10));
  ASSERT_TRUE(stats);
  const auto& error = (*stats)["msg"]["truth_error_mm"];
  EXPECT_GT(error["samples"].get<int64_t>(), 0);
  EXPECT_LT(error["mean"].get<double>(), 1.0);
  EXPECT_LE(error["mean"].get<double>(), error["max"].get<double>());
  const auto status = observer.ReadUntil(
      [](const nlohmann::json& m) {
        return m.value("topic", "") == "/status" && m["msg"].value("initialized", false);
      },
      std::chrono::seconds(10));
  ASSERT_TRUE(status);
  for (const auto& finger : (*status)["msg"]["fingers"]) {
    ASSERT_TRUE(finger.contains("target_in_palm_m")) << finger.dump();
    EXPECT_EQ(finger["target_in_palm_m"].size(), 3u);
  }
}

TEST_F(SystemServe, ConfigMappingAndSourceEndpoints) {
  Launch("synthetic:pinch");
  const auto config = Api(Verb::get, "config", "", false);
  ASSERT_EQ(config.status, 200);
  EXPECT_TRUE(config.Json().contains("fingers"));
  EXPECT_EQ(Api(Verb::put, "config", R"({"nonsense":1})").status, 400);
  const auto mapping = Api(Verb::put, "mapping", R"({"fingers":{"index":{"k":1.5}}})");
  ASSERT_EQ(mapping.status, 200) << mapping.body;
  EXPECT_DOUBLE_EQ(
      Api(Verb::get, "mapping", "", false).Json()["fingers"]["index"]["k"].get<double>(), 1.5);
  EXPECT_EQ(Api(Verb::put, "mapping", R"({"fingers":{"index":{"k":"big"}}})").status, 400);
  EXPECT_EQ(Api(Verb::put, "source", R"({"source":"nonsense:x"})").status, 400);
  ASSERT_EQ(Api(Verb::put, "source", R"({"source":"synthetic:button-press"})").status, 200);
  EXPECT_EQ(Api(Verb::get, "source", "", false).Json()["source"], "synthetic:button-press");
  WaitFrames(1);
  EXPECT_EQ(Api(Verb::get, "state", "", false).Json()["source"], "synthetic:button-press");
}

TEST_F(SystemServe, CalibrationEndpoints) {
  Launch("synthetic:calibration");
  WaitFrames(1);
  const auto calibration = Api(Verb::get, "calibration", "", false).Json();
  ASSERT_EQ(calibration["calibrated"], true);
  EXPECT_EQ(calibration["origin"], "source");
  EXPECT_EQ(Api(Verb::put, "calibration", "%YAML:1.0\n---\nM1: 3\n").status, 400);
  const auto upload = Api(Verb::put, "calibration", calibration["yaml"].get<std::string>());
  ASSERT_EQ(upload.status, 200) << upload.body;
  EXPECT_EQ(upload.Json()["origin"], "uploaded");
  const auto early = Api(Verb::post, "calibration/solve");
  EXPECT_EQ(early.status, 409);
  EXPECT_EQ(early.Json()["error"]["code"], "too_few_pairs");
  int added = 0;
  for (int i = 0; i < 40 && added < 4; ++i) {
    const auto capture = Api(Verb::post, "calibration/capture");
    ASSERT_EQ(capture.status, 200) << capture.body;
    const auto body = capture.Json();
    EXPECT_TRUE(body.contains("coverage"));
    if (body["added"])
      ++added;
    else
      EXPECT_FALSE(body["reason"].get<std::string>().empty());
    EXPECT_EQ(body["pairs"].get<int>(), added);
    WaitFrames(3);
  }
  ASSERT_EQ(added, 4);
  const auto solved = Api(Verb::post, "calibration/solve");
  ASSERT_EQ(solved.status, 200) << solved.body;
  EXPECT_GT(solved.Json()["baseline_m"].get<double>(), 0.0);
  EXPECT_GE(solved.Json()["rms"].get<double>(), 0.0);
  EXPECT_TRUE(solved.Json().contains("epipolar_error"));
  const auto saved = Api(Verb::post, "calibration/save");
  ASSERT_EQ(saved.status, 200) << saved.body;
  const auto loaded = vision::LoadCalibration((tmp_ / "stereo.yml").string());
  EXPECT_NEAR(loaded.BaselineM(), solved.Json()["baseline_m"].get<double>(), 1e-9);
  const std::string other = (tmp_ / "other.yml").string();
  ASSERT_EQ(Api(Verb::post, "calibration/save", nlohmann::json{{"path", other}}.dump()).status,
            200);
  EXPECT_TRUE(fs::exists(other));
}

}  // namespace
}  // namespace teleop::server
