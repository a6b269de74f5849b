#include "vision/calibration.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace teleop::vision {

namespace {

void CheckBoard(cv::Size board, double square_size_m) {
  if (board.width < 2 || board.height < 2)
    throw std::invalid_argument("board must have at least 2x2 inner corners, got " +
                                std::to_string(board.width) + "x" + std::to_string(board.height));
  if (!std::isfinite(square_size_m) || square_size_m <= 0.0)
    throw std::invalid_argument("board square size must be positive, got " +
                                std::to_string(square_size_m));
}

/// 8-bit grey view of an 8-bit grey/BGR/BGRA image; empty if the image is unusable.
cv::Mat ToGrey(const cv::Mat& image) {
  if (image.empty() || image.depth() != CV_8U) return {};
  if (image.channels() == 1) return image;
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  return grey;
}

/// Smallest distance between neighbouring corners of a row-major grid, px.
double MinCornerSpacing(const std::vector<cv::Point2f>& corners, cv::Size board) {
  double best = 1e9;
  for (int r = 0; r < board.height; ++r) {
    for (int c = 0; c < board.width; ++c) {
      const cv::Point2f p = corners[r * board.width + c];
      if (c + 1 < board.width)
        best = std::min(best, cv::norm(p - corners[r * board.width + c + 1]));
      if (r + 1 < board.height)
        best = std::min(best, cv::norm(p - corners[(r + 1) * board.width + c]));
    }
  }
  return best;
}

/// ROS camera_calibration's per-board parameters: x, y, size, skew, each 0..1.
cv::Vec4d BoardParameters(const BoardObservation& obs) {
  const std::vector<cv::Point2f>& pts = obs.corners;
  const int cols = obs.board.width;
  const cv::Point2d up_left = pts.front(), up_right = pts[cols - 1];
  const cv::Point2d down_right = pts.back(), down_left = pts[pts.size() - cols];
  const cv::Point2d a = up_right - up_left, b = down_right - up_right, c = down_left - down_right;
  const cv::Point2d p = b + c, q = a + b;
  const double area = std::abs(p.x * q.y - p.y * q.x) / 2.0;
  const double border = std::sqrt(area);
  cv::Point2d mean(0, 0);
  for (const cv::Point2f& pt : pts) mean += cv::Point2d(pt);
  mean *= 1.0 / static_cast<double>(pts.size());
  const double w = obs.image_size.width, h = obs.image_size.height;
  const double px = std::clamp((mean.x - border / 2) / std::max(1.0, w - border), 0.0, 1.0);
  const double py = std::clamp((mean.y - border / 2) / std::max(1.0, h - border), 0.0, 1.0);
  const double size = std::sqrt(area / (w * h));
  const cv::Point2d ab = up_left - up_right, cb = down_right - up_right;
  const double angle = std::acos(std::clamp(ab.dot(cb) / (cv::norm(ab) * cv::norm(cb)), -1.0, 1.0));
  const double skew = std::min(1.0, 2.0 * std::abs(CV_PI / 2.0 - angle));
  return {px, py, size, skew};
}

std::string PairReason(PairStatus status) {
  switch (status) {
    case PairStatus::kAdded:
      return "";
    case PairStatus::kUnreadable:
      return "unreadable image";
    case PairStatus::kSizesDiffer:
      return "left and right image sizes differ";
    case PairStatus::kSizeChanged:
      return "image size differs from the earlier pairs";
    case PairStatus::kNotFoundLeft:
      return "board not found in the left image";
    case PairStatus::kNotFoundRight:
      return "board not found in the right image";
    case PairStatus::kNotFoundBoth:
      return "board not found in either image";
  }
  return "unknown";
}

PairResult Result(PairStatus status) { return {status, PairReason(status)}; }

std::string SizeText(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

}  // namespace

std::optional<BoardObservation> DetectBoard(const cv::Mat& image, cv::Size board, bool fast_check) {
  CheckBoard(board, 1.0);
  const cv::Mat grey = ToGrey(image);
  if (grey.empty()) return std::nullopt;
  int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
  if (fast_check) flags |= cv::CALIB_CB_FAST_CHECK;
  BoardObservation obs{board, grey.size(), {}};
  if (!cv::findChessboardCorners(grey, board, obs.corners, flags)) return std::nullopt;
  if (obs.corners.size() != static_cast<size_t>(board.area())) return std::nullopt;
  // Half-window of a third of the corner spacing (at most 11 px, the sample's size): a
  // window reaching the neighbouring corners (ROS: half the spacing) biases the fit. On
  // the opencv-doc pairs this gives stereo RMS 0.19 px against 0.44 px with 11 px.
  const double spacing = MinCornerSpacing(obs.corners, board);
  const int radius = std::clamp(static_cast<int>(std::lround(spacing / 3.0)), 2, 11);
  cv::cornerSubPix(grey, obs.corners, cv::Size(radius, radius), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01));
  return obs;
}

std::vector<cv::Point3f> BoardPoints(cv::Size board, double square_size) {
  CheckBoard(board, square_size);
  std::vector<cv::Point3f> points;
  points.reserve(board.area());
  for (int r = 0; r < board.height; ++r)
    for (int c = 0; c < board.width; ++c)
      points.emplace_back(static_cast<float>(c * square_size), static_cast<float>(r * square_size),
                          0.0f);
  return points;
}

StereoCalibrator::StereoCalibrator(cv::Size board, double square_size_m, bool fast_check)
    : board_(board), square_size_m_(square_size_m), fast_check_(fast_check) {
  CheckBoard(board, square_size_m);
}

PairResult StereoCalibrator::AddPair(const cv::Mat& left, const cv::Mat& right) {
  if (ToGrey(left).empty() || ToGrey(right).empty()) return Result(PairStatus::kUnreadable);
  if (left.size() != right.size()) return Result(PairStatus::kSizesDiffer);
  if (!pairs_.empty() && left.size() != pairs_.front().left.image_size) {
    PairResult result = Result(PairStatus::kSizeChanged);
    result.reason +=
        " (" + SizeText(left.size()) + " vs " + SizeText(pairs_.front().left.image_size) + ")";
    return result;
  }
  std::optional<BoardObservation> l = DetectBoard(left, board_, fast_check_);
  std::optional<BoardObservation> r = DetectBoard(right, board_, fast_check_);
  if (!l && !r) return Result(PairStatus::kNotFoundBoth);
  if (!l) return Result(PairStatus::kNotFoundLeft);
  if (!r) return Result(PairStatus::kNotFoundRight);
  // findChessboardCorners may number a board from either end; make both images agree.
  const cv::Point2f dl = l->corners.back() - l->corners.front();
  const cv::Point2f dr = r->corners.back() - r->corners.front();
  if (dl.dot(dr) < 0.0f) std::reverse(r->corners.begin(), r->corners.end());
  pairs_.push_back({std::move(*l), std::move(*r)});
  return Result(PairStatus::kAdded);
}

CalibrationCoverage StereoCalibrator::Coverage() const {
  CalibrationCoverage coverage;
  if (pairs_.empty()) return coverage;
  cv::Vec4d lo = BoardParameters(pairs_.front().left), hi = lo;
  for (const BoardPair& pair : pairs_) {
    const cv::Vec4d p = BoardParameters(pair.left);
    for (int i = 0; i < 4; ++i) {
      lo[i] = std::min(lo[i], p[i]);
      hi[i] = std::max(hi[i], p[i]);
    }
  }
  lo[2] = lo[3] = 0.0;  // as ROS: small boards and no skew are not rewarded
  const cv::Vec4d ranges(0.7, 0.7, 0.4, 0.5);
  double progress[4];
  for (int i = 0; i < 4; ++i) progress[i] = std::min((hi[i] - lo[i]) / ranges[i], 1.0);
  coverage = {progress[0], progress[1], progress[2], progress[3], false};
  coverage.good_enough =
      pairs_.size() >= 40 || std::all_of(progress, progress + 4, [](double v) { return v >= 1.0; });
  return coverage;
}

namespace {

/// Stereo solve with the given flags from intrinsics guesses (updated in place).
double StereoSolve(const std::vector<std::vector<cv::Point3f>>& object,
                   const std::vector<std::vector<cv::Point2f>>& left,
                   const std::vector<std::vector<cv::Point2f>>& right, cv::Size size, int flags,
                   StereoCalibration& c) {
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-6);
  return cv::stereoCalibrate(object, left, right, c.M1, c.D1, c.M2, c.D2, size, c.R, c.T, c.E, c.F,
                             flags | cv::CALIB_USE_LU, criteria);
}

/// The stereo solve from fitted intrinsics: fixed, and refined with the chosen model
/// (the rig's, so both cameras share it); the lower RMS wins.
StereoCalibration SolveRig(const std::vector<std::vector<cv::Point3f>>& object,
                           const std::vector<std::vector<cv::Point2f>>& left,
                           const std::vector<std::vector<cv::Point2f>>& right, cv::Size size,
                           const IntrinsicsFit& left_fit, const IntrinsicsFit& right_fit) {
  StereoCalibration fixed;
  fixed.M1 = left_fit.camera_matrix.clone();
  fixed.D1 = left_fit.distortion.clone();
  fixed.M2 = right_fit.camera_matrix.clone();
  fixed.D2 = right_fit.distortion.clone();
  StereoCalibration refined = fixed;
  for (cv::Mat* m : {&refined.M1, &refined.D1, &refined.M2, &refined.D2}) *m = m->clone();
  fixed.rms = StereoSolve(object, left, right, size, cv::CALIB_FIX_INTRINSIC, fixed);
  if (left_fit.model != right_fit.model) return fixed;
  refined.rms =
      StereoSolve(object, left, right, size,
                  cv::CALIB_USE_INTRINSIC_GUESS | DistortionModelFlags(left_fit.model), refined);
  return std::isfinite(refined.rms) && refined.rms < fixed.rms ? refined : fixed;
}

/// Groups of the grouped jackknife of the predicted error, and the fewest pairs it runs on.
constexpr int kJackknifeGroups = 5, kMinJackknifePairs = 10;

/// The rig solved again without each of kJackknifeGroups interleaved groups of the views,
/// each from `c` with its intrinsics refined under `model_flags`: the jackknife's
/// solutions, empty when one fails.
std::vector<StereoCalibration> SolveWithoutGroups(
    const std::vector<std::vector<cv::Point3f>>& object,
    const std::vector<std::vector<cv::Point2f>>& left,
    const std::vector<std::vector<cv::Point2f>>& right, cv::Size size, const StereoCalibration& c,
    int model_flags) {
  std::vector<StereoCalibration> solutions;
  for (int g = 0; g < kJackknifeGroups; ++g) {
    std::vector<std::vector<cv::Point3f>> o;
    std::vector<std::vector<cv::Point2f>> l, r;
    for (size_t i = 0; i < left.size(); ++i) {
      if (static_cast<int>(i % kJackknifeGroups) == g) continue;
      o.push_back(object[i]);
      l.push_back(left[i]);
      r.push_back(right[i]);
    }
    StereoCalibration s = c;
    // Every matrix the solve writes (E and F too) its own: `c` shares their data.
    for (cv::Mat* m : {&s.M1, &s.D1, &s.M2, &s.D2, &s.R, &s.T, &s.E, &s.F}) *m = m->clone();
    try {
      s.rms = StereoSolve(o, l, r, size, cv::CALIB_USE_INTRINSIC_GUESS | model_flags, s);
    } catch (const cv::Exception&) {
      return {};
    }
    if (!std::isfinite(s.rms)) return {};
    solutions.push_back(std::move(s));
  }
  return solutions;
}

}  // namespace

StereoCalibration StereoCalibrator::Solve() const { return SolveWithReport().calibration; }

CalibrationResult StereoCalibrator::SolveWithReport(double working_distance_m) const {
  const int n = static_cast<int>(pairs_.size());
  if (n < kMinCalibrationPairs)
    throw std::runtime_error("too few usable board pairs: " + std::to_string(n) +
                             " (need at least " + std::to_string(kMinCalibrationPairs) + ")");
  if (!(working_distance_m > 0.0) || !std::isfinite(working_distance_m))
    throw std::invalid_argument("working distance must be positive, got " +
                                std::to_string(working_distance_m));
  const cv::Size size = pairs_.front().left.image_size;
  const std::vector<std::vector<cv::Point3f>> object(n, BoardPoints(board_, square_size_m_));
  std::vector<std::vector<cv::Point2f>> left, right;
  for (const BoardPair& pair : pairs_) {
    left.push_back(pair.left.corners);
    right.push_back(pair.right.corners);
  }
  StereoCalibration c;
  CalibrationResult result;
  int model_flags = 0;
  try {
    IntrinsicsFit left_fit = FitIntrinsics(left, board_, square_size_m_, size);
    IntrinsicsFit right_fit = FitIntrinsics(right, board_, square_size_m_, size);
    // One model for the rig, so the stereo solve can refine both cameras together.
    const DistortionModel model = ChooseRigModel({left_fit.scores, right_fit.scores});
    for (auto [fit, views] : {std::pair{&left_fit, &left}, std::pair{&right_fit, &right}}) {
      if (fit->model == model) continue;
      IntrinsicsOptions only;
      only.models = {model};
      IntrinsicsFit refit = FitIntrinsics(*views, board_, square_size_m_, size, only);
      refit.scores = fit->scores;
      *fit = std::move(refit);
    }
    model_flags = DistortionModelFlags(model);
    result.report.left = DescribeCamera("left", left_fit, left, size);
    result.report.right = DescribeCamera("right", right_fit, right, size);
    c = SolveRig(object, left, right, size, left_fit, right_fit);
    for (cv::Mat* m : {&c.D1, &c.D2}) *m = m->reshape(1, 1);
    cv::stereoRectify(c.M1, c.D1, c.M2, c.D2, size, c.R, c.T, c.R1, c.R2, c.P1, c.P2, c.Q,
                      cv::CALIB_ZERO_DISPARITY, 0.0);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(std::string("stereo calibration failed: ") + e.err);
  }
  c.image_size = size;
  c.pairs_used = n;
  c.board_cols = board_.width;
  c.board_rows = board_.height;
  c.square_size = square_size_m_;
  if (!std::isfinite(c.rms))
    throw std::runtime_error("stereo calibration failed: non-finite RMS error");
  if (!(cv::norm(c.T) > 0.01 * square_size_m_))
    throw std::runtime_error(
        "stereo calibration failed: no baseline (do both cameras see the same view?)");
  try {
    ValidateCalibration(c, "stereo calibration");
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(
        std::string("stereo calibration failed (are the boards varied enough?): ") + e.what());
  }
  c.epipolar_error = MeanEpipolarError(c, pairs_);
  CalibrationReport& report = result.report;
  report.working_distance_m = working_distance_m;
  const std::vector<StereoCalibration> jackknife =
      n >= kMinJackknifePairs ? SolveWithoutGroups(object, left, right, size, c, model_flags)
                              : std::vector<StereoCalibration>{};
  if (!jackknife.empty()) {
    report.predicted_error_mm = JackknifeTriangulationErrorMm(c, jackknife, working_distance_m);
    report.predicted_by = "jackknife over " + std::to_string(jackknife.size()) + " groups of views";
  } else {
    report.predicted_error_mm = PredictedTriangulationErrorMm(
        c, report.left.fit.std_devs, report.right.fit.std_devs, working_distance_m);
    report.predicted_by = "intrinsics' std devs";
  }
  for (const CameraReport* camera : {&report.left, &report.right}) {
    for (std::string& warning : CameraWarnings(*camera))
      report.warnings.push_back(std::move(warning));
  }
  result.calibration = std::move(c);
  return result;
}

double MeanEpipolarError(const StereoCalibration& calibration,
                         const std::vector<BoardPair>& pairs) {
  double sum = 0.0;
  size_t count = 0;
  for (const BoardPair& pair : pairs) {
    std::vector<cv::Point2f> l, r;
    cv::undistortPoints(pair.left.corners, l, calibration.M1, calibration.D1, cv::noArray(),
                        calibration.M1);
    cv::undistortPoints(pair.right.corners, r, calibration.M2, calibration.D2, cv::noArray(),
                        calibration.M2);
    std::vector<cv::Vec3f> lines_in_right, lines_in_left;
    cv::computeCorrespondEpilines(l, 1, calibration.F, lines_in_right);
    cv::computeCorrespondEpilines(r, 2, calibration.F, lines_in_left);
    for (size_t j = 0; j < l.size() && j < r.size(); ++j) {
      const cv::Vec3f& a = lines_in_left[j];
      const cv::Vec3f& b = lines_in_right[j];
      const double d_left = std::abs(a[0] * l[j].x + a[1] * l[j].y + a[2]);
      const double d_right = std::abs(b[0] * r[j].x + b[1] * r[j].y + b[2]);
      sum += 0.5 * (d_left + d_right);
      ++count;
    }
  }
  return count == 0 ? 0.0 : sum / static_cast<double>(count);
}

std::optional<BoardPose> EstimateBoardPose(const cv::Mat& image, const cv::Mat& camera_matrix,
                                           const cv::Mat& distortion, cv::Size board,
                                           double square_size_m) {
  CheckBoard(board, square_size_m);
  if (camera_matrix.rows != 3 || camera_matrix.cols != 3)
    throw std::invalid_argument("EstimateBoardPose: camera matrix must be 3x3");
  const std::optional<BoardObservation> obs = DetectBoard(image, board);
  if (!obs) return std::nullopt;
  const std::vector<cv::Point3f> object = BoardPoints(board, square_size_m);
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(object, obs->corners, camera_matrix, distortion, rvec, tvec, false,
                    cv::SOLVEPNP_IPPE))
    return std::nullopt;
  cv::solvePnPRefineLM(object, obs->corners, camera_matrix, distortion, rvec, tvec);
  std::vector<cv::Point2f> projected;
  cv::projectPoints(object, rvec, tvec, camera_matrix, distortion, projected);
  double sq = 0.0;
  for (size_t i = 0; i < projected.size(); ++i) {
    const cv::Point2f d = projected[i] - obs->corners[i];
    sq += d.dot(d);
  }
  BoardPose pose;
  pose.camera_from_board = cv::Affine3d(cv::Vec3d(rvec), cv::Vec3d(tvec));
  pose.reprojection_rms_px = std::sqrt(sq / static_cast<double>(projected.size()));
  return pose;
}

std::optional<BoardPose> EstimateBoardPose(const cv::Mat& left_image,
                                           const StereoCalibration& calibration) {
  return EstimateBoardPose(left_image, calibration.M1, calibration.D1,
                           cv::Size(calibration.board_cols, calibration.board_rows),
                           calibration.square_size);
}

}  // namespace teleop::vision
