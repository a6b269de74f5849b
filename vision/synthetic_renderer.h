#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "vision/stereo_calibration.h"
#include "vision/synthetic_raster.h"
#include "vision/synthetic_world.h"

namespace teleop::vision {

/// Rendering options of the synthetic cameras, with their defaults.
struct SyntheticRenderOptions {
  MarkerGeometry marker;     ///< polygon 7.5 mm circumradius on a 22 mm white patch
  double blur_sigma = 0.7;   ///< optics blur, px
  double noise_sigma = 2.5;  ///< sensor noise, grey levels (0: none)
  bool clutter = true;       ///< dark rectangles and blobs on the back wall
  bool hand = true;          ///< skin-grey hand silhouette and a black sleeve at the wrist
};

/// Renders synthetic scenes as seen by a calibrated stereo rig: 8-bit grey images
/// (CV_8UC1). Background (back wall with a lighting gradient and dark clutter, the
/// palm, the sleeve) is drawn once; each frame copies it, draws the fingers, the
/// markers or the board (anti-aliased, in ROIs), blurs those ROIs and adds noise.
/// Thread-compatible: Render is const and keeps no per-call state.
class SyntheticRenderer {
 public:
  /// A renderer for the rig of `calibration` (its M1 D1 M2 D2 R T and image size).
  explicit SyntheticRenderer(const StereoCalibration& calibration,
                             const SyntheticRenderOptions& options = {});

  /// Renders `scene` into `left` and `right`; the noise is a pure function of `seed`.
  void Render(const SyntheticScene& scene, uint64_t seed, cv::Mat& left, cv::Mat& right) const;
  /// Renders each camera's exposure: the mean of its scenes (instants spread over the
  /// exposure; one scene: a still image, as Render), then the noise once, so moving
  /// markers smear along their motion. Either list may not be empty.
  void RenderExposure(const std::vector<SyntheticScene>& left_scenes,
                      const std::vector<SyntheticScene>& right_scenes, uint64_t seed, cv::Mat& left,
                      cv::Mat& right) const;

  /// The camera models (0 left, 1 right).
  const SyntheticView& view(int camera) const { return views_[camera]; }

 private:
  void RenderView(const SyntheticScene& scene, int camera, cv::RNG& rng, cv::Mat& out) const;
  /// Fingers, markers and board of `scene` over the background (no noise).
  void DrawScene(const SyntheticScene& scene, int camera, cv::Mat& out) const;
  /// The mean of `scenes` drawn (no noise): only the region they change is averaged.
  void DrawExposure(const std::vector<SyntheticScene>& scenes, int camera, cv::Mat& out) const;
  /// Region of the image that `scene`'s fingers and markers cover, px.
  cv::Rect SceneBounds(const SyntheticScene& scene, int camera) const;
  void AddNoise(cv::RNG& rng, cv::Mat& out) const;
  void DrawFingers(const SyntheticScene& scene, int camera, cv::Mat& image) const;
  void DrawMarker(const MarkerPose& marker, int camera, cv::Mat& image) const;
  cv::Mat MakeBackground(int camera, bool with_hand) const;

  SyntheticRenderOptions options_;
  std::array<SyntheticView, 2> views_;
  std::array<cv::Mat, 2> background_, background_with_hand_;
  cv::Mat noise_bank_;  ///< CV_16S, rows = height + kNoiseRows
};

}  // namespace teleop::vision
