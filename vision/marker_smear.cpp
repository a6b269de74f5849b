#include "vision/marker_smear.h"

#include <algorithm>
#include <cmath>

namespace teleop::vision {

std::optional<MarkerMotion> MotionNear(std::span<const MarkerMotion> motions,
                                       const cv::Point2d& centre_px, double radius_px, int edges) {
  std::optional<MarkerMotion> best;
  double best_distance = 0.0;
  for (const MarkerMotion& m : motions) {
    const double sweep = cv::norm(m.sweep_px);
    if (!(sweep >= kMinSweepPx) || (edges != 0 && m.edges != edges)) continue;
    const double distance = cv::norm(m.at_px - centre_px);
    if (distance > radius_px + 0.5 * sweep + 4.0) continue;
    if (!best || distance < best_distance) {
      best = m;
      best_distance = distance;
    }
  }
  return best;
}

int FaintEnd(double speed_then, double speed_now) {
  if (speed_now > 1.25 * speed_then) return 1;
  if (speed_now < 0.8 * speed_then) return -1;
  return 0;
}

double SmearedCover(const std::vector<cv::Point2d>& polygon, const cv::Point2d& p,
                    const Smear& smear) {
  const cv::Point2d d = smear.direction;
  const double half = 0.5 * smear.length_px;
  if (!(half > 0.0)) {
    // No smear: inside or not (a point on an edge counts as inside).
    for (size_t i = 0; i < polygon.size(); ++i) {
      const cv::Point2d a = polygon[i], b = polygon[(i + 1) % polygon.size()];
      const cv::Point2d edge = b - a, to = p - a;
      if (edge.x * to.y - edge.y * to.x < 0.0) return 0.0;
    }
    return 1.0;
  }
  // Clip the parameter range [-half, half] of p + t d by each edge's half-plane (the
  // polygon counter-clockwise in image coordinates, y down: cross(edge, to) >= 0 inside).
  double lo = -half, hi = half;
  for (size_t i = 0; i < polygon.size() && lo < hi; ++i) {
    const cv::Point2d a = polygon[i], b = polygon[(i + 1) % polygon.size()];
    const cv::Point2d edge = b - a, to = p - a;
    // inside(t) = cross(edge, to + t d) = c0 + t c1 >= 0
    const double c0 = edge.x * to.y - edge.y * to.x, c1 = edge.x * d.y - edge.y * d.x;
    if (std::abs(c1) < 1e-12) {
      if (c0 < 0.0) return 0.0;
      continue;
    }
    const double t = -c0 / c1;
    if (c1 > 0.0) {
      lo = std::max(lo, t);
    } else {
      hi = std::min(hi, t);
    }
  }
  return hi > lo ? (hi - lo) / (2.0 * half) : 0.0;
}

}  // namespace teleop::vision
