// MarkerRefiner's position and occlusion tests, and how they recognise a marker smeared
// along its motion (the rest of the class is in marker_refiner.cpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "vision/grey_sample.h"
#include "vision/marker_refiner.h"
#include "vision/marker_smear.h"

namespace teleop::vision {
namespace {

// Smears shorter than this are not looked for, px.
constexpr double kMinSmearPx = 3.0;

// SmearedCover with the optics' blur across the smear (Smear::across_blur_px): the mean of the
// cover at the point and at that offset on either side (it rounds the swept polygon's corners).
double BlurredCover(const std::vector<cv::Point2d>& polygon, const cv::Point2d& p,
                    const Smear& smear) {
  if (!(smear.across_blur_px > 0.0)) return SmearedCover(polygon, p, smear);
  const cv::Point2d across =
      smear.across_blur_px * cv::Point2d(-smear.direction.y, smear.direction.x);
  return (SmearedCover(polygon, p - across, smear) + SmearedCover(polygon, p, smear) +
          SmearedCover(polygon, p + across, smear)) /
         3.0;
}

}  // namespace

std::optional<MarkerRefusal> MarkerRefiner::Check(const PolygonFit& fit, double white_enough,
                                                  int borders, const Smear& smear,
                                                  double* deviation) {
  // Rays along which the smear is longer than the band the ring test looks in: there the
  // polygon's and the surroundings' smears meet, so a ray that misses the white ring or the
  // patch border is excused (the outline still keeps its place at the mid level, below).
  // A smear cuts the patch border on both sides alike, something covering the marker on
  // one: the cut rays must be on both sides (along_ is 1 ahead of the centre, 2 behind it).
  // (Not the ring: what surrounds the patch, greyed into it, differs from side to side.)
  // Except on the side where the finger's track says the smear fades (Smear::faint_end: a
  // finger speeding up or stopping within the exposure dwells at one end of its sweep, and
  // its smear thins into the patch at the other): the cut may be mostly there.
  const auto two_sided = [&](const int sides[3]) {
    if (sides[1] + sides[2] <= 2 ||
        3 * std::min(sides[1], sides[2]) >= std::max(sides[1], sides[2]))
      return true;
    const int faint = smear.faint_end > 0 ? 1 : smear.faint_end < 0 ? 2 : 0;
    return faint != 0 && sides[faint] > sides[3 - faint];
  };
  const int count = options_.ray_count;
  MarkAlong(smear);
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

void MarkerRefiner::MarkAlong(const Smear& smear) {
  for (int k = 0; k < options_.ray_count; ++k) {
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
      (BlurredCover(polygon, centre + s * cv::Point2d(u), smear) > 0.5 ? lo : hi) = s;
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

double MarkerRefiner::EdgeRampPx(const cv::Mat& grey, double black, double white,
                                 const cv::Point2d& direction, double reach) const {
  // From the centre outwards: where the grey level first passes a quarter of the way from
  // black to white, and then half way (the mid-level outline).
  const double quarter = black + 0.25 * (white - black), half = 0.5 * (black + white);
  const double lo_x = roi_.x, lo_y = roi_.y;
  const double hi_x = roi_.x + roi_.width - 1.001, hi_y = roi_.y + roi_.height - 1.001;
  double s_quarter = -1.0;
  for (double s = 0.0; s <= reach; s += 0.25) {
    const double x = centre_x_ + s * direction.x, y = centre_y_ + s * direction.y;
    if (!(x >= lo_x && y >= lo_y && x < hi_x && y < hi_y)) return -1.0;
    const float v = Bilinear(grey, static_cast<float>(x), static_cast<float>(y));
    if (s_quarter < 0.0 && v >= quarter) s_quarter = s;
    if (v >= half) return s_quarter < 0.0 ? -1.0 : s - s_quarter;
  }
  return -1.0;
}

double MarkerRefiner::MeasuredSmearPx(const cv::Mat& grey, double black, double white,
                                      const cv::Point2d& direction, double reach) const {
  // Along a box smear of length L the darkness falls from 3/4 to 1/2 over L/4 (wherever the
  // polygon is at least L long along it), at both ends; across it, only the optics' blur
  // widens the edge. A cover leaves its edge sharp: the two ends disagree, or show no smear.
  const cv::Point2d across(-direction.y, direction.x);
  const double ahead = EdgeRampPx(grey, black, white, direction, reach);
  const double behind = EdgeRampPx(grey, black, white, -direction, reach);
  const double side_a = EdgeRampPx(grey, black, white, across, reach);
  const double side_b = EdgeRampPx(grey, black, white, -across, reach);
  if (ahead < 0.0 || behind < 0.0 || side_a < 0.0 || side_b < 0.0) return 0.0;
  const double blur = std::min(side_a, side_b);
  const auto length = [&](double ramp) {
    return 4.0 * std::sqrt(std::max(0.0, ramp * ramp - blur * blur));
  };
  const double l_ahead = length(ahead), l_behind = length(behind);
  if (std::min(l_ahead, l_behind) < 0.5 * std::max(l_ahead, l_behind)) return 0.0;
  return 0.5 * (l_ahead + l_behind);
}

bool MarkerRefiner::Smeared(const cv::Mat& grey, double black, double white, const PolygonFit& fit,
                            const std::optional<MarkerMotion>& motion) const {
  if (!motion || motion->edges != fit.edges) return false;
  const double size_px = 2.0 * fit.circumradius * std::sqrt(l11_ * l22_);
  const cv::Point2d direction = motion->sweep_px / cv::norm(motion->sweep_px);
  // The measured length is at most 4x the longer ramp along the motion: most markers of a
  // moving finger are not smeared, and need no ramps across.
  const double ahead = EdgeRampPx(grey, black, white, direction, size_px + 4.0);
  const double behind = EdgeRampPx(grey, black, white, -direction, size_px + 4.0);
  if (ahead < 0.0 || behind < 0.0 || 4.0 * std::max(ahead, behind) < kMinSmearPx) return false;
  return MeasuredSmearPx(grey, black, white, direction, size_px + 4.0) >= kMinSmearPx;
}

Smear MarkerRefiner::FitSmear(const cv::Mat& grey, double black, double white,
                              const PolygonFit& fit, double white_enough, int borders,
                              const MarkerMotion& motion) {
  // The direction is the finger's. The length is measured on the image, both ends alike
  // (MeasuredSmearPx), and must be within the sweep of one frame period (a real camera's
  // exposure is unknown, but not longer; a quarter more and a pixel for the track's speed
  // error) and the polygon's size. Of the lengths near it that explain every failed test,
  // the one whose swept outline fits best (it also sets how far the centroid gathers the
  // smeared darkness). The outline model includes the optics' blur across the motion (1.5 x
  // the edge ramp there): a smear as long as the polygon leaves little of it at full
  // darkness, and a sharp model's corners then stand out of the measured outline.
  const double sweep = cv::norm(motion.sweep_px);
  const cv::Point2d direction = motion.sweep_px / sweep;
  const double size_px = 2.0 * fit.circumradius * std::sqrt(l11_ * l22_);
  const double measured = MeasuredSmearPx(grey, black, white, direction, size_px + 4.0);
  const double longest = std::min({size_px, 1.25 * sweep + 1.0, 1.5 * measured + 1.0});
  const cv::Point2d across(-direction.y, direction.x);
  const double side_a = EdgeRampPx(grey, black, white, across, size_px + 4.0);
  const double side_b = EdgeRampPx(grey, black, white, -across, size_px + 4.0);
  const double blur_px = side_a > 0.0 && side_b > 0.0 ? 1.5 * std::min(side_a, side_b) : 0.0;
  Smear smear;
  double best = std::numeric_limits<double>::infinity();
  for (double length = std::max(kMinSmearPx, 0.6 * measured); length <= longest; length += 1.0) {
    double deviation = 0.0;
    const Smear tried{direction, length, blur_px, motion.faint_end};
    if (!Check(fit, white_enough, borders, tried, &deviation) && deviation < best) {
      best = deviation;
      smear = tried;
    }
  }
  return smear;
}

}  // namespace teleop::vision
