#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "vision/stereo_frame.h"
#include "vision/synthetic_renderer.h"

namespace teleop::vision {

/// The `synthetic[:SCENARIO[@WxH]]` source: a virtual operator (or, in `calibration`,
/// a moving chessboard) seen by the synthetic rig. Frame i: stamp_ns = i * 1e9 / 30,
/// truth = the marker disc centres (camera frame, m; empty map in `calibration`),
/// images 8-bit grey. Next never blocks (consumers pace with fps()). Deterministic:
/// frame i is the same every time; noise is seeded by i.
class SyntheticSource : public FrameSource {
 public:
  /// Throws std::invalid_argument for an unknown scenario (listing them) or a bad size.
  SyntheticSource(const std::string& scenario, bool loop, cv::Size image_size = {1280, 720},
                  const SyntheticRenderOptions& options = {});

  FrameStatus Next(StereoFrame& frame) override;
  std::string Describe() const override;
  double fps() const override;
  int64_t frame_count() const override { return loop_ ? -1 : frames_; }
  std::optional<StereoCalibration> known_calibration() const override { return calibration_; }

  /// Renders frame `index` (any index; the scenario wraps) without moving the source.
  void Render(int64_t index, StereoFrame& frame) const;
  /// Frames in one play of the scenario.
  int64_t frames() const { return frames_; }
  /// The renderer (its camera models).
  const SyntheticRenderer& renderer() const { return renderer_; }

 private:
  std::string scenario_;
  bool loop_;
  StereoCalibration calibration_;
  SyntheticRenderer renderer_;
  int64_t frames_ = 0;
  int64_t next_ = 0;
};

}  // namespace teleop::vision
