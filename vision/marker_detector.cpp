#include "vision/marker_detector.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "vision/marker_coarse.h"
#include "vision/marker_smear.h"

namespace teleop::vision {
namespace {

constexpr int kTile = 4;  // coarse pixels per side of a local-level tile

// The options of a refinement on a 2x2-mean image: the sizes in pixels halved.
MarkerDetectorOptions Halved(MarkerDetectorOptions o) {
  o.min_marker_px *= 0.5;
  o.max_marker_px *= 0.5;
  o.white_ring_min_px *= 0.5;
  o.max_outline_deviation_px *= 0.5;
  o.centroid_dilate_px = (o.centroid_dilate_px + 1) / 2;
  return o;
}

// A point of the 2x2-mean image whose (0, 0) pixel covers full pixels `origin` + {0, 1}^2, in
// full-image pixels.
cv::Point2d FromHalf(const cv::Point2d& p, cv::Point origin) {
  return {2.0 * p.x + 0.5 + origin.x, 2.0 * p.y + 0.5 + origin.y};
}

// The inverse of FromHalf.
cv::Point2d ToHalf(const cv::Point2d& p, cv::Point origin) {
  return {0.5 * (p.x - 0.5 - origin.x), 0.5 * (p.y - 0.5 - origin.y)};
}

/// The pixel of `area` (its 3x3 neighbourhoods inside `grey`) whose 3x3 sum is the darkest,
/// the first in row order on a tie.
cv::Point DarkestIn(const cv::Mat& grey, const cv::Rect& area) {
  cv::Point best = area.tl();
  int best_sum = 9 * 256;
  for (int y = area.y; y < area.y + area.height; ++y) {
    for (int x = area.x; x < area.x + area.width; ++x) {
      int sum = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        const uint8_t* row = grey.ptr<uint8_t>(y + dy);
        sum += row[x - 1] + row[x] + row[x + 1];
      }
      if (sum < best_sum) {
        best_sum = sum;
        best = {x, y};
      }
    }
  }
  return best;
}

// The pixel within 3 of `p` whose 3x3 neighbourhood is darkest (inside the border). The
// full-resolution seed, the darkest pixel, may lie a pixel or two inside the polygon's edge
// (on a shaded side): halved, its 3x3 reaches past the edge and the marker looks too pale
// (POV-Ray frames at 1920x1080: 7 of 22 large markers lost so).
cv::Point DarkestNear(const cv::Mat& grey, cv::Point p) {
  const int x0 = std::max(1, p.x - 3), x1 = std::min(grey.cols - 2, p.x + 3);
  const int y0 = std::max(1, p.y - 3), y1 = std::min(grey.rows - 2, p.y + 3);
  if (x0 > x1 || y0 > y1) return p;
  return DarkestIn(grey, cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1));
}

}  // namespace

MarkerDetector::MarkerDetector(MarkerDetectorOptions options)
    : options_(Checked(options)), refiner_(options_), half_refiner_(Halved(options_)) {}

MarkerDetectorOptions MarkerDetector::Checked(const MarkerDetectorOptions& options) {
  const auto& o = options;
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("MarkerDetectorOptions: " + what);
  };
  if (!(o.min_marker_px >= 6.0) || !(o.max_marker_px > o.min_marker_px)) {
    fail("need 6 <= min_marker_px < max_marker_px");
  }
  if (o.min_edges < 3 || o.max_edges > 8 || o.min_edges > o.max_edges)
    fail("need 3 <= min_edges <= max_edges <= 8");
  if (!(o.min_contrast > 0.0 && o.min_contrast < 255.0)) fail("min_contrast must be in (0, 255)");
  if (!(o.min_relative_contrast >= 0.0 && o.min_relative_contrast < 1.0)) {
    fail("min_relative_contrast must be in [0, 1)");
  }
  if (!(o.white_ring_ratio >= 1.0) || !(o.white_ring_min_px >= 1.0)) {
    fail("need white_ring_ratio >= 1 and white_ring_min_px >= 1");
  }
  if (!(o.white_fraction > 0.0 && o.white_fraction < 1.0)) fail("white_fraction must be in (0, 1)");
  if (!(o.min_ring_rays_fraction > 0.0 && o.min_ring_rays_fraction <= 1.0)) {
    fail("min_ring_rays_fraction must be in (0, 1]");
  }
  if (o.ray_count < 32 || o.ray_count > 256 || (o.ray_count & (o.ray_count - 1)) != 0) {
    fail("ray_count must be a power of two in [32, 256]");
  }
  if (o.centroid_dilate_px < 0 || o.centroid_dilate_px > 3)
    fail("centroid_dilate_px must be in [0, 3]");
  if (o.coarse_factor != 2 && o.coarse_factor != 4) fail("coarse_factor must be 2 or 4");
  if (!(o.min_harmonic >= 0.0) || !(o.max_shape_residual > 0.0))
    fail("need min_harmonic >= 0, max_shape_residual > 0");
  if (!(o.patch_drop > 0.0 && o.patch_drop < 1.0 - o.white_fraction)) {
    fail("patch_drop must be in (0, 1 - white_fraction)");
  }
  if (!(o.max_patch_ratio >= o.white_ring_ratio && o.max_patch_ratio <= 4.0)) {
    fail("max_patch_ratio must be in [white_ring_ratio, 4]");
  }
  if (!(o.min_patch_rays_fraction > 0.5 && o.min_patch_rays_fraction <= 1.0)) {
    fail("min_patch_rays_fraction must be in (0.5, 1]");
  }
  if (!(o.max_patch_spread > 0.0 && o.max_patch_spread < 1.0) || !(o.max_outline_deviation > 0.0) ||
      !(o.max_outline_deviation_px > 0.0)) {
    fail(
        "need 0 < max_patch_spread < 1, max_outline_deviation > 0 and max_outline_deviation_px > "
        "0");
  }
  return options;
}

MarkerList MarkerDetector::Detect(const cv::Mat& image, std::span<const MarkerMotion> motions) {
  if (image.empty() || image.depth() != CV_8U ||
      (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)) {
    throw std::invalid_argument(
        "MarkerDetector::Detect: need a non-empty 8-bit grey, BGR or BGRA image");
  }
  const cv::Mat* grey = &image;
  if (image.channels() != 1) {
    cv::cvtColor(image, grey_, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
    grey = &grey_;
  }
  MarkerList markers;
  refused_.clear();
  motions_ = motions;
  if (grey->cols < 4 * options_.coarse_factor || grey->rows < 4 * options_.coarse_factor)
    return markers;
  CoarsePass(*grey);
  blobs_.clear();
  const int max_side =
      static_cast<int>(std::ceil(options_.max_marker_px / options_.coarse_factor)) + 2;
  FindMaskBlobs(dark_, coarse_, max_side, blob_work_, blobs_);
  for (const MaskBlob& blob : blobs_) {
    MarkerDetection marker;
    const RefineOutcome outcome = Refine(*grey, blob, marker);
    if (outcome == RefineOutcome::kRefused) refused_.push_back(last_refused_);
    if (outcome != RefineOutcome::kMarker) continue;
    const bool duplicate =
        std::any_of(markers.begin(), markers.end(), [&](const MarkerDetection& m) {
          return cv::norm(m.centroid_px - marker.centroid_px) < 0.5 * std::sqrt(m.area_px);
        });
    if (!duplicate) markers.push_back(std::move(marker));
  }
  motions_ = {};
  return markers;
}

void MarkerDetector::CoarsePass(const cv::Mat& grey) {
  const int f = options_.coarse_factor;
  DecimateMean(grey, f, coarse_, work_);
  TileExtremes(coarse_, kTile, tile_max_, tile_min_, work_);
  // Local white/black: extremes over a window reaching from a big polygon's centre to
  // its patch.
  const double reach = 0.5 * options_.max_marker_px * options_.white_ring_ratio + 2.0 * f;
  const int radius = static_cast<int>(std::ceil(reach / (kTile * f)));
  // A search window's few tiles: SpreadExtremes is O(tiles) and has no set-up.
  if (tile_max_.cols <= 2 * radius + 1 && tile_max_.rows <= 2 * radius + 1) {
    SpreadExtremes(tile_max_, tile_min_, radius, work_);
  } else {
    if (kernel_.rows != 2 * radius + 1)
      kernel_ = cv::getStructuringElement(cv::MORPH_RECT, {2 * radius + 1, 2 * radius + 1});
    cv::dilate(tile_max_, tile_max_, kernel_);
    cv::erode(tile_min_, tile_min_, kernel_);
  }

  // Dark where below the local mid level, and only where the local contrast is enough
  // (coarse averaging halves a small marker's contrast).
  const int min_contrast = static_cast<int>(0.5 * options_.min_contrast);
  dark_.create(coarse_.size(), CV_8UC1);
  threshold_row_.resize(coarse_.cols);
  for (int y = 0; y < coarse_.rows; ++y) {
    if (y % kTile == 0) {
      const uint8_t* hi = tile_max_.ptr<uint8_t>(y / kTile);
      const uint8_t* lo = tile_min_.ptr<uint8_t>(y / kTile);
      for (int x = 0; x < coarse_.cols; ++x) {
        const int t = x / kTile;
        threshold_row_[x] =
            static_cast<uint8_t>(hi[t] - lo[t] >= min_contrast ? (hi[t] + lo[t] + 1) / 2 : 0);
      }
    }
    const uint8_t* __restrict in = coarse_.ptr<uint8_t>(y);
    const uint8_t* __restrict threshold = threshold_row_.data();
    uint8_t* __restrict out = dark_.ptr<uint8_t>(y);
    const int width = coarse_.cols;
    for (int x = 0; x < width; ++x) out[x] = in[x] < threshold[x] ? 1 : 0;
  }
}

RefineOutcome MarkerDetector::Refine(const cv::Mat& grey, const MaskBlob& blob,
                                     MarkerDetection& marker) {
  const int f = options_.coarse_factor;
  // Provisional white: the brightest coarse pixel just around the blob (corners skipped).
  int white0 = 0;
  for (int x = blob.x0; x <= blob.x1; ++x) {
    white0 = std::max({white0, int(coarse_.at<uint8_t>(blob.y0 - 1, x)),
                       int(coarse_.at<uint8_t>(blob.y1 + 1, x))});
  }
  for (int y = blob.y0; y <= blob.y1; ++y) {
    white0 = std::max({white0, int(coarse_.at<uint8_t>(y, blob.x0 - 1)),
                       int(coarse_.at<uint8_t>(y, blob.x1 + 1))});
  }
  // Cheap rejection of faint blobs (noise, mid-grey background) before full resolution;
  // coarse averaging halves a small marker's contrast.
  if (white0 - blob.darkest < 0.5 * options_.min_contrast) return RefineOutcome::kNothing;
  // Seed: the pixel of the darkest coarse pixel with the darkest 3x3 neighbourhood (the
  // blob does not touch the coarse border, so the neighbourhood is inside the image).
  const cv::Point seed = DarkestIn(grey, cv::Rect(blob.darkest_x * f, blob.darkest_y * f, f, f));
  MarkerSeed input;
  input.seed_px = seed;
  input.white0 = white0;
  input.motions = motions_;
  const double half = 0.5 * f * std::max(blob.x1 - blob.x0 + 1, blob.y1 - blob.y0 + 1);
  // Far enough for the patch border (max_patch_ratio radii) of a polygon a little larger
  // than its coarse blob.
  const double reach = (half + f) * options_.max_patch_ratio + options_.white_ring_min_px + 2.0;
  const cv::Point2d centre(0.5 * f * (blob.x0 + blob.x1 + 1), 0.5 * f * (blob.y0 + blob.y1 + 1));
  input.roi =
      cv::Rect(cv::Point(static_cast<int>(centre.x - reach), static_cast<int>(centre.y - reach)),
               cv::Point(static_cast<int>(centre.x + reach) + 1,
                         static_cast<int>(centre.y + reach) + 1)) &
      cv::Rect(0, 0, grey.cols, grey.rows);
  if (f * std::max(blob.x1 - blob.x0 + 1, blob.y1 - blob.y0 + 1) >= kHalveAbovePx) {
    const RefineOutcome halved = RefineHalved(grey, input, marker);
    // A smear's ramps are only a few half pixels long: a large candidate refused near a
    // moving finger gets the smear model at full resolution.
    if (halved != RefineOutcome::kRefused || !MotionNear(motions_, centre, half, 0)) return halved;
  }
  const RefineOutcome outcome = refiner_.Refine(grey, input, marker);
  if (outcome == RefineOutcome::kRefused) last_refused_ = refiner_.refused();
  return outcome;
}

RefineOutcome MarkerDetector::RefineHalved(const cv::Mat& grey, MarkerSeed seed,
                                           MarkerDetection& marker) {
  // Even-aligned, so the 2x2 blocks are the same whatever window the image was cut from
  // at even offsets.
  const cv::Point origin(seed.roi.x & ~1, seed.roi.y & ~1);
  const cv::Rect aligned(origin, cv::Point(origin.x + (seed.roi.br().x - origin.x) / 2 * 2,
                                           origin.y + (seed.roi.br().y - origin.y) / 2 * 2));
  DecimateMean(grey(aligned), 2, half_, work_);
  seed.seed_px = DarkestNear(half_, (seed.seed_px - origin) / 2);
  seed.roi = cv::Rect(0, 0, half_.cols, half_.rows);
  // The fingers' motions in the decimated region's pixels (a smear makes a blob large).
  half_motions_.assign(seed.motions.begin(), seed.motions.end());
  for (MarkerMotion& motion : half_motions_) {
    motion.at_px = ToHalf(motion.at_px, origin);
    motion.sweep_px *= 0.5;
  }
  seed.motions = half_motions_;
  const RefineOutcome outcome = half_refiner_.Refine(half_, seed, marker);
  if (outcome == RefineOutcome::kRefused) {
    last_refused_ = half_refiner_.refused();
    last_refused_.centre_px = FromHalf(last_refused_.centre_px, origin);
  }
  if (outcome != RefineOutcome::kMarker) return outcome;
  marker.centroid_px = FromHalf(marker.centroid_px, origin);
  marker.area_px *= 4.0;
  for (cv::Point2f& p : marker.outline) p = cv::Point2f(FromHalf(p, origin));
  return outcome;
}

}  // namespace teleop::vision
