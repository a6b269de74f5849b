#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <vector>

#include "vision/fingertip.h"
#include "vision/marker_options.h"
#include "vision/marker_shape.h"
#include "vision/marker_smear.h"

namespace teleop::vision {

/// Where to look for one marker at full resolution (from a coarse blob or a track).
struct MarkerSeed {
  cv::Point seed_px;  ///< a pixel inside the dark polygon
  double white0 = 0;  ///< provisional white level of the patch (grey level)
  cv::Rect roi;       ///< region that holds the polygon and its white ring
  /// The tracked fingers' motions (px of `grey`): a candidate near a moving finger's
  /// prediction may be that finger's marker smeared along its motion. Empty: none is.
  std::span<const MarkerMotion> motions;
};

/// What MarkerRefiner::Refine made of a seed.
enum class RefineOutcome {
  kMarker,   ///< a marker (filled in)
  kNothing,  ///< no marker-like candidate (faint, not closed, no white ring, too big)
  kRefused,  ///< a dark candidate with a white ring, refused: see MarkerRefiner::refused()
};

/// Full-resolution identification of one marker around a seed: local black/white levels,
/// the dark region, the paper's tests, the sub-pixel radial outline and its edge count,
/// and the grey-level weighted centroid. A marker smeared along its finger's tracked motion
/// (MarkerSeed::motions) is recognised as such: the length is fitted along the motion's
/// direction, up to its sweep; the tests excuse the rays along the smear, want the patch cut on
/// both sides of it and the outline to be the swept polygon's. Without a motion (a still or
/// slow finger, an untracked image) a marker is judged unsmeared. Keeps work buffers: not
/// thread-safe.
class MarkerRefiner {
 public:
  /// `options` must already be valid (MarkerDetector checks them).
  explicit MarkerRefiner(const MarkerDetectorOptions& options);

  /// Fills `marker` when `seed` holds a marker. `grey` is 8-bit single channel;
  /// `seed.roi` must lie inside it and reach max_patch_ratio polygon radii around it.
  RefineOutcome Refine(const cv::Mat& grey, const MarkerSeed& seed, MarkerDetection& marker);

  /// Where and why the last Refine that returned kRefused refused its candidate.
  const RefusedMarker& refused() const { return refused_; }

 private:
  bool FloodRegion(const cv::Mat& grey, const MarkerSeed& seed, double threshold);
  /// The grey level below which `fraction` of the flooded region's pixels lie.
  double RegionQuantile(double fraction) const;
  bool CastRays(const cv::Mat& grey, double threshold, bool with_ring);
  RefineOutcome Refuse(MarkerRefusal reason);
  int FindPatchBorder(const cv::Mat& grey, double exit_level, float reach);
  /// The position and occlusion tests of a fitted candidate, the rays along `smear` excused
  /// (none when its length is 0); the first refusal, or nothing when it passes. Sets
  /// `deviation_px` (when given and the outline is reached) to the outline's largest deviation.
  std::optional<MarkerRefusal> Check(const PolygonFit& fit, double white_enough, int borders,
                                     const Smear& smear, double* deviation_px = nullptr);
  /// The smear along `motion` that passes Check with the best outline fit (length 0: none),
  /// its outline model blurred across the motion as the image is (Smear::across_blur_px).
  Smear FitSmear(const cv::Mat& grey, double black, double white, const PolygonFit& fit,
                 double white_enough, int borders, const MarkerMotion& motion);
  /// From the centre along `direction` (unit, image px): the distance from where the grey
  /// level passes a quarter of the way from black to white to where it passes half way; -1
  /// when not within `reach` px or the region.
  double EdgeRampPx(const cv::Mat& grey, double black, double white, const cv::Point2d& direction,
                    double reach) const;
  /// The smear length along `direction` the edge ramps at both ends say, px (0: none, or
  /// the ends disagree).
  double MeasuredSmearPx(const cv::Mat& grey, double black, double white,
                         const cv::Point2d& direction, double reach) const;
  /// Largest distance, px, between the measured outline and the fitted polygon's smeared
  /// mid-level outline (its size refitted within 10 %).
  double SmearedDeviationPx(const PolygonFit& fit, const Smear& smear);
  /// Marks in along_ the rays along `smear` (1 ahead of the centre, 2 behind it; all 0 when
  /// its length is 0): where it is longer than the band the ring test looks in.
  void MarkAlong(const Smear& smear);
  /// The fitted polygon's vertices, image px.
  std::vector<cv::Point2d> FittedPolygon(const PolygonFit& fit) const;
  /// Ray k's unit image direction; `len`: image px per whitened unit along it.
  cv::Point2f RayDirection(int k, float* len) const;
  /// Whether the candidate is smeared along `motion` (its finger's, of its edge count): the
  /// edge ramps at both ends along it say at least kMinSmearPx.
  bool Smeared(const cv::Mat& grey, double black, double white, const PolygonFit& fit,
               const std::optional<MarkerMotion>& motion) const;
  /// The grey-level weighted centroid; `smeared`: the white level without a slope.
  cv::Point2d WeightedCentroid(const cv::Mat& grey, double black, double white, const Smear& smear,
                               bool smeared, double* area);

  MarkerDetectorOptions options_;
  std::vector<float> ray_cos_, ray_sin_;
  cv::Rect roi_;
  std::vector<uint8_t> mask_;  // roi_-sized, 1 = region
  std::vector<int32_t> stack_;
  std::array<int, 256> histogram_{};  // grey levels of the region
  int region_count_ = 0;
  cv::Rect region_box_;                 // bounding box of the region, image px
  double centre_x_ = 0, centre_y_ = 0;  // region centroid, image px
  double l11_ = 1, l21_ = 0, l22_ = 1;  // Cholesky factor of the region covariance
  double step_px_ = 1;
  std::vector<float> radii_;          // whitened radius of the outline per ray
  std::vector<float> ring_white_;     // brightest ring sample per ray
  std::vector<cv::Point2f> ring_at_;  // where it was
  // Whitened radius of the patch border per ray; 0: none within reach; -1: no patch at all
  // (the ray leaves the outline into something darker than the patch).
  std::vector<float> patch_radii_;
  std::vector<uint8_t> along_;  // per ray: along the smear (Check)
  std::vector<float> scratch_;
  std::vector<double> predicted_;  // smeared outline radius per ray, px
  RefusedMarker refused_;
  cv::Mat dilated_;
};

}  // namespace teleop::vision
