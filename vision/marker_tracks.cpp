#include "vision/marker_tracks.h"

#include <cmath>
#include <cstdlib>
#include <limits>

namespace teleop::vision {
namespace {

/// The Lagrange polynomial through (t[i], p[i]), i < n, at `at` (times in seconds
/// relative to one another, so the arithmetic stays well conditioned).
cv::Point2d Lagrange(const double* t, const cv::Point2d* p, int n, double at) {
  cv::Point2d out(0, 0);
  for (int i = 0; i < n; ++i) {
    double weight = 1.0;
    for (int j = 0; j < n; ++j) {
      if (j != i) weight *= (at - t[j]) / (t[i] - t[j]);
    }
    out += weight * p[i];
  }
  return out;
}

/// The slope of that polynomial at `at` (per second): the sum over i of p[i] times the
/// derivative of its basis polynomial, by the product rule.
cv::Point2d LagrangeSlope(const double* t, const cv::Point2d* p, int n, double at) {
  cv::Point2d out(0, 0);
  for (int i = 0; i < n; ++i) {
    double slope = 0.0;
    for (int m = 0; m < n; ++m) {
      if (m == i) continue;
      double term = 1.0 / (t[i] - t[m]);
      for (int j = 0; j < n; ++j) {
        if (j != i && j != m) term *= (at - t[j]) / (t[i] - t[j]);
      }
      slope += term;
    }
    out += slope * p[i];
  }
  return out;
}

/// A finger's motion in a camera that lost it (`own`) as the other camera (`other`) saw it
/// since (MarkerTracks::Motions); nullopt when the other has not seen it later.
std::optional<MarkerMotion> CarriedMotion(const ImageTrack& own, const ImageTrack& other, int edges,
                                          int64_t stamp_ns) {
  // Only when the partner saw the finger after this camera last did (a loss here).
  if (other.size() < 2 || other.last_stamp_ns() <= own.last_stamp_ns() ||
      other.last_stamp_ns() >= stamp_ns)
    return std::nullopt;
  const int64_t period_ns = stamp_ns - other.last_stamp_ns();
  // The partner's sample of this camera's last frame (a skew apart, under half a period).
  const std::optional<cv::Point2d> then = other.SampleNear(own.last_stamp_ns(), period_ns / 2);
  const std::optional<cv::Point2d> now = other.Predict(stamp_ns);
  const std::optional<cv::Point2d> velocity = other.Velocity(stamp_ns);
  const std::optional<cv::Point2d> last = own.Predict(own.last_stamp_ns());
  if (!then || !now || !velocity || !last) return std::nullopt;
  const std::optional<cv::Point2d> before = other.Velocity(other.last_stamp_ns());
  return MarkerMotion{edges, *last + (*now - *then), *velocity * (1e-9 * period_ns),
                      before ? FaintEnd(cv::norm(*before), cv::norm(*velocity)) : 0};
}

/// Fingers closing on one another within reach of a contact (a pinch closing: their markers
/// nearer than twice their sizes added, each moving toward the other) stop when they touch,
/// within the exposure: their smears fade behind them (MarkerMotion::faint_end -1).
void MarkClosing(std::vector<MarkerMotion>& motions, const std::vector<double>& sizes) {
  for (size_t i = 0; i < motions.size(); ++i) {
    for (size_t j = 0; j < motions.size(); ++j) {
      if (i == j || motions[i].faint_end != 0) continue;
      const cv::Point2d gap = motions[j].at_px - motions[i].at_px;
      const double distance = cv::norm(gap);
      const double closing =
          distance > 0.0 ? (motions[i].sweep_px - motions[j].sweep_px).dot(gap) / distance : 0.0;
      if (distance > 0.0 && distance < 2.0 * (sizes[i] + sizes[j]) && closing >= kMinSweepPx &&
          motions[i].sweep_px.dot(gap) > 0.0)
        motions[i].faint_end = -1;
    }
  }
}

}  // namespace

void ImageTrack::Add(int64_t stamp_ns, const cv::Point2d& px) {
  if (count_ > 0 && stamp_ns <= stamps_ns_[0]) count_ = 0;
  for (int i = 2; i > 0; --i) {
    stamps_ns_[i] = stamps_ns_[i - 1];
    px_[i] = px_[i - 1];
  }
  stamps_ns_[0] = stamp_ns;
  px_[0] = px;
  count_ = std::min(count_ + 1, 3);
}

int ImageTrack::RecentSamples(int64_t stamp_ns, double* t, cv::Point2d* p) const {
  if (count_ == 0 || stamp_ns < stamps_ns_[0]) return 0;  // none, or another clock
  int n = 0;
  for (int i = 0; i < count_; ++i) {
    if (stamp_ns - stamps_ns_[i] > kMaxAgeNs) break;
    t[n] = 1e-9 * static_cast<double>(stamps_ns_[i] - stamps_ns_[0]);
    p[n++] = px_[i];
  }
  return n;
}

std::optional<cv::Point2d> ImageTrack::Predict(int64_t stamp_ns) const {
  double t[3];
  cv::Point2d p[3];
  const int n = RecentSamples(stamp_ns, t, p);
  if (n == 0) return std::nullopt;
  return Lagrange(t, p, n, 1e-9 * static_cast<double>(stamp_ns - stamps_ns_[0]));
}

std::optional<cv::Point2d> ImageTrack::Velocity(int64_t stamp_ns) const {
  double t[3];
  cv::Point2d p[3];
  const int n = RecentSamples(stamp_ns, t, p);
  if (n < 2) return std::nullopt;
  return LagrangeSlope(t, p, n, 1e-9 * static_cast<double>(stamp_ns - stamps_ns_[0]));
}

std::optional<cv::Point2d> ImageTrack::SampleNear(int64_t stamp_ns, int64_t within_ns) const {
  std::optional<cv::Point2d> best;
  int64_t best_gap = within_ns;
  for (int i = 0; i < count_; ++i) {
    const int64_t gap = std::abs(stamps_ns_[i] - stamp_ns);
    if (gap <= best_gap) {
      best_gap = gap;
      best = px_[i];
    }
  }
  return best;
}

cv::Point2d ImageTrack::Extrapolate(int64_t stamp_ns, const cv::Point2d& px,
                                    int64_t target_ns) const {
  double t[3] = {0.0, 0.0, 0.0};
  cv::Point2d p[3] = {px, {}, {}};
  int n = 1;
  for (int i = 0; i < count_ && n < 3; ++i) {
    if (stamps_ns_[i] >= stamp_ns) continue;  // the new measurement itself, or out of order
    if (stamp_ns - stamps_ns_[i] > kMaxAgeNs) break;
    t[n] = 1e-9 * static_cast<double>(stamps_ns_[i] - stamp_ns);
    p[n++] = px_[i];
  }
  return Lagrange(t, p, n, 1e-9 * static_cast<double>(target_ns - stamp_ns));
}

MarkerTracks::MarkerTracks(std::vector<FingerMarker> fingers)
    : fingers_(std::move(fingers)), tracks_(fingers_.size()), sizes_px_(fingers_.size(), 0.0) {}

void MarkerTracks::Update(int64_t stamp_ns, const MarkerList& markers) {
  all_found_ = true;
  for (size_t f = 0; f < fingers_.size(); ++f) {
    // Stamps that go back (a source that starts again) start the track again.
    if (tracks_[f].size() > 0 && tracks_[f].last_stamp_ns() >= stamp_ns) tracks_[f].Clear();
    const std::optional<cv::Point2d> predicted = tracks_[f].Predict(stamp_ns);
    const MarkerDetection* best = nullptr;
    double best_distance = std::numeric_limits<double>::infinity();
    int candidates = 0;
    for (const MarkerDetection& m : markers) {
      if (m.edges != fingers_[f].edges) continue;
      ++candidates;
      const double distance = predicted ? cv::norm(m.centroid_px - *predicted) : 0.0;
      if (distance < best_distance && (!predicted || distance <= kGatePx)) {
        best_distance = distance;
        best = &m;
      }
    }
    if (best && (predicted || candidates == 1)) {
      tracks_[f].Add(stamp_ns, best->centroid_px);
      sizes_px_[f] = std::sqrt(best->area_px);
    } else {
      all_found_ = false;
    }
  }
}

std::vector<MarkerMotion> MarkerTracks::Motions(int64_t stamp_ns,
                                                const MarkerTracks* partner) const {
  std::vector<MarkerMotion> motions;
  std::vector<double> sizes;  // of motions[i]'s marker, px
  for (size_t f = 0; f < fingers_.size(); ++f) {
    const ImageTrack& track = tracks_[f];
    if (track.size() == 0 || track.last_stamp_ns() >= stamp_ns) continue;
    if (partner && f < partner->tracks_.size() && partner->fingers_[f].edges == fingers_[f].edges) {
      if (std::optional<MarkerMotion> carried =
              CarriedMotion(track, partner->tracks_[f], fingers_[f].edges, stamp_ns)) {
        motions.push_back(*carried);
        sizes.push_back(sizes_px_[f]);
        continue;
      }
    }
    const std::optional<cv::Point2d> at = track.Predict(stamp_ns);
    const std::optional<cv::Point2d> velocity = track.Velocity(stamp_ns);
    if (!at || !velocity) continue;
    const double period_s = 1e-9 * static_cast<double>(stamp_ns - track.last_stamp_ns());
    const std::optional<cv::Point2d> before = track.Velocity(track.last_stamp_ns());
    motions.push_back({fingers_[f].edges, *at, *velocity * period_s,
                       before ? FaintEnd(cv::norm(*before), cv::norm(*velocity)) : 0});
    sizes.push_back(sizes_px_[f]);
  }
  MarkClosing(motions, sizes);
  return motions;
}

const ImageTrack* MarkerTracks::TrackOfEdges(int edges) const {
  for (size_t f = 0; f < fingers_.size(); ++f) {
    if (fingers_[f].edges == edges) return &tracks_[f];
  }
  return nullptr;
}

void MarkerTracks::Clear() {
  for (ImageTrack& track : tracks_) track.Clear();
  all_found_ = false;
}

}  // namespace teleop::vision
