#include "vision/stereo_matcher.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <set>
#include <stdexcept>
#include <string>

namespace teleop::vision {
namespace {

cv::Matx33d Skew(const cv::Vec3d& v) { return {0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0}; }

cv::Mat CheckedMatrix(const cv::Mat& m, int rows, int cols, const char* name) {
  cv::Mat out;
  if (m.empty() || m.total() != static_cast<size_t>(rows * cols) || m.channels() != 1) {
    throw std::invalid_argument(std::string("StereoMatcher: calibration ") + name + " must be " +
                                std::to_string(rows) + "x" + std::to_string(cols));
  }
  m.reshape(1, rows).convertTo(out, CV_64F);
  return out;
}

// Residuals (normalized coordinates times focal length) of X in both cameras, and their
// Jacobian; false if X is not in front of both.
bool Residuals(const cv::Vec3d& X, const cv::Matx33d& R, const cv::Vec3d& T, const cv::Point2d& l,
               const cv::Point2d& r, double fl, double fr, cv::Vec4d* res, cv::Matx43d* jac) {
  const cv::Vec3d Y = R * X + T;
  if (X[2] <= 0 || Y[2] <= 0) return false;
  (*res)[0] = fl * (X[0] / X[2] - l.x);
  (*res)[1] = fl * (X[1] / X[2] - l.y);
  (*res)[2] = fr * (Y[0] / Y[2] - r.x);
  (*res)[3] = fr * (Y[1] / Y[2] - r.y);
  const cv::Matx23d dl(fl / X[2], 0, -fl * X[0] / (X[2] * X[2]), 0, fl / X[2],
                       -fl * X[1] / (X[2] * X[2]));
  const cv::Matx23d dr = cv::Matx23d(fr / Y[2], 0, -fr * Y[0] / (Y[2] * Y[2]), 0, fr / Y[2],
                                     -fr * Y[1] / (Y[2] * Y[2])) *
                         R;
  for (int j = 0; j < 3; ++j) {
    (*jac)(0, j) = dl(0, j);
    (*jac)(1, j) = dl(1, j);
    (*jac)(2, j) = dr(0, j);
    (*jac)(3, j) = dr(1, j);
  }
  return true;
}

}  // namespace

cv::Matx33d FundamentalFromRig(const cv::Matx33d& M1, const cv::Matx33d& M2, const cv::Matx33d& R,
                               const cv::Vec3d& T) {
  return M2.inv().t() * Skew(T) * R * M1.inv();
}

double EpipolarDistancePx(const cv::Matx33d& F, const cv::Point2d& left_px,
                          const cv::Point2d& right_px) {
  const cv::Vec3d x1(left_px.x, left_px.y, 1.0), x2(right_px.x, right_px.y, 1.0);
  const cv::Vec3d line2 = F * x1, line1 = F.t() * x2;
  const double algebraic = std::abs(x2.dot(line2));
  const double n2 = std::hypot(line2[0], line2[1]), n1 = std::hypot(line1[0], line1[1]);
  if (n1 <= 0 || n2 <= 0) return std::numeric_limits<double>::infinity();
  return 0.5 * (algebraic / n2 + algebraic / n1);
}

bool TriangulatePoint(const cv::Matx33d& R, const cv::Vec3d& T, const cv::Point2d& left_normalized,
                      const cv::Point2d& right_normalized, double focal_left, double focal_right,
                      cv::Vec3d* point_left_m) {
  const cv::Matx34d P1(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0);
  const cv::Matx34d P2(R(0, 0), R(0, 1), R(0, 2), T[0], R(1, 0), R(1, 1), R(1, 2), T[1], R(2, 0),
                       R(2, 1), R(2, 2), T[2]);
  cv::Matx44d A;
  for (int j = 0; j < 4; ++j) {
    A(0, j) = left_normalized.x * P1(2, j) - P1(0, j);
    A(1, j) = left_normalized.y * P1(2, j) - P1(1, j);
    A(2, j) = right_normalized.x * P2(2, j) - P2(0, j);
    A(3, j) = right_normalized.y * P2(2, j) - P2(1, j);
  }
  cv::Matx41d h;
  cv::SVD::solveZ(A, h);
  if (!(std::abs(h(3)) > 1e-12)) return false;
  cv::Vec3d X(h(0) / h(3), h(1) / h(3), h(2) / h(3));
  for (int iteration = 0; iteration < 3; ++iteration) {
    cv::Vec4d res;
    cv::Matx43d jac;
    if (!Residuals(X, R, T, left_normalized, right_normalized, focal_left, focal_right, &res, &jac))
      return false;
    cv::Vec3d step;
    if (!cv::solve(jac.t() * jac, jac.t() * res, step, cv::DECOMP_CHOLESKY)) return false;
    X -= step;
  }
  cv::Vec4d res;
  cv::Matx43d jac;
  if (!Residuals(X, R, T, left_normalized, right_normalized, focal_left, focal_right, &res, &jac))
    return false;
  *point_left_m = X;
  return true;
}

StereoMatcher::StereoMatcher(const StereoCalibration& calibration,
                             std::vector<FingerMarker> fingers, MatcherOptions options)
    : fingers_(std::move(fingers)), options_(options) {
  M1_ = CheckedMatrix(calibration.M1, 3, 3, "M1");
  M2_ = CheckedMatrix(calibration.M2, 3, 3, "M2");
  const cv::Mat R = CheckedMatrix(calibration.R, 3, 3, "R");
  const cv::Mat T = CheckedMatrix(calibration.T, 3, 1, "T");
  if (!calibration.D1.empty()) calibration.D1.convertTo(D1_, CV_64F);
  if (!calibration.D2.empty()) calibration.D2.convertTo(D2_, CV_64F);
  K1_ = cv::Matx33d(M1_);
  K2_ = cv::Matx33d(M2_);
  R_ = cv::Matx33d(R);
  T_ = cv::Vec3d(T.at<double>(0), T.at<double>(1), T.at<double>(2));
  if (!(K1_(0, 0) > 0 && K1_(1, 1) > 0 && K2_(0, 0) > 0 && K2_(1, 1) > 0)) {
    throw std::invalid_argument("StereoMatcher: calibration focal lengths must be positive");
  }
  F_ = FundamentalFromRig(K1_, K2_, R_, T_);
  CheckFingerTable(fingers_);
  if (!(options_.max_epipolar_px > 0) || !(options_.min_depth_m >= 0) ||
      !(options_.max_depth_m > options_.min_depth_m)) {
    throw std::invalid_argument(
        "MatcherOptions: need max_epipolar_px > 0 and 0 <= min_depth_m < max_depth_m");
  }
}

std::vector<cv::Point2d> StereoMatcher::Normalized(const MarkerList& markers, const cv::Mat& M,
                                                   const cv::Mat& D) const {
  std::vector<cv::Point2d> points, out;
  if (markers.empty()) return out;
  for (const MarkerDetection& m : markers) points.push_back(m.centroid_px);
  cv::undistortPoints(points, out, M, D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 1e-12));
  return out;
}

std::vector<FingertipObservation> StereoMatcher::Match(const MarkerList& left,
                                                       const MarkerList& right) const {
  const std::vector<cv::Point2d> ln = Normalized(left, M1_, D1_), rn = Normalized(right, M2_, D2_);
  auto to_px = [](const cv::Matx33d& K, const cv::Point2d& n) {
    return cv::Point2d(K(0, 0) * n.x + K(0, 1) * n.y + K(0, 2), K(1, 1) * n.y + K(1, 2));
  };
  std::vector<FingertipObservation> observations;
  observations.reserve(fingers_.size());
  for (const FingerMarker& finger : fingers_) {
    FingertipObservation obs;
    obs.finger = finger.finger;
    obs.edges = finger.edges;
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < left.size(); ++i) {
      if (left[i].edges != finger.edges) continue;
      for (size_t j = 0; j < right.size(); ++j) {
        if (right[j].edges != finger.edges) continue;
        const double epipolar = EpipolarDistancePx(F_, to_px(K1_, ln[i]), to_px(K2_, rn[j]));
        if (!(epipolar <= options_.max_epipolar_px) || epipolar >= best) continue;
        cv::Vec3d X;
        if (!TriangulatePoint(R_, T_, ln[i], rn[j], K1_(0, 0), K2_(0, 0), &X)) continue;
        if (X[2] < options_.min_depth_m || X[2] > options_.max_depth_m) continue;
        best = epipolar;
        obs.detected = true;
        obs.position_m = {X[0], X[1], X[2]};
        obs.left_px = {left[i].centroid_px.x, left[i].centroid_px.y};
        obs.right_px = {right[j].centroid_px.x, right[j].centroid_px.y};
        obs.epipolar_px = epipolar;
      }
    }
    observations.push_back(obs);
  }
  return observations;
}

void CheckFingerTable(const std::vector<FingerMarker>& fingers) {
  std::set<std::string> names;
  std::set<int> edges;
  for (const FingerMarker& f : fingers) {
    if (f.finger.empty() || !names.insert(f.finger).second) {
      throw std::invalid_argument("finger table: finger names must be non-empty and distinct ('" +
                                  f.finger + "')");
    }
    if (f.edges < 3 || f.edges > 8 || !edges.insert(f.edges).second) {
      throw std::invalid_argument("finger table: finger '" + f.finger + "' has marker_edges " +
                                  std::to_string(f.edges) +
                                  "; each finger needs its own edge count in 3..8");
    }
  }
}

StereoTracker::StereoTracker(std::vector<FingerMarker> fingers,
                             MarkerDetectorOptions detector_options)
    : fingers_(std::move(fingers)),
      left_search_(fingers_, detector_options),
      right_search_(fingers_, detector_options) {
  CheckFingerTable(fingers_);
}

StereoTracker::StereoTracker(const StereoCalibration& calibration,
                             std::vector<FingerMarker> fingers,
                             MarkerDetectorOptions detector_options, MatcherOptions matcher_options)
    : StereoTracker(std::move(fingers), detector_options) {
  SetCalibration(calibration, matcher_options);
}

void StereoTracker::SetCalibration(const StereoCalibration& calibration,
                                   MatcherOptions matcher_options) {
  matcher_ = StereoMatcher(calibration, fingers_,
                           matcher_options);  // built first: a throw changes nothing
  image_size_ = calibration.image_size;
}

StereoResult StereoTracker::Undetected(StereoStatus status, std::string reason) const {
  StereoResult result;
  result.status = status;
  result.reason = std::move(reason);
  for (const FingerMarker& f : fingers_) result.fingertips.push_back({f.finger, f.edges});
  return result;
}

std::optional<StereoResult> StereoTracker::Refusal(const cv::Mat& left,
                                                   const cv::Mat& right) const {
  if (left.empty() || right.empty() || left.size() != right.size()) {
    return Undetected(StereoStatus::kBadImages,
                      "left and right images must be non-empty and of the same size");
  }
  for (const cv::Mat* image : {&left, &right}) {
    const int channels = image->channels();
    if (image->depth() != CV_8U || (channels != 1 && channels != 3 && channels != 4)) {
      return Undetected(StereoStatus::kBadImages, "images must be 8-bit grey, BGR or BGRA");
    }
  }
  if (matcher_ && !image_size_.empty() && left.size() != image_size_) {
    return Undetected(StereoStatus::kWrongSize,
                      "images are " + std::to_string(left.cols) + "x" + std::to_string(left.rows) +
                          " but the calibration is for " + std::to_string(image_size_.width) + "x" +
                          std::to_string(image_size_.height));
  }
  return std::nullopt;
}

void StereoTracker::MatchInto(StereoResult& result, const MarkerList& left,
                              const MarkerList& right) const {
  if (!matcher_) return;
  const auto t0 = std::chrono::steady_clock::now();
  result.fingertips = matcher_->Match(left, right);
  result.match_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

StereoResult StereoTracker::Process(const cv::Mat& left, const cv::Mat& right) {
  using Clock = std::chrono::steady_clock;
  if (std::optional<StereoResult> refused = Refusal(left, right)) return std::move(*refused);
  const auto t0 = Clock::now();
  MarkerList left_markers = left_search_.detector().Detect(left);
  MarkerList right_markers = right_search_.detector().Detect(right);
  const auto t1 = Clock::now();
  StereoResult result = matcher_
                            ? StereoResult{}
                            : Undetected(StereoStatus::kNotCalibrated,
                                         "no calibration: markers are detected, not triangulated");
  result.left_markers = std::move(left_markers);
  result.right_markers = std::move(right_markers);
  result.left_refused = left_search_.detector().refused();
  result.right_refused = right_search_.detector().refused();
  result.detect_us = std::chrono::duration<double, std::micro>(t1 - t0).count();
  MatchInto(result, result.left_markers, result.right_markers);
  return result;
}

StereoResult StereoTracker::Process(const StereoFrame& frame) {
  using Clock = std::chrono::steady_clock;
  if (std::optional<StereoResult> refused = Refusal(frame.left, frame.right))
    return std::move(*refused);
  const int64_t left_ns = frame.LeftStampNs(), right_ns = frame.RightStampNs();
  const auto t0 = Clock::now();
  MarkerList left_markers = left_search_.Detect(frame.left, left_ns, &right_search_.tracks());
  MarkerList right_markers = right_search_.Detect(frame.right, right_ns, &left_search_.tracks());
  // A stroke's first frame: a finger one camera found, smeared, where the other's track was
  // still (WindowedDetector::LookAgain).
  left_search_.LookAgain(frame.left, left_ns, right_search_.tracks(), right_ns, right_markers,
                         left_markers);
  right_search_.LookAgain(frame.right, right_ns, left_search_.tracks(), left_ns, left_markers,
                          right_markers);
  const auto t1 = Clock::now();
  StereoResult result = matcher_
                            ? StereoResult{}
                            : Undetected(StereoStatus::kNotCalibrated,
                                         "no calibration: markers are detected, not triangulated");
  result.left_markers = std::move(left_markers);
  result.right_markers = std::move(right_markers);
  result.left_refused = left_search_.refused();
  result.right_refused = right_search_.refused();
  result.detect_us = std::chrono::duration<double, std::micro>(t1 - t0).count();
  if (frame.skew_ns == 0 || !matcher_) {
    MatchInto(result, result.left_markers, result.right_markers);
  } else {
    // Carry the earlier image's markers along their tracks to the later image's stamp.
    const bool left_earlier = frame.skew_ns > 0;
    const MarkerTracks& tracks = (left_earlier ? left_search_ : right_search_).tracks();
    MarkerList carried = left_earlier ? result.left_markers : result.right_markers;
    const int64_t from_ns = left_earlier ? left_ns : right_ns;
    for (MarkerDetection& m : carried) {
      if (const ImageTrack* track = tracks.TrackOfEdges(m.edges))
        m.centroid_px = track->Extrapolate(from_ns, m.centroid_px, frame.stamp_ns);
    }
    MatchInto(result, left_earlier ? carried : result.left_markers,
              left_earlier ? result.right_markers : carried);
  }
  left_search_.Update(left_ns, result.left_markers);
  right_search_.Update(right_ns, result.right_markers);
  return result;
}

void StereoTracker::ResetTracks() {
  left_search_.Reset();
  right_search_.Reset();
}

void StereoTracker::SetWindowOptions(const WindowOptions& options) {
  WindowedDetector left(fingers_, left_search_.detector().options(), options);
  WindowedDetector right(fingers_, right_search_.detector().options(), options);
  left_search_ = std::move(left);
  right_search_ = std::move(right);
}

}  // namespace teleop::vision
