#include "vision/synthetic_source.h"

#include <cmath>

#include "vision/synthetic_rig.h"
#include "vision/synthetic_world.h"

namespace teleop::vision {

SyntheticSource::SyntheticSource(const std::string& scenario, bool loop, cv::Size image_size,
                                 const SyntheticRenderOptions& options)
    : scenario_((CheckSyntheticScenario(scenario), scenario)),
      loop_(loop),
      calibration_(SyntheticRigCalibration(image_size)),
      renderer_(calibration_, options),
      frames_(SyntheticScenarioFrames(scenario)) {}

FrameStatus SyntheticSource::Next(StereoFrame& frame) {
  if (!loop_ && next_ >= frames_) return FrameStatus::kEnd;
  Render(next_, frame);
  ++next_;
  return FrameStatus::kFrame;
}

void SyntheticSource::Render(int64_t index, StereoFrame& frame) const {
  const SyntheticScene scene = SyntheticSceneAt(scenario_, index, calibration_.image_size);
  renderer_.Render(scene, static_cast<uint64_t>(index), frame.left, frame.right);
  frame.index = index;
  frame.stamp_ns = static_cast<int64_t>(std::llround(index * 1e9 / kSyntheticFps));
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
  return text;
}

double SyntheticSource::fps() const { return kSyntheticFps; }

}  // namespace teleop::vision
