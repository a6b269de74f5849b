#include "vision/synthetic_source.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "vision/synthetic_rig.h"
#include "vision/synthetic_world.h"

namespace teleop::vision {

namespace {

SyntheticTiming Resolved(const std::string& scenario, SyntheticTiming timing) {
  if (timing.exposure_s < 0) timing.exposure_s = IsFastScenario(scenario) ? 0.008 : 0.0;
  if (!(timing.exposure_s <= SyntheticTiming::kMaxExposureS) ||
      !(std::abs(timing.skew_s) <= SyntheticTiming::kMaxSkewS) || timing.exposure_samples < 2 ||
      timing.exposure_samples > 64) {
    throw std::invalid_argument(
        "synthetic timing: need exposure in [0, 33] ms, |skew| <= 33 ms and 2..64 samples");
  }
  return timing;
}

std::string Millis(double seconds) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", seconds * 1e3);
  return text;
}

}  // namespace

SyntheticSource::SyntheticSource(const std::string& scenario, bool loop, cv::Size image_size,
                                 const SyntheticRenderOptions& options, SyntheticTiming timing)
    : scenario_((CheckSyntheticScenario(scenario), scenario)),
      loop_(loop),
      timing_(Resolved(scenario, timing)),
      fps_(SyntheticScenarioFps(scenario)),
      calibration_(SyntheticRigCalibration(image_size)),
      renderer_(calibration_, options),
      frames_(SyntheticScenarioFrames(scenario)) {}

FrameStatus SyntheticSource::Next(StereoFrame& frame) {
  if (!loop_ && next_ >= frames_) return FrameStatus::kEnd;
  Render(next_, frame);
  ++next_;
  return FrameStatus::kFrame;
}

std::vector<SyntheticScene> SyntheticSource::ExposureScenes(double t_s) const {
  const cv::Size size = calibration_.image_size;
  if (timing_.exposure_s <= 0) return {SyntheticSceneAtTime(scenario_, t_s, size)};
  std::vector<SyntheticScene> scenes;
  const int n = timing_.exposure_samples;
  for (int k = 0; k < n; ++k) {
    // Instants at the centres of n equal slices of the exposure.
    const double offset = ((k + 0.5) / n - 0.5) * timing_.exposure_s;
    scenes.push_back(SyntheticSceneAtTime(scenario_, t_s + offset, size));
  }
  return scenes;
}

void SyntheticSource::Render(int64_t index, StereoFrame& frame) const {
  const int64_t left_ns = static_cast<int64_t>(std::llround(index * 1e9 / fps_));
  const int64_t right_ns = left_ns + static_cast<int64_t>(std::llround(timing_.skew_s * 1e9));
  frame.index = index;
  frame.SetCameraStamps(left_ns, right_ns);
  const bool still = timing_.exposure_s <= 0 && timing_.skew_s == 0;
  const SyntheticScene scene =
      still ? SyntheticSceneAt(scenario_, index, calibration_.image_size)
            : SyntheticSceneAtTime(scenario_, 1e-9 * static_cast<double>(frame.stamp_ns),
                                   calibration_.image_size);
  if (still) {
    renderer_.Render(scene, static_cast<uint64_t>(index), frame.left, frame.right);
  } else {
    const double left_s = index / fps_;
    renderer_.RenderExposure(ExposureScenes(left_s), ExposureScenes(left_s + timing_.skew_s),
                             static_cast<uint64_t>(index), frame.left, frame.right);
  }
  std::map<std::string, std::array<double, 3>> truth;
  for (const MarkerPose& m : scene.markers) {
    truth[m.finger] = {m.center_m[0], m.center_m[1], m.center_m[2]};
  }
  frame.truth = std::move(truth);
}

std::string SyntheticSource::Describe() const {
  std::string text = "synthetic:" + scenario_;
  const cv::Size size = calibration_.image_size;
  if (size != cv::Size(kSyntheticWidth, kSyntheticHeight)) {
    text += "@" + std::to_string(size.width) + "x" + std::to_string(size.height);
  }
  std::string options;
  if (timing_.skew_s != 0) options += "skew_ms=" + Millis(timing_.skew_s);
  if (timing_.exposure_s != Resolved(scenario_, {}).exposure_s)
    options +=
        (options.empty() ? "" : "&") + std::string("exposure_ms=") + Millis(timing_.exposure_s);
  if (!options.empty()) text += "?" + options;
  return text;
}

double SyntheticSource::fps() const { return fps_; }

}  // namespace teleop::vision
