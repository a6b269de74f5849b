#include "vision/calibration_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <stdexcept>

#include "vision/calibration.h"

namespace teleop::vision {

namespace {

using Views = std::vector<std::vector<cv::Point2f>>;

const cv::TermCriteria kCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-6);

/// One cv::calibrateCamera fit of `model` to `views`. LU instead of the default SVD
/// solves the normal equations 3x faster (same result to 1e-4 px on the rendered boards).
struct Fit {
  cv::Mat camera_matrix, distortion;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_devs;
  double rms = std::numeric_limits<double>::infinity();
};

Fit Calibrate(const std::vector<cv::Point3f>& object, const Views& views, cv::Size size,
              DistortionModel model, bool with_std_devs) {
  Fit fit;
  const std::vector<std::vector<cv::Point3f>> objects(views.size(), object);
  try {
    if (with_std_devs) {
      cv::Mat extrinsic_std, per_view;
      fit.rms = cv::calibrateCamera(objects, views, size, fit.camera_matrix, fit.distortion,
                                    fit.rvecs, fit.tvecs, fit.std_devs, extrinsic_std, per_view,
                                    DistortionModelFlags(model) | cv::CALIB_USE_LU, kCriteria);
    } else {
      fit.rms =
          cv::calibrateCamera(objects, views, size, fit.camera_matrix, fit.distortion, fit.rvecs,
                              fit.tvecs, DistortionModelFlags(model) | cv::CALIB_USE_LU, kCriteria);
    }
  } catch (const cv::Exception&) {
    fit.rms = std::numeric_limits<double>::infinity();  // a model that cannot be fitted loses
  }
  if (!cv::checkRange(fit.camera_matrix) || !cv::checkRange(fit.distortion))
    fit.rms = std::numeric_limits<double>::infinity();
  return fit;
}

/// Sum of squared reprojection residuals of one view whose pose is solved with the
/// given intrinsics (the held-out part: the intrinsics never saw this view).
double HeldOutSquares(const std::vector<cv::Point3f>& object, const std::vector<cv::Point2f>& view,
                      const cv::Mat& camera_matrix, const cv::Mat& distortion) {
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(object, view, camera_matrix, distortion, rvec, tvec, false, cv::SOLVEPNP_IPPE))
    return std::numeric_limits<double>::infinity();
  cv::solvePnPRefineLM(object, view, camera_matrix, distortion, rvec, tvec);
  std::vector<cv::Point2f> projected;
  cv::projectPoints(object, rvec, tvec, camera_matrix, distortion, projected);
  double sq = 0.0;
  for (size_t i = 0; i < view.size(); ++i) {
    const cv::Point2f d = projected[i] - view[i];
    sq += d.dot(d);
  }
  return sq;
}

/// k-fold held-out reprojection RMS of `model`, px: view i is in fold i % folds.
double HeldOutRms(const std::vector<cv::Point3f>& object, const Views& views, cv::Size size,
                  DistortionModel model, int folds) {
  double sq = 0.0;
  size_t points = 0;
  for (int fold = 0; fold < folds; ++fold) {
    Views train, test;
    for (size_t i = 0; i < views.size(); ++i)
      (static_cast<int>(i) % folds == fold ? test : train).push_back(views[i]);
    const Fit fit = Calibrate(object, train, size, model, false);
    if (!std::isfinite(fit.rms)) return std::numeric_limits<double>::infinity();
    for (const std::vector<cv::Point2f>& view : test) {
      sq += HeldOutSquares(object, view, fit.camera_matrix, fit.distortion);
      points += view.size();
    }
  }
  return points == 0 ? std::numeric_limits<double>::infinity()
                     : std::sqrt(sq / static_cast<double>(points));
}

}  // namespace

std::vector<DistortionModel> AllDistortionModels() {
  return {DistortionModel::kNone, DistortionModel::kK1, DistortionModel::kK1K2,
          DistortionModel::kK1K2P1P2, DistortionModel::kRational};
}

std::string DistortionModelName(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return "none";
    case DistortionModel::kK1:
      return "k1";
    case DistortionModel::kK1K2:
      return "k1,k2";
    case DistortionModel::kK1K2P1P2:
      return "k1,k2,p1,p2";
    case DistortionModel::kRational:
      return "rational";
  }
  return "unknown";
}

int DistortionModelFlags(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST;
    case DistortionModel::kK1:
      return cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST;
    case DistortionModel::kK1K2:
      return cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST;
    case DistortionModel::kK1K2P1P2:
      return cv::CALIB_FIX_K3;
    case DistortionModel::kRational:
      return cv::CALIB_RATIONAL_MODEL;
  }
  return 0;
}

IntrinsicsFit FitIntrinsics(const Views& views, cv::Size board, double square_size_m,
                            cv::Size image_size, const IntrinsicsOptions& options) {
  if (views.size() < 3)
    throw std::invalid_argument("FitIntrinsics needs at least 3 board views, got " +
                                std::to_string(views.size()));
  for (const std::vector<cv::Point2f>& view : views) {
    if (view.size() != static_cast<size_t>(board.area()))
      throw std::invalid_argument("FitIntrinsics: a view has " + std::to_string(view.size()) +
                                  " corners, the board " + std::to_string(board.area()));
  }
  if (options.folds < 2) throw std::invalid_argument("FitIntrinsics: folds must be at least 2");
  if (options.models.empty())
    throw std::invalid_argument("FitIntrinsics: no candidate distortion model");
  const std::vector<cv::Point3f> object = BoardPoints(board, square_size_m);
  Views scored;
  const size_t wanted =
      std::max<size_t>(3, static_cast<size_t>(std::max(0, options.max_scoring_views)));
  for (size_t k = 0; k < std::min(wanted, views.size()); ++k)
    scored.push_back(views[k * views.size() / std::min(wanted, views.size())]);
  const int folds = std::min<int>(options.folds, static_cast<int>(scored.size()));
  IntrinsicsFit out;
  for (const DistortionModel model : options.models)
    out.scores.push_back({model, HeldOutRms(object, scored, image_size, model, folds)});
  out.model = ChooseRigModel({out.scores}, options.simpler_within);
  const Fit fit = Calibrate(object, views, image_size, out.model, true);
  if (!std::isfinite(fit.rms))
    throw std::runtime_error("intrinsics calibration failed: non-finite result");
  out.camera_matrix = fit.camera_matrix;
  out.distortion = fit.distortion.reshape(1, 1);
  out.rms_px = fit.rms;
  out.std_devs.assign(fit.std_devs.begin<double>(), fit.std_devs.end<double>());
  for (double& s : out.std_devs) {
    if (!std::isfinite(s)) s = 0.0;
  }
  for (size_t i = 0; i < fit.rvecs.size(); ++i)
    out.camera_from_board.emplace_back(cv::Vec3d(fit.rvecs[i]), cv::Vec3d(fit.tvecs[i]));
  return out;
}

DistortionModel ChooseRigModel(const std::vector<std::vector<ModelScore>>& scores,
                               double simpler_within) {
  if (scores.empty() || scores.front().empty())
    throw std::invalid_argument("ChooseRigModel: no scores");
  std::vector<double> combined(scores.front().size(), 0.0);
  for (const std::vector<ModelScore>& camera : scores) {
    if (camera.size() != combined.size())
      throw std::invalid_argument("ChooseRigModel: cameras scored different models");
    for (size_t i = 0; i < camera.size(); ++i) {
      if (camera[i].model != scores.front()[i].model)
        throw std::invalid_argument("ChooseRigModel: cameras scored different models");
      combined[i] +=
          camera[i].heldout_rms_px * camera[i].heldout_rms_px / static_cast<double>(scores.size());
    }
  }
  const double best = *std::min_element(combined.begin(), combined.end());
  if (!std::isfinite(best))
    throw std::runtime_error("intrinsics calibration failed: no distortion model fits");
  for (size_t i = 0; i < combined.size(); ++i) {
    if (std::sqrt(combined[i]) <= std::sqrt(best) * (1.0 + simpler_within))
      return scores.front()[i].model;
  }
  return scores.front().back().model;
}

}  // namespace teleop::vision
