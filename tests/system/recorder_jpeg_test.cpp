#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "server/app/config.h"
#include "server/app/pipeline.h"
#include "server/app/recorder.h"
#include "server/app/teleop_system.h"
#include "server/net/hub.h"
#include "tests/support/recording_files.h"
#include "tests/support/wait.h"
#include "vision/stereo_calibration.h"
#include "vision/synthetic_source.h"

namespace teleop::server {
namespace {

using namespace app;  // NOLINT: the system tests drive the application behind the network

namespace fs = std::filesystem;
using testing::ReadLines;
using testing::TempDir;

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

uintmax_t FolderBytes(const fs::path& dir) {
  uintmax_t total = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.is_regular_file()) total += entry.file_size();
  return total;
}

/// A camera that delivers JPEG frames, as an MJPEG webcam does: the video: source reads an
/// MJPEG .avi raw, so each frame comes with the JPEG bytes the file holds. Recording it keeps
/// those bytes, and the images: replay decodes them to the same pixels: the same markers.
TEST(RecorderJpeg, KeepsTheDeliveredJpegBytesAndReplaysToTheSameMarkers) {
  const fs::path work = TempDir("teleop_recorder_jpeg");
  const fs::path dir = work / "recording", png_dir = work / "as_png";
  fs::create_directories(work);
  const cv::Size size(640, 480);
  const vision::SyntheticSource synthetic("pinch", false, size);
  const std::string left_avi = (work / "left.avi").string(),
                    right_avi = (work / "right.avi").string();
  {
    vision::StereoFrame frame;
    synthetic.Render(0, frame);
    const bool colour = frame.left.channels() == 3;
    const int mjpg = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
    cv::VideoWriter left(left_avi, cv::CAP_FFMPEG, mjpg, 30, size, colour);
    cv::VideoWriter right(right_avi, cv::CAP_FFMPEG, mjpg, 30, size, colour);
    ASSERT_TRUE(left.isOpened() && right.isOpened());
    for (int i = 0; i < 12; ++i) {
      synthetic.Render(i, frame);
      left.write(frame.left);
      right.write(frame.right);
    }
  }
  const fs::path calibration = work / "stereo.yml";
  vision::SaveCalibration(*synthetic.known_calibration(), calibration.string());

  auto hub = std::make_shared<net::Hub>();
  SystemOptions options;
  options.source = "video:" + left_avi + "," + right_avi;
  options.calibration_path = calibration.string();
  options.record_dir = dir.string();
  options.stale_after = std::chrono::seconds(30);  // no Tick between frames, as in the replay
  {
    TeleopSystem system(options, *hub);
    system.Start();
    ASSERT_TRUE(testing::WaitFor([&] { return system.frames() >= 12; }, std::chrono::seconds(20)));
    system.Stop();
  }
  const auto recorded = ReadLines(dir / "frames.jsonl");
  ASSERT_GE(recorded.size(), 12u);

  // Every recorded image is a JPEG the camera (the .avi) delivered, byte for byte.
  const std::string avi[2] = {ReadBytes(left_avi), ReadBytes(right_avi)};
  for (const nlohmann::json& line : recorded) {
    const std::string names[2] = {line["left_image"], line["right_image"]};
    for (int side = 0; side < 2; ++side) {
      ASSERT_EQ(fs::path(names[side]).extension(), ".jpg") << names[side];
      const std::string jpeg = ReadBytes(dir / names[side]);
      ASSERT_GT(jpeg.size(), 1000u) << names[side];
      EXPECT_EQ(jpeg.substr(0, 2), "\xFF\xD8") << names[side];
      EXPECT_NE(avi[side].find(jpeg), std::string::npos) << names[side] << " is not in the .avi";
    }
  }

  // The replay of the recording gives the live run's markers, fingertips and joint states.
  auto source = vision::OpenSource("images:" + dir.string(), false);
  auto pipeline = Pipeline::Create(TELEOP_SOURCE_DIR "/urdf/bh4.urdf",
                                   synthetic.known_calibration(), DefaultConfig());
  Recorder as_png;  // the same frames as today's PNG recording, to compare the sizes
  as_png.Start(png_dir.string());
  vision::StereoFrame frame;
  size_t index = 0;
  int detected = 0;
  while (index < recorded.size() && source->Next(frame) == vision::FrameStatus::kFrame) {
    if (index == 0) pipeline->StartInitialization();
    const nlohmann::json replay = TrackLine(pipeline->Process(frame));
    const nlohmann::json& want = recorded[index];
    EXPECT_EQ(replay["stamp_ns"], want["stamp_ns"]) << index;
    EXPECT_EQ(replay["fingertips"], want["fingertips"]) << index;  // px, positions: exact
    EXPECT_EQ(replay["joint_state"], want["joint_state"]) << index;
    for (const auto& tip : want["fingertips"]) detected += tip["detected"].get<bool>() ? 1 : 0;
    frame.left_encoded = frame.right_encoded = {};
    ASSERT_TRUE(as_png.Write(frame, replay));
    ++index;
  }
  as_png.Stop();
  EXPECT_EQ(index, recorded.size());
  EXPECT_GT(detected, static_cast<int>(3 * recorded.size()));

  const uintmax_t jpeg_bytes = FolderBytes(dir / "left") + FolderBytes(dir / "right");
  const uintmax_t png_bytes = FolderBytes(png_dir / "left") + FolderBytes(png_dir / "right");
  const double ratio = static_cast<double>(jpeg_bytes) / static_cast<double>(png_bytes);
  std::cout << "recording of " << recorded.size() << " 640x480 pairs: JPEG as delivered "
            << jpeg_bytes / 1024 << " KiB, as PNG " << png_bytes / 1024 << " KiB, ratio " << ratio
            << "\n";
  RecordProperty("jpeg_to_png_ratio", std::to_string(ratio));
  EXPECT_LT(ratio, 1.0);
  fs::remove_all(work);
}

}  // namespace
}  // namespace teleop::server
