#include "server/app/recorder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "server/app/config.h"
#include "server/app/pipeline.h"
#include "server/app/teleop_system.h"
#include "server/net/hub.h"
#include "tests/support/recording_files.h"
#include "tests/support/wait.h"
#include "vision/stereo_calibration.h"

namespace teleop::server {
namespace {

using namespace app;  // NOLINT: the system tests drive the application behind the network
using namespace net;  // NOLINT

namespace fs = std::filesystem;
using testing::ReadLines;
using testing::TempDir;

/// How long a running system may take for the frames a test waits for: 12-24 frames are
/// under a second at the source rate, but not on a loaded machine under sanitizers.
constexpr std::chrono::seconds kFramesTimeout{20};

TEST(Recorder, WritesTheImagesFolderLayout) {
  const fs::path dir = TempDir("teleop_recorder_layout");
  Recorder recorder;
  recorder.Start(dir.string());
  vision::StereoFrame frame;
  frame.left = cv::Mat(48, 64, CV_8UC1, cv::Scalar(10));
  frame.right = cv::Mat(48, 64, CV_8UC1, cv::Scalar(200));
  for (int i = 0; i < 3; ++i) {
    frame.stamp_ns = 1000 + i;
    frame.left.at<uint8_t>(5, 5) = static_cast<uint8_t>(i);
    ASSERT_TRUE(recorder.Write(frame, {{"frame", 99}, {"stamp_ns", frame.stamp_ns}}));
  }
  recorder.Stop();
  EXPECT_FALSE(recorder.recording());
  const auto lines = ReadLines(dir / "frames.jsonl");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[2]["frame"], 2);
  EXPECT_EQ(lines[2]["stamp_ns"], 1002);
  const cv::Mat back = cv::imread((dir / "left/000002.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(cv::norm(back, frame.left, cv::NORM_INF), 0.0);  // lossless
  EXPECT_TRUE(fs::exists(dir / "right/000000.png"));
  EXPECT_THROW(recorder.Start(dir.string()), std::runtime_error);  // frames.jsonl exists
  EXPECT_THROW(recorder.Start(""), std::runtime_error);
  fs::remove_all(dir);
}

TEST(Recorder, KeepsTheCamerasBytesWhenBothHaveThemElsePng) {
  const fs::path dir = TempDir("teleop_recorder_bytes");
  Recorder recorder;
  recorder.Start(dir.string());
  vision::StereoFrame frame;
  frame.left = cv::Mat(48, 64, CV_8UC1, cv::Scalar(10));
  frame.right = cv::Mat(48, 64, CV_8UC1, cv::Scalar(200));
  // Bytes that are not what the pixels encode to: only a copy of them gives them back.
  const std::string bytes[2] = {"\xFF\xD8\xFF left bytes", "\xFF\xD8\xFF right bytes"};
  const cv::Mat left_bytes(1, static_cast<int>(bytes[0].size()), CV_8UC1,
                           const_cast<char*>(bytes[0].data()));
  const cv::Mat right_bytes(1, static_cast<int>(bytes[1].size()), CV_8UC1,
                            const_cast<char*>(bytes[1].data()));
  frame.left_encoded = {left_bytes, "jpg"};
  frame.right_encoded = {right_bytes, "jpg"};
  ASSERT_TRUE(recorder.Write(frame, {{"stamp_ns", 1}}));
  frame.right_encoded = {};  // one camera without its bytes: both as PNG (names must match)
  ASSERT_TRUE(recorder.Write(frame, {{"stamp_ns", 2}}));
  recorder.Stop();
  const auto read = [](const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  EXPECT_EQ(read(dir / "left/000000.jpg"), bytes[0]);
  EXPECT_EQ(read(dir / "right/000000.jpg"), bytes[1]);
  EXPECT_TRUE(fs::exists(dir / "left/000001.png"));
  EXPECT_TRUE(fs::exists(dir / "right/000001.png"));
  EXPECT_FALSE(fs::exists(dir / "left/000001.jpg"));
  const auto lines = ReadLines(dir / "frames.jsonl");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0]["left_image"], "left/000000.jpg");
  EXPECT_EQ(lines[0]["right_image"], "right/000000.jpg");
  EXPECT_EQ(lines[1]["right_image"], "right/000001.png");
  fs::remove_all(dir);
}

TEST(Recorder, ServeRecordingReplaysToTheSameTrack) {
  const fs::path dir = TempDir("teleop_recorder_replay");
  auto hub = std::make_shared<Hub>();
  SystemOptions options;
  options.source = "synthetic:pinch";
  options.record_dir = dir.string();
  options.stale_after =
      std::chrono::seconds(30);  // no Tick between frames: replay sees the same history
  {
    TeleopSystem system(options, *hub);
    system.Start();
    ASSERT_TRUE(testing::WaitFor([&] { return system.frames() >= 12; }, kFramesTimeout));
    system.Stop();
  }
  const auto recorded = ReadLines(dir / "frames.jsonl");
  ASSERT_GE(recorded.size(), 12u);

  auto source = vision::OpenSource("images:" + dir.string(), false);
  auto calibration = vision::OpenSource("synthetic:pinch", false)->known_calibration();
  ASSERT_TRUE(calibration);
  auto pipeline =
      Pipeline::Create(TELEOP_SOURCE_DIR "/urdf/bh4.urdf", calibration, DefaultConfig());
  vision::StereoFrame frame;
  size_t index = 0;
  int detected = 0;
  while (source->Next(frame) == vision::FrameStatus::kFrame && index < recorded.size()) {
    if (index == 0) pipeline->StartInitialization();
    const nlohmann::json replay = TrackLine(pipeline->Process(frame));
    const nlohmann::json& want = recorded[index];
    EXPECT_EQ(replay["stamp_ns"], want["stamp_ns"]) << index;
    ASSERT_EQ(replay["fingertips"].size(), want["fingertips"].size());
    for (size_t f = 0; f < want["fingertips"].size(); ++f) {
      const auto& a = replay["fingertips"][f];
      const auto& b = want["fingertips"][f];
      ASSERT_EQ(a["detected"], b["detected"]) << index << " " << f;
      if (!b["detected"].get<bool>()) continue;
      ++detected;
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(a["position_m"][k].get<double>(), b["position_m"][k].get<double>(), 1e-9);
      }
    }
    EXPECT_EQ(replay["joint_state"]["name"], want["joint_state"]["name"]);
    for (size_t j = 0; j < want["joint_state"]["position"].size(); ++j) {
      EXPECT_NEAR(replay["joint_state"]["position"][j].get<double>(),
                  want["joint_state"]["position"][j].get<double>(), 1e-9);
    }
    ++index;
  }
  EXPECT_EQ(index, recorded.size());
  EXPECT_GT(detected, 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace teleop::server

namespace teleop::server {
namespace {

/// Runs the real `bh4-teleop track` on a recording (with `calibration`, if not empty);
/// returns its lines (empty on failure).
std::vector<nlohmann::json> TrackReplay(const fs::path& dir, const fs::path& calibration,
                                        const std::string& name) {
  const fs::path out =
      fs::temp_directory_path() / ("teleop_replay_" + name + "_" + std::to_string(::getpid()));
  const std::string with =
      calibration.empty() ? std::string() : " --calibration " + calibration.string();
  const std::string cmd = std::string(TELEOP_BINARY) + " track --source images:" + dir.string() +
                          with + " --output " + out.string() + " 2>/dev/null";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  auto lines = ReadLines(out);
  fs::remove(out);
  return lines;
}

/// Largest difference between two track outputs' joint positions; checks fingertips to 1e-9 m.
double CompareTracks(const std::vector<nlohmann::json>& replay,
                     const std::vector<nlohmann::json>& recorded) {
  double worst = 0.0;
  EXPECT_EQ(replay.size(), recorded.size());
  for (size_t i = 0; i < std::min(replay.size(), recorded.size()); ++i) {
    const auto& a = replay[i];
    const auto& b = recorded[i];
    EXPECT_EQ(a["stamp_ns"], b["stamp_ns"]) << i;
    for (size_t f = 0; f < b["fingertips"].size(); ++f) {
      EXPECT_EQ(a["fingertips"][f]["detected"], b["fingertips"][f]["detected"]) << i;
      if (!b["fingertips"][f]["detected"].get<bool>()) continue;
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(a["fingertips"][f]["position_m"][k].get<double>(),
                    b["fingertips"][f]["position_m"][k].get<double>(), 1e-9);
    }
    EXPECT_EQ(a["joint_state"]["name"], b["joint_state"]["name"]);
    for (size_t j = 0; j < b["joint_state"]["position"].size(); ++j) {
      worst = std::max(worst, std::abs(a["joint_state"]["position"][j].get<double>() -
                                       b["joint_state"]["position"][j].get<double>()));
    }
  }
  return worst;
}

/// Waits until `system` has processed `count` more frames.
void WaitFrames(const TeleopSystem& system, int64_t count) {
  const int64_t target = system.frames() + count;
  ASSERT_TRUE(testing::WaitFor([&] { return system.frames() >= target; }, kFramesTimeout))
      << system.frames() << " of " << target << " frames";
}

TEST(Recorder, RecordingStartedMidRunReplaysToTheSameJointStates) {
  // The TSan build does not build the executable (TELEOP_TESTS_BUILD_BINARY=OFF).
  if (!fs::exists(TELEOP_BINARY)) GTEST_SKIP() << TELEOP_BINARY << " is not built";
  const fs::path dir = TempDir("teleop_recorder_midrun");
  const fs::path calibration = TempDir("teleop_recorder_midrun_calib").string() + ".yml";
  auto hub = std::make_shared<Hub>();
  SystemOptions options;
  options.source = "synthetic:pinch@640x480";
  {
    TeleopSystem system(options, *hub);
    system.Start();
    ASSERT_TRUE(testing::WaitFor(
        [&] { return system.Call("state.get", {}).body["status"].value("initialized", false); }));
    WaitFrames(system, 20);  // well into the session: anchored, filtered, moving
    ASSERT_EQ(system.Call("record.start", {{"dir", dir.string()}}).status, 200);
    WaitFrames(system, 10);
    ASSERT_EQ(system.Call("mapping.put", {{"fingers", {{"index", {{"k", 1.3}}}}}}).status,
              200);  // live edit
    WaitFrames(system, 8);
    ASSERT_EQ(system.Call("clutch", {{"engaged", true}}).status, 200);
    WaitFrames(system, 5);
    ASSERT_EQ(system.Call("clutch", {{"engaged", false}}).status, 200);
    WaitFrames(system, 10);
    ASSERT_EQ(system.Call("record.stop", {}).status, 200);
    system.Stop();
  }
  vision::SaveCalibration(*vision::OpenSource(options.source, false)->known_calibration(),
                          calibration.string());
  const auto recorded = ReadLines(dir / "frames.jsonl");
  ASSERT_GE(recorded.size(), 30u);
  ASSERT_TRUE(recorded[0]["status"]["initialized"].get<bool>());  // started mid-run, not at frame 0
  ASSERT_GT(ReadLines(dir / "replay.jsonl").size(), 20u);         // header + the session before it

  const double worst = CompareTracks(TrackReplay(dir, calibration, "midrun"), recorded);
  EXPECT_LT(worst, 1e-9) << "joint states differ by up to " << worst << " rad";
  // The recording keeps its calibration: it replays the same without --calibration.
  ASSERT_TRUE(fs::exists(dir / "stereo.yml"));
  const double alone = CompareTracks(TrackReplay(dir, "", "midrun_alone"), recorded);
  EXPECT_LT(alone, 1e-9) << "joint states differ by up to " << alone << " rad";

  // Without the replay log the replay initializes at frame 0 and the joint states differ:
  // the log is what makes the replay identical.
  fs::rename(dir / "replay.jsonl", dir / "replay.off");
  const auto plain = TrackReplay(dir, calibration, "midrun_plain");
  double plain_worst = 0.0;
  for (size_t i = 0; i < std::min(plain.size(), recorded.size()); ++i)
    for (size_t j = 0; j < recorded[i]["joint_state"]["position"].size(); ++j)
      plain_worst =
          std::max(plain_worst, std::abs(plain[i]["joint_state"]["position"][j].get<double>() -
                                         recorded[i]["joint_state"]["position"][j].get<double>()));
  EXPECT_GT(plain_worst, 1e-6);
  fs::remove_all(dir);
  fs::remove(calibration);
}

TEST(Recorder, RecordingCutOffMidFrameReplaysUpToItsLastCompleteFrame) {
  // The TSan build does not build the executable (TELEOP_TESTS_BUILD_BINARY=OFF).
  if (!fs::exists(TELEOP_BINARY)) GTEST_SKIP() << TELEOP_BINARY << " is not built";
  const fs::path dir = TempDir("teleop_recorder_cutoff");
  const fs::path calibration = TempDir("teleop_recorder_cutoff_calib").string() + ".yml";
  auto hub = std::make_shared<Hub>();
  SystemOptions options;
  options.source = "synthetic:pinch@640x480";
  options.record_dir = dir.string();
  {
    TeleopSystem system(options, *hub);
    system.Start();
    WaitFrames(system, 24);
    system.Stop();
  }
  vision::SaveCalibration(*vision::OpenSource(options.source, false)->known_calibration(),
                          calibration.string());
  auto recorded = ReadLines(dir / "frames.jsonl");
  ASSERT_GE(recorded.size(), 24u);
  // Cut it off as a crash would: the last line torn mid-way, the last right image missing.
  const std::string text = [&] {
    std::ifstream in(dir / "frames.jsonl", std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }();
  const size_t last_start = text.rfind('\n', text.size() - 2) + 1;
  fs::resize_file(dir / "frames.jsonl", last_start + (text.size() - last_start) / 2);
  char name[32];
  std::snprintf(name, sizeof name, "%06zu.png", recorded.size() - 1);
  ASSERT_TRUE(fs::remove(dir / "right" / name));
  recorded.pop_back();

  const auto replay = TrackReplay(dir, calibration, "cutoff");
  ASSERT_EQ(replay.size(), recorded.size());  // every complete frame, nothing of the torn one
  EXPECT_LT(CompareTracks(replay, recorded), 1e-9);
  fs::remove_all(dir);
  fs::remove(calibration);
}

}  // namespace
}  // namespace teleop::server
