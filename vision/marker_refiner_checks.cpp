// MarkerRefiner's position and occlusion tests, and how they recognise a marker smeared
// along its motion (the rest of the class is in marker_refiner.cpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "vision/marker_refiner.h"
#include "vision/marker_smear.h"

namespace teleop::vision {

std::optional<MarkerRefusal> MarkerRefiner::Check(const PolygonFit& fit, double white_enough,
                                                  int borders, const Smear& smear,
                                                  double* deviation) {
  // Rays along which the smear is longer than the band the ring test looks in: there the
  // polygon's and the surroundings' smears meet, so a ray that misses the white ring or the
  // patch border is excused (the outline still keeps its place at the mid level, below).
  // A smear cuts the patch border on both sides alike, something covering the marker on
  // one: the cut rays must be on both sides (along_ is 1 ahead of the centre, 2 behind it).
  // (Not the ring: what surrounds the patch, greyed into it, differs from side to side.)
  const auto two_sided = [](const int sides[3]) {
    return sides[1] + sides[2] <= 2 ||
           3 * std::min(sides[1], sides[2]) >= std::max(sides[1], sides[2]);
  };
  const int count = options_.ray_count;
  for (int k = 0; k < count; ++k) {
    along_[k] = 0;
    if (!(smear.length_px > 0.0)) continue;
    float len = 0.0f;
    const cv::Point2f u = RayDirection(k, &len);
    const double edge = radii_[k] * len;
    const double reach =
        std::max(edge * (options_.white_ring_ratio - 1.0), options_.white_ring_min_px);
    const double ahead = u.x * smear.direction.x + u.y * smear.direction.y;
    if (smear.length_px * std::abs(ahead) > reach) along_[k] = ahead > 0.0 ? 1 : 2;
  }
  int ring_rays = 0, white_rays = 0;
  for (int k = 0; k < count; ++k) {
    const bool white = ring_white_[k] >= white_enough;
    if (white || !along_[k]) ++ring_rays;
    if (white) ++white_rays;
  }
  if (4 * ring_rays < 3 * count) return MarkerRefusal::kOccluded;
  if (white_rays < options_.min_ring_rays_fraction * ring_rays) return MarkerRefusal::kOccluded;
  int patch_rays = 0, found = 0;
  for (int k = 0; k < count; ++k) {
    if (patch_radii_[k] > 0.0f) ++found;
    if (patch_radii_[k] > 0.0f || !along_[k]) ++patch_rays;
  }
  if (smear.length_px <= 0.0) found = borders;
  if (found == 0 || 2 * found < patch_rays) return MarkerRefusal::kNotOnPatch;
  // Rays that meet the border early: something darker than the patch cuts into it
  // (white beyond the usual border is only another patch touching this one).
  std::vector<float>& radii = scratch_;
  radii.clear();
  for (int k = 0; k < count; ++k) {
    if (patch_radii_[k] > 0.0f) radii.push_back(patch_radii_[k]);
  }
  std::nth_element(radii.begin(), radii.begin() + radii.size() / 2, radii.end());
  const double early = (1.0 - options_.max_patch_spread) * radii[radii.size() / 2];
  int bitten = 0, border_rays = 0, cut_sides[3] = {0, 0, 0};
  for (int k = 0; k < count; ++k) {
    const float r = patch_radii_[k];
    const bool cut = r < 0.0f || (r > 0.0f && r < early);
    if (cut) ++cut_sides[along_[k]];
    if (cut && along_[k]) continue;
    ++border_rays;
    if (cut) ++bitten;
  }
  if (bitten > (1.0 - options_.min_patch_rays_fraction) * border_rays || !two_sided(cut_sides))
    return MarkerRefusal::kOccluded;
  // A cut outline: one ray off the polygon (smeared, when it is) by more than a fraction of
  // its size, or than the rounding blur gives a small polygon's corners.
  const double circumradius_px = fit.circumradius * std::sqrt(l11_ * l22_);
  const double deviation_px =
      smear.length_px > 0.0 ? SmearedDeviationPx(fit, smear) : fit.max_deviation * circumradius_px;
  if (deviation) *deviation = deviation_px;
  if (deviation_px > std::max(options_.max_outline_deviation * circumradius_px,
                              options_.max_outline_deviation_px)) {
    return MarkerRefusal::kOccluded;
  }
  return std::nullopt;
}

cv::Point2f MarkerRefiner::RayDirection(int k, float* len) const {
  const float vx = static_cast<float>(l11_) * ray_cos_[k];
  const float vy = static_cast<float>(l21_) * ray_cos_[k] + static_cast<float>(l22_) * ray_sin_[k];
  *len = std::sqrt(vx * vx + vy * vy);
  return {vx / *len, vy / *len};
}

std::vector<cv::Point2d> MarkerRefiner::FittedPolygon(const PolygonFit& fit) const {
  std::vector<cv::Point2d> polygon;
  for (int j = 0; j < fit.edges; ++j) {
    const double angle = fit.vertex_angle + 2.0 * std::numbers::pi * j / fit.edges;
    const double qx = fit.circumradius * std::cos(angle), qy = fit.circumradius * std::sin(angle);
    polygon.emplace_back(centre_x_ + l11_ * qx, centre_y_ + l21_ * qx + l22_ * qy);
  }
  return polygon;
}

double MarkerRefiner::SmearedDeviationPx(const PolygonFit& fit, const Smear& smear) {
  // The fitted polygon smeared: along each ray, where half of the smear's segment is inside it
  // (the mid-level outline), against the measured outline.
  const std::vector<cv::Point2d> polygon = FittedPolygon(fit);
  const cv::Point2d centre(centre_x_, centre_y_);
  if (SmearedCover(polygon, centre, smear) <= 0.5) return std::numeric_limits<double>::infinity();
  const double far = 2.0 * fit.circumradius * std::max(l11_, l22_) + smear.length_px;
  std::vector<double>& predicted = predicted_;
  predicted.resize(options_.ray_count);
  double sum_mp = 0.0, sum_pp = 0.0;
  for (int k = 0; k < options_.ray_count; ++k) {
    float len = 0.0f;
    const cv::Point2f u = RayDirection(k, &len);
    double lo = 0.0, hi = far;
    while (hi - lo > 0.05) {
      const double s = 0.5 * (lo + hi);
      (SmearedCover(polygon, centre + s * cv::Point2d(u), smear) > 0.5 ? lo : hi) = s;
    }
    predicted[k] = 0.5 * (lo + hi);
    sum_mp += radii_[k] * len * predicted[k];
    sum_pp += predicted[k] * predicted[k];
  }
  // The polygon was fitted to the smeared outline, so its size is refitted (a few percent).
  const double scale = std::clamp(sum_mp / sum_pp, 0.9, 1.1);
  double worst = 0.0;
  for (int k = 0; k < options_.ray_count; ++k) {
    float len = 0.0f;
    RayDirection(k, &len);
    worst = std::max(worst, std::abs(radii_[k] * len - scale * predicted[k]));
  }
  return worst;
}

cv::Point2d MarkerRefiner::OutlineSmearDirection(const PolygonFit& fit) {
  // A smear of a polygon's size cuts the corners across its motion: the direction (of 16)
  // whose smear of that length fits the outline best.
  const double length = fit.circumradius * std::sqrt(l11_ * l22_);
  cv::Point2d best_direction(1.0, 0.0);
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 16; ++i) {
    const double angle = std::numbers::pi * i / 16;
    const cv::Point2d direction(std::cos(angle), std::sin(angle));
    const double deviation = SmearedDeviationPx(fit, {direction, length});
    if (deviation < best) {
      best = deviation;
      best_direction = direction;
    }
  }
  return best_direction;
}

cv::Point2d MarkerRefiner::RingSmearDirection() const {
  // Direction: where the white ring is greyest, as a second harmonic over the rays' image
  // angles (a smear greys the ring on both sides; something covering it, on one).
  double b = 0.0, c = 0.0;
  for (int k = 0; k < options_.ray_count; ++k) {
    float len = 0.0f;
    const cv::Point2f u = RayDirection(k, &len);
    const double cos2 = u.x * u.x - u.y * u.y, sin2 = 2.0 * u.x * u.y;
    b += ring_white_[k] * cos2;
    c += ring_white_[k] * sin2;
  }
  const double angle = 0.5 * (std::atan2(c, b) + std::numbers::pi);
  return {std::cos(angle), std::sin(angle)};
}

}  // namespace teleop::vision
