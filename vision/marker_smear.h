#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <vector>

namespace teleop::vision {

/// A straight motion smear: the image of a marker moved `length_px` along `direction` (a
/// unit vector, image px; its sign does not matter) while the shutter was open.
struct Smear {
  cv::Point2d direction{1.0, 0.0};
  double length_px = 0.0;
  /// The optics' blur across the smear that the outline model adds (its mid-level outline
  /// averaged over +-this offset across the motion), px; 0: a sharp polygon.
  double across_blur_px = 0.0;
  /// The end along `direction` where the smear fades (MarkerMotion::faint_end), 0: neither.
  int faint_end = 0;
};

/// What one finger's image track says about its marker's motion in the image being searched
/// (MarkerTracks::Motions). It only lets the occlusion tests accept a marker smeared along that
/// motion, by at most `sweep_px`'s length (an exposure never lasts longer than the frame
/// period); the position reported is always the one measured in the image (DESIGN §8).
struct MarkerMotion {
  int edges = 0;         ///< edge count of the finger's marker
  cv::Point2d at_px;     ///< the track's predicted position, px of the searched image
  cv::Point2d sweep_px;  ///< the track's image velocity times the frame period, px
  /// Which end of the smear the track says is faint: +1 ahead (the finger speeding up over the
  /// exposure, as at the start of a stroke), -1 behind (slowing down, as at its end), 0 neither
  /// or unknown. A marker spends less of the exposure at its fast end, so there its smear fades
  /// into its patch, on that side only (MarkerRefiner::Check).
  int faint_end = 0;
};

/// The faint end (MarkerMotion::faint_end) of a track whose image speed goes from `speed_then`
/// to `speed_now` (px/s): +1 when it grew by over a quarter, -1 when it fell by over a fifth.
int FaintEnd(double speed_then, double speed_now);

/// A motion that sweeps less than this in a frame period gets no smear model: a still or
/// slow finger's marker is judged as a still one, px.
constexpr double kMinSweepPx = 3.0;

/// The motion of `motions` that can explain a candidate of `edges` edges (0: any) centred
/// at `centre_px` with circumradius `radius_px`: fast enough (kMinSweepPx), its prediction
/// within the radius plus half its sweep (and 4 px) of the centre; the nearest such one.
std::optional<MarkerMotion> MotionNear(std::span<const MarkerMotion> motions,
                                       const cv::Point2d& centre_px, double radius_px,
                                       int edges = 0);

/// The share (0..1) of the segment from p - L/2 d to p + L/2 d that lies inside the convex
/// polygon `polygon` (vertices in order, image px): how dark p is after the smear.
double SmearedCover(const std::vector<cv::Point2d>& polygon, const cv::Point2d& p,
                    const Smear& smear);

}  // namespace teleop::vision
