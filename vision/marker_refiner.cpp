#include "vision/marker_refiner.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "vision/grey_sample.h"
#include "vision/marker_shape.h"
#include "vision/marker_smear.h"

namespace teleop::vision {
namespace {

// Whitened radii of a regular polygon lie in [1.41, 2.83] (triangle) .. 2 (disc).
constexpr float kRayStart = 0.8f, kRayEnd = 3.6f;

}  // namespace

MarkerRefiner::MarkerRefiner(const MarkerDetectorOptions& options) : options_(options) {
  ray_cos_.resize(options_.ray_count);
  ray_sin_.resize(options_.ray_count);
  for (int k = 0; k < options_.ray_count; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / options_.ray_count;
    ray_cos_[k] = static_cast<float>(std::cos(angle));
    ray_sin_[k] = static_cast<float>(std::sin(angle));
  }
  radii_.resize(options_.ray_count);
  ring_white_.resize(options_.ray_count);
  ring_at_.resize(options_.ray_count);
  patch_radii_.resize(options_.ray_count);
  along_.resize(options_.ray_count);
}

RefineOutcome MarkerRefiner::Refuse(MarkerRefusal reason) {
  refused_ = {{centre_x_, centre_y_}, reason};
  return RefineOutcome::kRefused;
}

RefineOutcome MarkerRefiner::Refine(const cv::Mat& grey, const MarkerSeed& seed,
                                    MarkerDetection& marker) {
  constexpr RefineOutcome kNothing = RefineOutcome::kNothing;
  const cv::Point s = seed.seed_px;
  if (s.x < 1 || s.y < 1 || s.x >= grey.cols - 1 || s.y >= grey.rows - 1) return kNothing;
  double black0 = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) black0 += grey.at<uint8_t>(s.y + dy, s.x + dx);
  }
  black0 /= 9.0;
  if (seed.white0 - black0 < options_.min_contrast) return kNothing;
  // Cheap early rejection of dark blobs on a grey background (before the flood).
  if (seed.white0 - black0 < options_.min_relative_contrast * (seed.white0 + black0))
    return kNothing;
  const double threshold0 = 0.5 * (black0 + seed.white0);
  if (!FloodRegion(grey, seed, threshold0)) return kNothing;
  if (!CastRays(grey, threshold0, true)) return kNothing;
  // Only a moving finger's marker may be smeared (its edge count is checked after the fit).
  const double region_radius = 0.5 * std::hypot(region_box_.width, region_box_.height);
  const std::optional<MarkerMotion> motion =
      MotionNear(seed.motions, {centre_x_, centre_y_}, region_radius);

  // White level: median of the brightest ring sample of every ray. Black level: the lower
  // quartile of the region (its edge pixels are partly white). A smear spreads partly dark
  // pixels over the region and greys the ring: near a moving finger, a candidate that fails
  // the contrast tests so is judged with its lower decile (a smear's core keeps the
  // polygon's black), and must then pass as a smear of that finger's motion.
  std::vector<float> whites(ring_white_);
  std::nth_element(whites.begin(), whites.begin() + whites.size() / 2, whites.end());
  const double white = whites[whites.size() / 2];
  const auto contrasted = [&](double black_level) {
    return white - black_level >= options_.min_contrast &&
           white - black_level >= options_.min_relative_contrast * (white + black_level);
  };
  double black = RegionQuantile(0.25);
  bool smear_only = false;  // judged only as a smear (its black from the lower decile)
  if (!contrasted(black)) {
    if (!motion || !contrasted(RegionQuantile(0.1))) return kNothing;
    black = RegionQuantile(0.1);
    smear_only = true;
  }
  const double white_enough = black + options_.white_fraction * (white - black);
  const auto ring_rays = std::count_if(ring_white_.begin(), ring_white_.end(),
                                       [&](float w) { return w >= white_enough; });
  const bool ring_whole = ring_rays >= options_.min_ring_rays_fraction * options_.ray_count;
  // Mostly ringed by white: a marker with something over part of it (or smeared).
  const auto ring_outcome = [&] {
    return 4 * ring_rays >= 3 * options_.ray_count ? Refuse(MarkerRefusal::kOccluded) : kNothing;
  };
  if (!ring_whole && (!motion || 2 * ring_rays < options_.ray_count)) return ring_outcome();

  // A faint smear's outline is traced half way to its patch's own white (the coarse pass's
  // brightest pixel around it), not to its greyed ring's.
  const double threshold = 0.5 * (black + (smear_only ? std::max(white, seed.white0) : white));
  if (std::abs(threshold - threshold0) > 0.03 * (white - black) &&
      !CastRays(grey, threshold, false))
    return kNothing;

  const PolygonFit fit = FitRegularPolygon(radii_, options_.min_edges, options_.max_edges);
  if (fit.edges == 0 || fit.harmonic < options_.min_harmonic ||
      fit.residual > options_.max_shape_residual) {
    return ring_whole ? Refuse(MarkerRefusal::kNotPolygon) : ring_outcome();
  }
  const int borders =
      FindPatchBorder(grey, white - options_.patch_drop * (white - black),
                      static_cast<float>(options_.max_patch_ratio * fit.circumradius));
  Smear smear;  // none, unless the tests need one and the finger's motion explains it
  const std::optional<MarkerRefusal> refusal = Check(fit, white_enough, borders, {});
  if (refusal || smear_only) {
    if (motion && motion->edges == fit.edges)
      smear = FitSmear(grey, black, white, fit, white_enough, borders, *motion);
    if (smear.length_px == 0.0 && smear_only) return kNothing;
    if (smear.length_px == 0.0) return ring_whole ? Refuse(*refusal) : ring_outcome();
  }

  double area = 0;
  const cv::Point2d centroid =
      WeightedCentroid(grey, black, white, smear,
                       smear.length_px > 0.0 || Smeared(grey, black, white, fit, motion), &area);
  // The paper's position test: the centre and its 8-neighbourhood are dark.
  const int cx = static_cast<int>(std::lround(centroid.x)),
            cy = static_cast<int>(std::lround(centroid.y));
  if (cx < 1 || cy < 1 || cx >= grey.cols - 1 || cy >= grey.rows - 1) return kNothing;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      if (grey.at<uint8_t>(cy + dy, cx + dx) >= threshold) return kNothing;
    }
  }

  marker.edges = fit.edges;
  marker.centroid_px = centroid;
  marker.area_px = area;
  marker.outline.clear();
  for (const cv::Point2d& p : FittedPolygon(fit)) marker.outline.emplace_back(p);
  return RefineOutcome::kMarker;
}

double MarkerRefiner::RegionQuantile(double fraction) const {
  for (int v = 0, seen = 0; v < 256; ++v) {
    seen += histogram_[v];
    if (seen >= fraction * region_count_) return v;
  }
  return 255;
}

bool MarkerRefiner::FloodRegion(const cv::Mat& grey, const MarkerSeed& seed, double threshold) {
  roi_ = seed.roi;
  const int w = roi_.width, h = roi_.height;
  const int sx = seed.seed_px.x - roi_.x, sy = seed.seed_px.y - roi_.y;
  if (sx <= 0 || sy <= 0 || sx >= w - 1 || sy >= h - 1) return false;
  if (grey.at<uint8_t>(seed.seed_px) >= threshold) return false;
  mask_.assign(static_cast<size_t>(w) * h, 0);
  histogram_.fill(0);
  const int limit = static_cast<int>(std::ceil(threshold));  // value < threshold <=> value < limit
  const double max_area =
      0.8 * options_.max_marker_px * options_.max_marker_px;  // a disc is 0.785 d^2
  // Scanline flood fill (4-connected); moments relative to the seed.
  int64_t count = 0, sum_x = 0, sum_y = 0, sum_xx = 0, sum_xy = 0, sum_yy = 0;
  int x0 = sx, x1 = sx, y0 = sy, y1 = sy;
  const auto stride = static_cast<ptrdiff_t>(grey.step[0]);
  const uint8_t* origin = grey.ptr<uint8_t>(roi_.y) + roi_.x;
  stack_.clear();
  stack_.push_back(sy * w + sx);
  while (!stack_.empty()) {
    const int index = stack_.back();
    stack_.pop_back();
    const int x = index % w, y = index / w;
    uint8_t* mask = mask_.data() + static_cast<size_t>(y) * w;
    const uint8_t* row = origin + y * stride;
    if (mask[x] != 0 || row[x] >= limit) continue;
    int left = x, right = x;
    while (left > 0 && mask[left - 1] == 0 && row[left - 1] < limit) --left;
    while (right < w - 1 && mask[right + 1] == 0 && row[right + 1] < limit) ++right;
    if (left == 0 || right == w - 1 || y == 0 || y == h - 1) return false;  // not isolated
    const int64_t dy = y - sy;
    for (int i = left; i <= right; ++i) {
      const int64_t dx = i - sx;
      mask[i] = 1;
      ++histogram_[row[i]];
      sum_x += dx;
      sum_xx += dx * dx;
      sum_xy += dx * dy;
    }
    const int64_t len = right - left + 1;
    count += len;
    sum_y += dy * len;
    sum_yy += dy * dy * len;
    if (count > max_area) return false;
    x0 = std::min(x0, left);
    x1 = std::max(x1, right);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
    for (const int ny : {y - 1, y + 1}) {
      const uint8_t* nrow = origin + ny * stride;
      const uint8_t* nmask = mask_.data() + static_cast<size_t>(ny) * w;
      bool in_run = false;
      for (int i = left; i <= right; ++i) {
        const bool open = nmask[i] == 0 && nrow[i] < limit;
        if (open && !in_run) stack_.push_back(ny * w + i);
        in_run = open;
      }
    }
  }
  region_count_ = static_cast<int>(count);
  const double n = static_cast<double>(count);
  const double r_min = 0.5 * options_.min_marker_px;
  if (n < 0.8 * r_min * r_min) return false;
  const double mx = sum_x / n, my = sum_y / n;
  const double cxx = sum_xx / n - mx * mx + 1.0 / 12.0, cyy = sum_yy / n - my * my + 1.0 / 12.0;
  const double cxy = static_cast<double>(sum_xy) / n - mx * my;
  const double det = cxx * cyy - cxy * cxy;
  const double trace = cxx + cyy;
  const double disc = std::sqrt(std::max(0.0, 0.25 * trace * trace - det));
  const double l_max = 0.5 * trace + disc, l_min = 0.5 * trace - disc;
  if (!(l_min > 0.35 * l_max)) return false;  // elongated: tilted beyond ~54 deg, or not a polygon
  centre_x_ = roi_.x + sx + mx;
  centre_y_ = roi_.y + sy + my;
  l11_ = std::sqrt(cxx);
  l21_ = cxy / l11_;
  l22_ = std::sqrt(cyy - l21_ * l21_);
  region_box_ = cv::Rect(roi_.x + x0, roi_.y + y0, x1 - x0 + 1, y1 - y0 + 1);
  step_px_ = std::clamp(std::sqrt(std::sqrt(det)) * 2.0 / 12.0, 0.5, 2.0);
  return true;
}

bool MarkerRefiner::CastRays(const cv::Mat& grey, double threshold, bool with_ring) {
  const float t = static_cast<float>(threshold);
  const float lo_x = roi_.x, lo_y = roi_.y;
  const float hi_x = roi_.x + roi_.width - 1.001f, hi_y = roi_.y + roi_.height - 1.001f;
  const float cx = static_cast<float>(centre_x_), cy = static_cast<float>(centre_y_);
  const float step = static_cast<float>(step_px_);
  auto inside = [&](float x, float y) { return x >= lo_x && y >= lo_y && x < hi_x && y < hi_y; };
  for (int k = 0; k < options_.ray_count; ++k) {
    const float vx = static_cast<float>(l11_) * ray_cos_[k];
    const float vy =
        static_cast<float>(l21_) * ray_cos_[k] + static_cast<float>(l22_) * ray_sin_[k];
    const float len = std::sqrt(vx * vx + vy * vy);
    const float dx = vx / len, dy = vy / len;
    float s_in = kRayStart * len, s_out = -1.0f;
    float v_in = 0.0f, v_out = 0.0f;
    for (float s = s_in; s <= kRayEnd * len; s += step) {
      const float x = cx + s * dx, y = cy + s * dy;
      if (!inside(x, y)) return false;
      const float v = Bilinear(grey, x, y);
      if (v >= t) {
        s_out = s;
        v_out = v;
        break;
      }
      s_in = s;
      v_in = v;
    }
    if (s_out < 0.0f) return false;              // no edge: not a closed polygon
    if (s_out == kRayStart * len) return false;  // the start is already outside
    for (int i = 0; i < 3 && s_out - s_in > 0.15f; ++i) {
      const float s = 0.5f * (s_in + s_out);
      const float v = Bilinear(grey, cx + s * dx, cy + s * dy);
      if (v >= t) {
        s_out = s;
        v_out = v;
      } else {
        s_in = s;
        v_in = v;
      }
    }
    const float s_edge = s_in + (s_out - s_in) * (t - v_in) / std::max(v_out - v_in, 1e-3f);
    radii_[k] = s_edge / len;
    if (!with_ring) continue;
    const float reach = std::max(s_edge * static_cast<float>(options_.white_ring_ratio),
                                 s_edge + static_cast<float>(options_.white_ring_min_px));
    float best = 0.0f;
    cv::Point2f best_at(cx + s_edge * dx, cy + s_edge * dy);
    for (float s = s_edge + 1.0f; s <= reach + 1e-3f; s += 1.0f) {
      const float x = cx + s * dx, y = cy + s * dy;
      if (!inside(x, y)) break;
      const float v = Bilinear(grey, x, y);
      if (v > best) {
        best = v;
        best_at = {x, y};
      }
    }
    ring_white_[k] = best;
    ring_at_[k] = best_at;
  }
  return true;
}

int MarkerRefiner::FindPatchBorder(const cv::Mat& grey, double exit_level, float reach) {
  const float lo_x = roi_.x, lo_y = roi_.y;
  const float hi_x = roi_.x + roi_.width - 1.001f, hi_y = roi_.y + roi_.height - 1.001f;
  const float cx = static_cast<float>(centre_x_), cy = static_cast<float>(centre_y_);
  const float out = static_cast<float>(exit_level);
  int borders = 0;
  for (int k = 0; k < options_.ray_count; ++k) {
    const float vx = static_cast<float>(l11_) * ray_cos_[k];
    const float vy =
        static_cast<float>(l21_) * ray_cos_[k] + static_cast<float>(l22_) * ray_sin_[k];
    const float len = std::sqrt(vx * vx + vy * vy);
    const float dx = vx / len, dy = vy / len;
    // The patch is what stays within patch_drop of white; a ray that does not get there
    // within the white ring's reach (the blurred edge) meets something else first.
    patch_radii_[k] = 0.0f;
    const float edge = radii_[k] * len;
    const float ramp = std::max(edge * static_cast<float>(options_.white_ring_ratio),
                                edge + static_cast<float>(options_.white_ring_min_px));
    bool on_patch = false;
    for (float s = edge + 1.0f; s <= reach * len; s += 1.0f) {
      const float x = cx + s * dx, y = cy + s * dy;
      if (!(x >= lo_x && y >= lo_y && x < hi_x && y < hi_y)) break;  // cut by the region: no border
      const float v = Bilinear(grey, x, y);
      if (v >= out) {
        on_patch = true;
      } else if (on_patch) {
        patch_radii_[k] = s / len;
        ++borders;
        break;
      } else if (s > ramp + 1e-3f) {
        patch_radii_[k] = -1.0f;
        break;
      }
    }
  }
  return borders;
}

cv::Point2d MarkerRefiner::WeightedCentroid(const cv::Mat& grey, double black, double white,
                                            const Smear& smear, bool smeared, double* area) {
  // White level as a plane through the white ring samples (lighting gradients). A smeared
  // marker's ring is greyed unevenly by the smear (whether or not the tests needed the smear
  // model): its slope would be the smear's, not the light's, and pull the centroid off, so
  // there the white is one level, the plane's at the centre.
  const double white_enough = black + options_.white_fraction * (white - black);
  cv::Matx33d normal = cv::Matx33d::zeros();
  cv::Vec3d rhs(0, 0, 0);
  for (int k = 0; k < options_.ray_count; ++k) {
    if (ring_white_[k] < white_enough) continue;
    const cv::Vec3d a(1.0, ring_at_[k].x - centre_x_, ring_at_[k].y - centre_y_);
    normal += a * a.t();
    rhs += a * static_cast<double>(ring_white_[k]);
  }
  cv::Vec3d plane(white, 0, 0);
  if (cv::determinant(normal) > 1e-9) cv::solve(normal, rhs, plane, cv::DECOMP_CHOLESKY);
  if (smeared) plane[1] = plane[2] = 0.0;

  // The region dilated by a few pixels, and along a smear by half its length (the smear
  // spreads the polygon's darkness that far beyond the mid-level outline).
  const int reach = static_cast<int>(std::ceil(0.5 * smear.length_px));
  const int d = options_.centroid_dilate_px + reach;
  const cv::Rect box = cv::Rect(region_box_.x - d, region_box_.y - d, region_box_.width + 2 * d,
                                region_box_.height + 2 * d) &
                       roi_;
  const cv::Mat mask(roi_.height, roi_.width, CV_8UC1, mask_.data());
  const cv::Mat sub = mask(cv::Rect(box.x - roi_.x, box.y - roi_.y, box.width, box.height));
  if (d > 0) {
    cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, {2 * d + 1, 2 * d + 1});
    if (reach > 0) {
      kernel.setTo(0);
      const cv::Point2d half = 0.5 * smear.length_px * smear.direction;
      cv::line(kernel, cv::Point2d(d, d) - half, cv::Point2d(d, d) + half, 1);
      const int r = options_.centroid_dilate_px;
      if (r > 0)
        cv::dilate(kernel, kernel,
                   cv::getStructuringElement(cv::MORPH_RECT, {2 * r + 1, 2 * r + 1}));
    }
    cv::dilate(sub, dilated_, kernel);
  } else {
    sub.copyTo(dilated_);
  }
  const double cap = 1.25 * (white - black);
  double sum_w = 0, sum_x = 0, sum_y = 0;
  for (int y = 0; y < box.height; ++y) {
    const uint8_t* m = dilated_.ptr<uint8_t>(y);
    const uint8_t* g = grey.ptr<uint8_t>(box.y + y) + box.x;
    const double py = box.y + y;
    const double row_white = plane[0] + plane[2] * (py - centre_y_);
    for (int x = 0; x < box.width; ++x) {
      if (m[x] == 0) continue;
      const double px = box.x + x;
      const double w = std::clamp(row_white + plane[1] * (px - centre_x_) - g[x], 0.0, cap);
      sum_w += w;
      sum_x += w * px;
      sum_y += w * py;
    }
  }
  *area = sum_w / (white - black);
  if (sum_w <= 0) return {centre_x_, centre_y_};
  return {sum_x / sum_w, sum_y / sum_w};
}

}  // namespace teleop::vision
