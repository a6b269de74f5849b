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
};

/// What one finger's image track says about its marker's motion in the image being searched
/// (MarkerTracks::Motions). It only lets the occlusion tests accept a marker smeared along that
/// motion, by at most `sweep_px`'s length (an exposure never lasts longer than the frame
/// period); the position reported is always the one measured in the image (DESIGN §8).
struct MarkerMotion {
  int edges = 0;         ///< edge count of the finger's marker
  cv::Point2d at_px;     ///< the track's predicted position, px of the searched image
  cv::Point2d sweep_px;  ///< the track's image velocity times the frame period, px
};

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
