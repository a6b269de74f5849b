#include "server/recorder.h"

#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "server/config.h"
#include "server/pipeline.h"
#include "server/teleop_system.h"

namespace teleop::server {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

std::vector<nlohmann::json> ReadLines(const fs::path& path) {
  std::vector<nlohmann::json> lines;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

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

TEST(Recorder, ServeRecordingReplaysToTheSameTrack) {
  const fs::path dir = TempDir("teleop_recorder_replay");
  auto hub = std::make_shared<Hub>();
  SystemOptions options;
  options.source = "synthetic:pinch";
  options.record_dir = dir.string();
  options.stale_after = std::chrono::seconds(30);  // no Tick between frames: replay sees the same history
  {
    TeleopSystem system(options, *hub);
    system.Start();
    for (int i = 0; i < 3000 && system.frames() < 12; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    system.Stop();
  }
  const auto recorded = ReadLines(dir / "frames.jsonl");
  ASSERT_GE(recorded.size(), 12u);

  auto source = vision::OpenSource("images:" + dir.string(), false);
  auto calibration = vision::OpenSource("synthetic:pinch", false)->known_calibration();
  ASSERT_TRUE(calibration);
  auto pipeline = Pipeline::Create(TELEOP_DEFAULT_URDF, calibration, DefaultConfig());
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
      EXPECT_NEAR(replay["joint_state"]["position"][j].get<double>(), want["joint_state"]["position"][j].get<double>(),
                  1e-9);
    }
    ++index;
  }
  EXPECT_EQ(index, recorded.size());
  EXPECT_GT(detected, 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace teleop::server
