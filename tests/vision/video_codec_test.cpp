#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <opencv2/imgcodecs.hpp>

#include "vision/stereo_frame.h"
#include "vision/stereo_matcher.h"
#include "vision/synthetic_source.h"

namespace teleop::vision {
namespace {

namespace fs = std::filesystem;

using Truth = std::map<std::string, std::array<double, 3>>;

/// Detection, identity and 3D error of a run against the renderer's truth.
struct Score {
  int truths = 0, detected = 0, identity_errors = 0;
  double sum_mm = 0.0, max_mm = 0.0;
  double rate() const { return truths > 0 ? static_cast<double>(detected) / truths : 0.0; }
  double mean_mm() const { return detected > 0 ? sum_mm / detected : 0.0; }
};

double DistanceM(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

/// Tracks every frame of `source` under `calibration`; frame i is scored against truth[i]. A
/// detection is of the wrong finger if it is nearer another finger's truth than its own.
Score Track(FrameSource& source, const StereoCalibration& calibration,
            const std::vector<Truth>& truth) {
  StereoTracker tracker(calibration);
  const std::map<std::string, int> edges = {{"thumb", 3}, {"index", 4}, {"middle", 5}, {"ring", 6}};
  Score score;
  StereoFrame frame;
  size_t i = 0;
  for (; source.Next(frame) == FrameStatus::kFrame; ++i) {
    if (i >= truth.size()) break;
    for (const FingertipObservation& tip : tracker.Process(frame).fingertips) {
      ++score.truths;
      if (!tip.detected) continue;
      ++score.detected;
      const double own_m = DistanceM(tip.position_m, truth[i].at(tip.finger));
      score.sum_mm += own_m * 1e3;
      score.max_mm = std::max(score.max_mm, own_m * 1e3);
      bool wrong = tip.edges != edges.at(tip.finger);
      for (const auto& [other, xyz] : truth[i])
        wrong = wrong || (other != tip.finger && DistanceM(tip.position_m, xyz) < own_m);
      if (wrong) ++score.identity_errors;
    }
  }
  EXPECT_EQ(i, truth.size()) << source.Describe() << " gave fewer frames than were rendered";
  return score;
}

/// The `video:` source on H.264 and Motion JPEG files that ffmpeg made from rendered frames
/// (20 pinch frames, 640x480) tracks within 1.5x of the same frames as PNG: detection, identity,
/// mean and max error against the renderer's truth.
TEST(VideoCodecs, H264AndMjpegTrackWithinOneAndAHalfTimesOfPng) {
  ASSERT_EQ(std::system("ffmpeg -hide_banner -loglevel error -version >/dev/null 2>&1"), 0)
      << "ffmpeg is not installed (scripts/setup installs it)";
  const fs::path dir =
      fs::temp_directory_path() / ("teleop_video_codecs_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "left");
  fs::create_directories(dir / "right");
  const cv::Size size(640, 480);
  const SyntheticSource synthetic("pinch", false, size);
  constexpr int kFrames = 20;
  std::vector<Truth> truth;
  StereoFrame frame;
  for (int i = 0; i < kFrames; ++i) {
    // Spread over the play, so the fingers move between frames as in a real clip.
    synthetic.Render(i * synthetic.frames() / kFrames, frame);
    truth.push_back(*frame.truth);
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", i);
    const std::vector<int> fast = {cv::IMWRITE_PNG_COMPRESSION, 1};  // lossless all the same
    ASSERT_TRUE(cv::imwrite((dir / "left" / name).string(), frame.left, fast));
    ASSERT_TRUE(cv::imwrite((dir / "right" / name).string(), frame.right, fast));
  }
  // H.264 at x264's "visually lossless" crf 18, tuned to keep fine detail (-tune grain; with
  // x264's defaults, crf 23, the mean error is 3.3x PNG's, see README); MJPEG at -q:v 3.
  const std::map<std::string, std::string> codecs = {
      {"h264.mp4", "-c:v libx264 -preset veryfast -crf 18 -tune grain -pix_fmt yuv420p"},
      {"mjpeg.avi", "-c:v mjpeg -q:v 3 -pix_fmt yuvj420p"}};
  // One ffmpeg for the four files: its start-up, not the encoding, is most of its time.
  std::string cmd = "ffmpeg -hide_banner -loglevel error -y";
  for (const char* side : {"left", "right"})
    cmd += " -framerate 30 -i " + (dir / side / "%06d.png").string();
  for (const auto& [file, args] : codecs) {
    for (const std::string side : {"left", "right"}) {
      cmd += " -map " + std::string(side == "left" ? "0" : "1") + " " + args + " " +
             (dir / (side + "_" + file)).string();
    }
  }
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

  const StereoCalibration calibration = *synthetic.known_calibration();
  const Score png = Track(*OpenSource("images:" + dir.string(), false), calibration, truth);
  ASSERT_GT(png.detected, 3 * kFrames);
  EXPECT_EQ(png.identity_errors, 0);
  for (const auto& [file, args] : codecs) {
    const std::string spec =
        "video:" + (dir / ("left_" + file)).string() + "," + (dir / ("right_" + file)).string();
    const Score video = Track(*OpenSource(spec, false), calibration, truth);
    std::printf(
        "%-9s %6.1f KiB a camera: detected %d/%d, identity errors %d, mean %.4f mm, max "
        "%.4f mm (PNG: %d/%d, %.4f mm, %.4f mm)\n",
        file.c_str(), fs::file_size(dir / ("left_" + file)) / 1024.0, video.detected, video.truths,
        video.identity_errors, video.mean_mm(), video.max_mm, png.detected, png.truths,
        png.mean_mm(), png.max_mm);
    EXPECT_EQ(video.identity_errors, 0) << file;
    EXPECT_GE(video.rate(), png.rate() / 1.5) << file;
    EXPECT_LE(video.truths - video.detected, 1.5 * (png.truths - png.detected) + 1) << file;
    EXPECT_LE(video.mean_mm(), 1.5 * png.mean_mm()) << file;
    EXPECT_LE(video.max_mm, 1.5 * png.max_mm) << file;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace teleop::vision
