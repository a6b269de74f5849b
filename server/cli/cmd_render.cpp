#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "common/progress.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "vision/stereo_calibration.h"
#include "vision/synthetic_rig.h"
#include "vision/synthetic_source.h"
#include "vision/synthetic_world.h"

namespace teleop::server::cli {

namespace {

namespace fs = std::filesystem;
namespace tv = teleop::vision;

constexpr int kBoardPairs = 20;

std::string FrameName(int64_t index) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06lld.png", static_cast<long long>(index));
  return name;
}

/// Creates `dir`, refusing one that already holds files (never mixes two renders).
void MakeEmptyDir(const fs::path& dir) {
  if (fs::exists(dir) && !fs::is_directory(dir))
    throw std::runtime_error(dir.string() + " exists and is not a folder");
  if (fs::is_directory(dir) && !fs::is_empty(dir)) {
    throw std::runtime_error("output folder " + dir.string() +
                             " is not empty; choose a new or empty --output");
  }
  fs::create_directories(dir);
}

void WritePng(const fs::path& path, const cv::Mat& image) {
  if (!cv::imwrite(path.string(), image, {cv::IMWRITE_PNG_COMPRESSION, 1})) {
    throw std::runtime_error("cannot write " + path.string());
  }
}

}  // namespace

int RunRender(const std::vector<std::string>& words) {
  const Args args(words, {"scenario", "frames", "size", "output", "skew-ms", "exposure-ms"});
  const std::string scenario = args.Require("scenario");
  const fs::path out = args.Require("output");
  tv::CheckSyntheticScenario(scenario);
  const cv::Size size = tv::ParseImageSize(args.Get("size", "1280x720"));
  tv::SyntheticTiming timing;
  timing.skew_s = 1e-3 * args.GetDouble("skew-ms", 0.0);
  if (args.Has("exposure-ms")) {
    timing.exposure_s = 1e-3 * args.GetDouble("exposure-ms", 0.0);
    if (timing.exposure_s < 0) throw std::invalid_argument("--exposure-ms must be at least 0");
  }
  // Looping only matters when --frames exceeds one play of the scenario.
  tv::SyntheticSource source(scenario, true, size, {}, timing);
  const int frames = args.GetInt("frames", static_cast<int>(source.frames()));
  if (frames < 1) throw std::invalid_argument("--frames must be at least 1");
  for (const char* sub : {"left", "right", "calib/left", "calib/right"}) MakeEmptyDir(out / sub);

  std::ofstream truth(out / "truth.jsonl", std::ios::trunc);
  if (!truth) throw std::runtime_error("cannot write " + (out / "truth.jsonl").string());
  std::ofstream stamps(out / "frames.jsonl", std::ios::trunc);
  if (!stamps) throw std::runtime_error("cannot write " + (out / "frames.jsonl").string());
  common::Progress progress("render", frames + kBoardPairs, "pairs");
  tv::StereoFrame frame;
  for (int i = 0; i < frames; ++i) {
    source.Next(frame);
    WritePng(out / "left" / FrameName(frame.index), frame.left);
    WritePng(out / "right" / FrameName(frame.index), frame.right);
    nlohmann::ordered_json line = {{"frame", frame.index},
                                   {"fingertips", nlohmann::ordered_json::object()}};
    for (const auto& [finger, xyz] : *frame.truth) line["fingertips"][finger] = xyz;
    truth << line.dump() << "\n";
    // Each camera's capture stamp (images:DIR replays them; the frame is at the later).
    stamps << nlohmann::ordered_json{{"frame", frame.index},
                                     {"stamp_ns", frame.stamp_ns},
                                     {"left_stamp_ns", frame.LeftStampNs()},
                                     {"right_stamp_ns", frame.RightStampNs()}}
                  .dump()
           << "\n";
    progress.Step();
  }
  truth.close();
  if (!truth) throw std::runtime_error("cannot write " + (out / "truth.jsonl").string());
  stamps.close();
  if (!stamps) throw std::runtime_error("cannot write " + (out / "frames.jsonl").string());
  tv::SaveCalibration(*source.known_calibration(), (out / "stereo.yml").string());

  const tv::SyntheticSource boards("calibration", false, size);
  for (int k = 0; k < kBoardPairs; ++k) {
    boards.Render(tv::SyntheticBoardFrame(k), frame);
    WritePng(out / "calib" / "left" / FrameName(k), frame.left);
    WritePng(out / "calib" / "right" / FrameName(k), frame.right);
    progress.Step();
  }
  progress.Finish();
  std::cout << "rendered " << frames << " frames of " << source.Describe() << " (" << size.width
            << "x" << size.height << ", " << source.fps() << " fps) to " << out.string()
            << ": left/ right/ truth.jsonl frames.jsonl stereo.yml calib/left/ calib/right/ ("
            << kBoardPairs << " board pairs, 9x6 inner corners, 0.025 m squares)\n";
  return 0;
}

}  // namespace teleop::server::cli
