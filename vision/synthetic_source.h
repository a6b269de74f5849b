#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "vision/stereo_frame.h"
#include "vision/synthetic_renderer.h"

namespace teleop::vision {

/// How the synthetic cameras expose: for how long (the image is the mean over it, so
/// motion smears) and how far apart (two unsynchronised webcams).
struct SyntheticTiming {
  /// Exposure time, s; negative: the scenario's default (8 ms for the fast ones, else 0).
  double exposure_s = -1.0;
  /// The right camera's mid-exposure minus the left's, s, in [-kMaxSkewS, kMaxSkewS].
  double skew_s = 0.0;
  /// Instants averaged over an exposure (in [2, 64]).
  int exposure_samples = 16;
  /// Longest exposure, and largest |skew|, s.
  static constexpr double kMaxExposureS = 0.033, kMaxSkewS = 0.033;
};

/// The `synthetic[:SCENARIO[@WxH][?skew_ms=S&exposure_ms=E]]` source: a virtual operator
/// (or, in `calibration`, a moving chessboard) seen by the synthetic rig. Frame i: the
/// left camera's mid-exposure at i / fps (30 Hz; the fast scenarios 60 Hz), the right's
/// skew_s later (stamp_ns: the later one), truth = the marker disc centres at stamp_ns
/// (camera frame, m; empty map in `calibration`), images 8-bit grey. Next never blocks
/// (consumers pace with fps()). Deterministic: frame i is the same every time; noise is
/// seeded by i.
class SyntheticSource : public FrameSource {
 public:
  /// Throws std::invalid_argument for an unknown scenario (listing them), a bad size or
  /// timing out of range.
  SyntheticSource(const std::string& scenario, bool loop, cv::Size image_size = {1280, 720},
                  const SyntheticRenderOptions& options = {}, SyntheticTiming timing = {});

  FrameStatus Next(StereoFrame& frame) override;
  std::string Describe() const override;
  double fps() const override;
  int64_t frame_count() const override { return loop_ ? -1 : frames_; }
  std::optional<StereoCalibration> known_calibration() const override { return calibration_; }

  /// Renders frame `index` (any index; the scenario wraps) without moving the source.
  void Render(int64_t index, StereoFrame& frame) const;
  /// Frames in one play of the scenario.
  int64_t frames() const { return frames_; }
  /// The exposure and skew in use (exposure_s resolved to the scenario's default).
  const SyntheticTiming& timing() const { return timing_; }
  /// The renderer (its camera models).
  const SyntheticRenderer& renderer() const { return renderer_; }

 private:
  /// The scenes one camera integrates over its exposure centred `t_s` into the play.
  std::vector<SyntheticScene> ExposureScenes(double t_s) const;

  std::string scenario_;
  bool loop_;
  SyntheticTiming timing_;
  double fps_;
  StereoCalibration calibration_;
  SyntheticRenderer renderer_;
  int64_t frames_ = 0;
  int64_t next_ = 0;
};

}  // namespace teleop::vision
