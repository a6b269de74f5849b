// Faults (issue 7): a source that disappears and returns, an exception inside one
// frame, saves interrupted at any point, a recording cut off mid-frame. Real parts: the
// real TeleopSystem and HTTP server, real image folders, the real bh4-teleop binary.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>

#include "common/atomic_file.h"
#include "server/app/config.h"
#include "server/net/http_server.h"
#include "server/app/teleop_system.h"
#include "tests/support/http_client_test.h"
#include "tests/support/served_system_test.h"
#include "tests/support/wait.h"
#include "vision/stereo_calibration.h"
#include "vision/synthetic_source.h"

namespace teleop::server {
namespace {

using namespace app;  // NOLINT: the system tests drive the application behind the network
using namespace net;  // NOLINT

namespace fs = std::filesystem;
using nlohmann::json;
using testing::WaitFor;
using Verb = testing::http::verb;

constexpr const char* kToken = "0123456789abcdef0123456789abcdef";

fs::path FreshDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("teleop_fault_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// Renders `count` frames of a synthetic scenario (640x480) into DIR/left, DIR/right and
/// saves the rig's exact calibration as `calibration`.
void RenderFolder(const fs::path& dir, const std::string& scenario, int count,
                  const fs::path& calibration) {
  vision::SyntheticSource source(scenario, false, {640, 480});
  fs::create_directories(dir / "left");
  fs::create_directories(dir / "right");
  vision::StereoFrame frame;
  for (int i = 0; i < count && source.Next(frame) == vision::FrameStatus::kFrame; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", i);
    ASSERT_TRUE(cv::imwrite((dir / "left" / name).string(), frame.left));
    ASSERT_TRUE(cv::imwrite((dir / "right" / name).string(), frame.right));
  }
  vision::SaveCalibration(*source.known_calibration(), calibration.string());
}

std::string FileText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// The real TeleopSystem behind the real HTTP server.
class Faults : public ::testing::Test {
 protected:
  void Launch(SystemOptions options) {
    served_ = std::make_unique<testing::ServedSystem>(std::move(options), kToken);
    system_ = &served_->system();
    server_ = &served_->server();
  }
  void TearDown() override {
    served_.reset();
    common::SetAtomicWriteFaultForTesting(-1, false);
    for (const auto& dir : dirs_) fs::remove_all(dir);
  }
  fs::path Dir(const std::string& name) { return dirs_.emplace_back(FreshDir(name)); }
  testing::Reply Get(const std::string& path) {
    return testing::Request(server_->port(), Verb::get, path);
  }
  json State() { return system_->Call("state.get", json::object()).body; }
  json Stats() { return system_->Call("stats.get", json::object()).body; }

  std::vector<fs::path> dirs_;
  std::unique_ptr<testing::ServedSystem> served_;
  TeleopSystem* system_ = nullptr;  // of served_
  HttpServer* server_ = nullptr;
};

TEST_F(Faults, SourceThatDisappearsHoldsTheHandReportsWhyAndIsPickedUpAgain) {
  const fs::path root = Dir("source");
  RenderFolder(root / "images", "pinch", 40, root / "stereo.yml");
  SystemOptions options;
  options.source = "images:" + (root / "images").string();
  options.calibration_path = (root / "stereo.yml").string();
  options.reopen_backoff = std::chrono::milliseconds(100);
  options.max_reopen_backoff = std::chrono::milliseconds(400);
  Launch(options);
  ASSERT_TRUE(WaitFor([&] { return State()["status"].value("initialized", false); }))
      << State().dump();
  ASSERT_TRUE(WaitFor([&] { return State()["status"]["source"]["state"] == "ok"; }));

  // The "camera" disappears mid-run: its folder is gone.
  fs::rename(root / "images", root / "gone");
  ASSERT_TRUE(WaitFor([&] { return State()["status"]["source"]["state"] == "failed"; }))
      << State().dump();
  ASSERT_TRUE(WaitFor([&] { return State()["status"].value("stale", false); })) << State().dump();
  const json held = State();
  const auto& source = held["status"]["source"];
  ASSERT_TRUE(source["error"].is_string()) << held.dump();
  EXPECT_NE(source["error"].get<std::string>().find((root / "images").string()), std::string::npos)
      << held.dump();
  EXPECT_FALSE(held["status"]["hold_reason"].is_null()) << held.dump();
  // The hand holds through failed reopens: wait for at least one more attempt (and two in all).
  const int64_t reopens =
      std::max<int64_t>(2, held["status"]["source"]["reopens"].get<int64_t>() + 1);
  ASSERT_TRUE(WaitFor([&] { return Stats().value("source_reopens", 0) >= reopens; }))
      << Stats().dump();
  const json later = State();
  EXPECT_EQ(later["joint_state"]["position"],
            held["joint_state"]["position"]);  // the hand holds, exactly
  EXPECT_EQ(later["frames"], held["frames"]);
  EXPECT_EQ(Get("/healthz").status, 200);  // the server stays up
  EXPECT_NE(State()["status"]["source"]["error"].get<std::string>().find("reopen failed"),
            std::string::npos);
  EXPECT_NE(Get("/metrics").body.find("teleop_source_reopens_total "), std::string::npos);

  // It comes back: reopened (with backoff), frames flow again, no jump.
  fs::rename(root / "gone", root / "images");
  const int64_t frames_before = system_->frames();
  ASSERT_TRUE(WaitFor([&] { return system_->frames() > frames_before; })) << State().dump();
  const json back = State();
  double jump = 0.0;
  for (size_t j = 0; j < held["joint_state"]["position"].size(); ++j) {
    jump = std::max(jump, std::abs(back["joint_state"]["position"][j].get<double>() -
                                   held["joint_state"]["position"][j].get<double>()));
  }
  // Polling can land a few frames after the return: bound the step per elapsed frame. Without
  // re-anchoring, the hand would head for the new pose at up to the velocity limit (0.17
  // rad/frame); the pinch moves it ~0.01 rad/frame (measured).
  const int64_t elapsed = std::max<int64_t>(1, back["frames"].get<int64_t>() - frames_before);
  EXPECT_LT(jump / static_cast<double>(elapsed), 0.05)
      << "joint state after the source returned moved by " << jump << " rad in " << elapsed
      << " frames";
  ASSERT_TRUE(WaitFor([&] { return State()["status"]["source"]["state"] == "ok"; }));
  EXPECT_TRUE(State()["status"]["source"]["error"].is_null());
  EXPECT_GT(State()["stamp_ns"].get<int64_t>(),
            held["stamp_ns"].get<int64_t>());  // stamps keep increasing
}

// ws_message_fuzz: each source.put of a folder whose two stamps are 1e15 ns apart moved
// the stamps on by one "frame period" of 1e15 ns, until they overflowed int64 (UBSan).
// A reopened source now continues at most 1 s after the last stamp.
TEST_F(Faults, AReopenedSourceOfSparseStampsContinuesAtMostOneSecondLater) {
  const fs::path dir = Dir("sparse");
  for (const char* side : {"left", "right"}) {
    fs::create_directories(dir / side);
    for (const char* name : {"000000.png", "000001.png"})
      ASSERT_TRUE(cv::imwrite((dir / side / name).string(), cv::Mat(120, 160, CV_8UC1, 200)));
  }
  std::ofstream(dir / "frames.jsonl") << "{\"frame\":0,\"stamp_ns\":0}\n"
                                      << "{\"frame\":1,\"stamp_ns\":1000000000000000}\n";
  std::mutex mutex;
  std::vector<int64_t> stamps;
  SystemOptions options;
  options.source = "images:" + dir.string();
  options.auto_init = false;
  options.frame_hook = [&](const vision::StereoFrame& frame) {
    std::lock_guard lock(mutex);
    stamps.push_back(frame.stamp_ns);
  };
  Launch(options);
  const auto count = [&] {
    std::lock_guard lock(mutex);
    return stamps.size();
  };
  ASSERT_TRUE(WaitFor([&] { return count() == 1; }));  // frame 1 is due 1e6 s later
  for (size_t put = 1; put <= 3; ++put) {
    ASSERT_EQ(system_->Call("source.put", {{"source", "images:" + dir.string()}}).status, 200);
    ASSERT_TRUE(WaitFor([&] { return count() == put + 1; }));
  }
  std::lock_guard lock(mutex);
  for (size_t i = 1; i < stamps.size(); ++i) {
    EXPECT_GT(stamps[i], stamps[i - 1]);
    EXPECT_LE(stamps[i] - stamps[i - 1], 1'000'000'000) << "reopen " << i;
  }
}

TEST_F(Faults, ExceptionInOneFrameIsLoggedCountedAndTheNextFrameGoesOn) {
  SystemOptions options;
  options.source = "synthetic:pinch";
  options.frame_hook = [](const vision::StereoFrame& frame) {
    if (frame.index % 4 == 1)
      throw std::runtime_error("injected fault in frame " + std::to_string(frame.index));
  };
  Launch(options);
  ASSERT_TRUE(WaitFor([&] { return system_->frames() >= 24; }));
  const json stats = Stats();
  EXPECT_GE(stats["frame_errors"].get<int64_t>(), 5) << stats.dump();
  EXPECT_LE(stats["frame_errors"].get<int64_t>(), (system_->frames() + 3) / 4) << stats.dump();
  EXPECT_NE(stats["last_frame_error"].get<std::string>().find("injected fault in frame"),
            std::string::npos);
  // The frames after an error were processed and published: the pipeline goes on.
  const int64_t frames = system_->frames();
  ASSERT_TRUE(WaitFor([&] { return system_->frames() >= frames + 8; }));
  EXPECT_EQ(State()["status"]["source"]["state"], "ok");
  const testing::Reply metrics = Get("/metrics");
  EXPECT_EQ(metrics.status, 200);
  EXPECT_NE(metrics.body.find("teleop_frame_errors_total "), std::string::npos) << metrics.body;
  const json rest = Get("/api/v1/stats").Json();
  EXPECT_GE(rest.value("frame_errors", 0), 5) << rest.dump();
  EXPECT_EQ(Get("/healthz").status, 200);
}

TEST_F(Faults, ConfigSaveInterruptedAtAnyPointKeepsThePreviousFile) {
  const fs::path dir = Dir("config");
  const std::string path = (dir / "config.json").string();
  std::ofstream(path) << R"({"filter":{"beta":10}})";
  SystemOptions options;
  options.source = "synthetic:pinch";
  options.config_path = path;
  Launch(options);
  ASSERT_EQ(system_->Call("config.put", {{"filter", {{"beta", 33.0}}}}).status, 200);
  const std::string before = FileText(path);
  const size_t size = system_->Call("config.get", json::object()).body.dump(2).size();
  for (const long long cut :
       {0LL, 1LL, 100LL, static_cast<long long>(size / 2), static_cast<long long>(size)}) {
    common::SetAtomicWriteFaultForTesting(cut);
    const ServiceResult result = system_->Call("config.save", json::object());
    EXPECT_EQ(result.status, 500) << cut << " " << result.body.dump();
    EXPECT_EQ(FileText(path), before) << "cut after " << cut << " bytes";
    EXPECT_DOUBLE_EQ(LoadConfigFile(path).filter.beta, 10.0);
  }
  common::SetAtomicWriteFaultForTesting(-1, true);
  EXPECT_EQ(system_->Call("config.save", json::object()).status, 500);
  EXPECT_EQ(FileText(path), before);
  common::SetAtomicWriteFaultForTesting(-1, false);
  size_t entries = 0;
  for (const auto& entry : fs::directory_iterator(dir))
    entries += entry.path().filename() != "config.json";
  EXPECT_EQ(entries, 0u);  // no temp file left
  const ServiceResult saved = system_->Call("config.save", json::object());
  ASSERT_EQ(saved.status, 200) << saved.body.dump();
  EXPECT_DOUBLE_EQ(LoadConfigFile(path).filter.beta, 33.0);  // and it round-trips through --config
  EXPECT_EQ(system_->Call("config.save", {{"path", (dir / "no/such/dir.json").string()}}).status,
            500);
  // An operator's path must name a .json file; nothing is written otherwise.
  for (const char* name : {".bashrc", "authorized_keys", "config.json.bak", "config"}) {
    const ServiceResult refused = system_->Call("config.save", {{"path", (dir / name).string()}});
    EXPECT_EQ(refused.status, 400) << name;
    EXPECT_EQ(refused.body["error"]["code"], "bad_path") << name;
    EXPECT_FALSE(fs::exists(dir / name)) << name;
  }
}

}  // namespace
}  // namespace teleop::server
