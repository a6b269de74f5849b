#include "vision/windowed_detector.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace teleop::vision {

namespace {

/// The window of half-size `half` around `at` inside an image of `size` (empty when it
/// falls outside). Even corners: a large marker's 2x2-mean refinement sees the blocks the
/// full frame does.
cv::Rect WindowAround(cv::Point2d at, double half, cv::Size size) {
  const int x0 = static_cast<int>(std::floor(at.x - half)) & ~1,
            y0 = static_cast<int>(std::floor(at.y - half)) & ~1;
  return cv::Rect(cv::Point(x0, y0), cv::Point(static_cast<int>(std::ceil(at.x + half)) + 1,
                                               static_cast<int>(std::ceil(at.y + half)) + 1)) &
         cv::Rect(cv::Point(0, 0), size);
}

}  // namespace

WindowedDetector::WindowedDetector(std::vector<FingerMarker> fingers,
                                   MarkerDetectorOptions detector_options, WindowOptions options)
    : options_(options), detector_(detector_options), tracks_(std::move(fingers)) {
  if (options_.full_frame_every < 1 || !(options_.size_factor > 0.0))
    throw std::invalid_argument("WindowOptions: need full_frame_every >= 1 and size_factor > 0");
}

std::vector<cv::Rect> WindowedDetector::PredictedWindows(int64_t stamp_ns, cv::Size size) const {
  std::vector<cv::Rect> windows;
  for (size_t f = 0; f < tracks_.fingers().size(); ++f) {
    const ImageTrack& track = tracks_.track(f);
    const std::optional<cv::Point2d> at = track.Predict(stamp_ns);
    const std::optional<cv::Point2d> last = track.Predict(track.last_stamp_ns());
    // A repeat of the last stamp (the same frame again) is searched whole, as the first was.
    if (!at || !last || tracks_.size_px(f) <= 0.0 || track.last_stamp_ns() >= stamp_ns) return {};
    const double half =
        options_.size_factor * tracks_.size_px(f) + cv::norm(*at - *last) + kWindowMarginPx;
    const cv::Rect window = WindowAround(*at, half, size);
    if (window.area() > 0) windows.push_back(window);
  }
  return windows;
}

bool WindowedDetector::CutByWindow(const MarkerDetection& m, const cv::Rect& window,
                                   cv::Size image) const {
  double radius = 0.0;  // circumradius, px
  for (const cv::Point2f& p : m.outline)
    radius = std::max(radius, cv::norm(cv::Point2d(p) - m.centroid_px));
  // The refinement reads the white ring out to max(ratio * edge, edge + min) from the centre
  // (MarkerDetectorOptions::white_ring_ratio), plus a pixel of interpolation.
  const MarkerDetectorOptions& o = detector_.options();
  const double reach = std::max(o.white_ring_ratio * radius, radius + o.white_ring_min_px) + 2.0;
  const cv::Point2d c = m.centroid_px;  // window pixels
  return (window.x > 0 && c.x < reach) || (window.y > 0 && c.y < reach) ||
         (window.br().x < image.width && c.x > window.width - 1 - reach) ||
         (window.br().y < image.height && c.y > window.height - 1 - reach);
}

MarkerList WindowedDetector::Detect(const cv::Mat& image, int64_t stamp_ns,
                                    const MarkerTracks* partner) {
  windows_.clear();
  refused_.clear();
  if (options_.enabled && image.size() == last_size_ &&
      frames_since_full_ + 1 < options_.full_frame_every && tracks_.all_found()) {
    windows_ = PredictedWindows(stamp_ns, image.size());
  }
  last_size_ = image.size();
  full_frame_ = windows_.empty();
  // The fingers' tracked motions: a marker smeared along its finger's is not refused.
  std::vector<MarkerMotion> motions = tracks_.Motions(stamp_ns, partner);
  if (full_frame_) {
    frames_since_full_ = 0;
    windows_.push_back(cv::Rect(cv::Point(0, 0), image.size()));
    MarkerList markers = detector_.Detect(image, motions);
    refused_ = detector_.refused();
    return markers;
  }
  ++frames_since_full_;
  MarkerList markers;
  for (const cv::Rect& window : windows_) {
    const cv::Point2d offset(window.x, window.y);
    for (MarkerMotion& motion : motions) motion.at_px -= offset;
    MarkerList found = detector_.Detect(image(window), motions);
    for (MarkerMotion& motion : motions) motion.at_px += offset;
    // Windows may overlap (fingers close together): a marker seen in two is taken once, and
    // only from a window that holds its whole white ring (another finger's window may cut it,
    // which moves its centre).
    for (MarkerDetection& m : found) {
      if (CutByWindow(m, window, image.size())) continue;
      m.centroid_px += offset;
      const bool again = std::any_of(markers.begin(), markers.end(), [&](const MarkerDetection& o) {
        return cv::norm(o.centroid_px - m.centroid_px) < 0.5 * std::sqrt(o.area_px);
      });
      if (again) continue;
      for (cv::Point2f& p : m.outline) p += cv::Point2f(offset);
      markers.push_back(std::move(m));
    }
    for (RefusedMarker r : detector_.refused()) {
      r.centre_px += offset;
      const bool again = std::any_of(refused_.begin(), refused_.end(), [&](const RefusedMarker& o) {
        return cv::norm(o.centre_px - r.centre_px) < 2.0;
      });
      if (!again) refused_.push_back(r);
    }
  }
  return markers;
}

std::optional<MarkerMotion> WindowedDetector::StartSeenByPartner(size_t f, int64_t stamp_ns,
                                                                 const MarkerTracks& partner,
                                                                 int64_t partner_stamp_ns,
                                                                 const MarkerList& partner_markers,
                                                                 const MarkerList& markers) const {
  const int edges = tracks_.fingers()[f].edges;
  const ImageTrack& own = tracks_.track(f);
  const ImageTrack& other = partner.track(f);
  if (partner.fingers()[f].edges != edges || own.size() == 0 || other.size() == 0 ||
      own.last_stamp_ns() >= stamp_ns || other.last_stamp_ns() >= partner_stamp_ns ||
      tracks_.size_px(f) <= 0.0)
    return std::nullopt;
  if (std::any_of(markers.begin(), markers.end(),
                  [&](const MarkerDetection& m) { return m.edges == edges; }))
    return std::nullopt;
  const double period_s = 1e-9 * static_cast<double>(stamp_ns - own.last_stamp_ns());
  const std::optional<cv::Point2d> velocity = own.Velocity(stamp_ns);
  if (velocity && cv::norm(*velocity * period_s) >= kMinSweepPx) return std::nullopt;  // moving
  const cv::Point2d other_last = *other.Predict(other.last_stamp_ns());
  const MarkerDetection* seen = nullptr;
  for (const MarkerDetection& m : partner_markers) {
    if (m.edges == edges && cv::norm(m.centroid_px - other_last) <= MarkerTracks::kGatePx &&
        (!seen || cv::norm(m.centroid_px - other_last) < cv::norm(seen->centroid_px - other_last)))
      seen = &m;
  }
  if (!seen) return std::nullopt;
  const double scale =
      period_s / (1e-9 * static_cast<double>(partner_stamp_ns - other.last_stamp_ns()));
  const cv::Point2d moved = (seen->centroid_px - other_last) * scale;
  const MarkerMotion motion{edges, *own.Predict(own.last_stamp_ns()) + moved, 2.0 * moved, 1};
  if (cv::norm(motion.sweep_px) < kMinSweepPx) return std::nullopt;
  return motion;
}

void WindowedDetector::LookAgain(const cv::Mat& image, int64_t stamp_ns,
                                 const MarkerTracks& partner, int64_t partner_stamp_ns,
                                 const MarkerList& partner_markers, MarkerList& markers) {
  for (size_t f = 0; f < tracks_.fingers().size() && f < partner.fingers().size(); ++f) {
    const std::optional<MarkerMotion> motion =
        StartSeenByPartner(f, stamp_ns, partner, partner_stamp_ns, partner_markers, markers);
    if (!motion) continue;
    const double half =
        options_.size_factor * tracks_.size_px(f) + cv::norm(motion->sweep_px) + kWindowMarginPx;
    const cv::Rect window = WindowAround(motion->at_px, half, image.size());
    if (window.area() <= 0) continue;
    const cv::Point2d offset(window.x, window.y);
    MarkerMotion local = *motion;
    local.at_px -= offset;
    for (MarkerDetection& m : detector_.Detect(image(window), std::vector<MarkerMotion>{local})) {
      if (m.edges != motion->edges || CutByWindow(m, window, image.size())) continue;
      m.centroid_px += offset;
      for (cv::Point2f& p : m.outline) p += cv::Point2f(offset);
      markers.push_back(std::move(m));
      break;
    }
  }
}

void WindowedDetector::Update(int64_t stamp_ns, const MarkerList& markers) {
  tracks_.Update(stamp_ns, markers);
}

void WindowedDetector::Reset() {
  tracks_.Clear();
  frames_since_full_ = 0;
}

}  // namespace teleop::vision
