#include "vision/accuracy.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <stdexcept>

#include "vision/stereo_matcher.h"
#include "vision/synthetic_raster.h"
#include "vision/synthetic_rig.h"
#include "vision/synthetic_source.h"
#include "vision/synthetic_world.h"

namespace teleop::vision {

namespace {

using Truth = std::map<std::string, std::array<double, 3>>;

double Distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

/// True if `p` (left camera frame, m) projects at least `margin` px inside both images.
bool Visible(const SyntheticRenderer& renderer, const std::array<double, 3>& p, double margin) {
  if (p[2] <= 0.0) return false;
  for (int camera = 0; camera < 2; ++camera) {
    const SyntheticView& view = renderer.view(camera);
    const cv::Point2d px = ProjectThrough(view, {cv::Point3d(p[0], p[1], p[2])})[0];
    if (px.x < margin || px.y < margin || px.x > view.size.width - 1 - margin ||
        px.y > view.size.height - 1 - margin) {
      return false;
    }
  }
  return true;
}

/// Scores the fingertips of one calibration over a run.
class Scorer {
 public:
  explicit Scorer(double identity_radius_m) : identity_radius_m_(identity_radius_m) {}

  void Add(const std::string& where, const Truth& truth, const std::vector<std::string>& visible,
           const std::vector<FingertipObservation>& tips, const std::vector<FingerMarker>& table) {
    ++figures_.frames;
    for (size_t i = 0; i < tips.size(); ++i) {
      const FingertipObservation& tip = tips[i];
      const bool seen = std::find(visible.begin(), visible.end(), tip.finger) != visible.end();
      FingerError& finger = figures_.fingers[tip.finger];
      if (seen) {
        ++figures_.markers_visible;
        ++finger.visible;
        depth_sum_ += truth.at(tip.finger)[2];
      }
      if (!tip.detected) continue;
      if (!seen) {
        ++figures_.false_detections;
        continue;
      }
      ++figures_.markers_detected;
      ++finger.detected;
      const double error_m = Distance(tip.position_m, truth.at(tip.finger));
      errors_mm_.push_back(error_m * 1e3);
      finger.mean_mm += error_m * 1e3;
      if (error_m * 1e3 > finger.max_mm) {
        finger.max_mm = error_m * 1e3;
        finger.worst_frame = where;
      }
      if (tip.edges != table[i].edges || WrongIdentity(tip, truth, error_m))
        ++figures_.identity_errors;
    }
  }

  TrackingFigures Finish() {
    TrackingFigures out = figures_;
    if (!errors_mm_.empty()) {
      std::vector<double> sorted = errors_mm_;
      std::sort(sorted.begin(), sorted.end());
      double sum = 0.0;
      for (double e : sorted) sum += e;
      out.mean_mm = sum / sorted.size();
      const size_t rank = static_cast<size_t>(std::ceil(0.95 * sorted.size()));
      out.p95_mm = sorted[std::max<size_t>(rank, 1) - 1];
      out.max_mm = sorted.back();
    }
    if (out.markers_visible > 0) {
      out.detection_rate = static_cast<double>(out.markers_detected) / out.markers_visible;
      out.mean_depth_m = depth_sum_ / out.markers_visible;
    }
    for (auto& [name, finger] : out.fingers) {
      if (finger.detected > 0) finger.mean_mm /= finger.detected;
    }
    return out;
  }

 private:
  bool WrongIdentity(const FingertipObservation& tip, const Truth& truth,
                     double own_error_m) const {
    if (own_error_m <= identity_radius_m_) return false;
    for (const auto& [other, xyz] : truth) {
      if (other != tip.finger && Distance(tip.position_m, xyz) < identity_radius_m_) return true;
    }
    return false;
  }

  double identity_radius_m_;
  TrackingFigures figures_;
  std::vector<double> errors_mm_;
  double depth_sum_ = 0.0;
};

/// The frame indices tracked in a play of `frames` frames.
std::vector<int64_t> FrameIndices(int64_t frames, int wanted) {
  std::vector<int64_t> indices;
  if (wanted <= 0 || wanted >= frames) {
    for (int64_t i = 0; i < frames; ++i) indices.push_back(i);
  } else {
    for (int k = 0; k < wanted; ++k) indices.push_back(k * frames / wanted);
  }
  return indices;
}

std::vector<TrackingFigures> TrackAll(const std::vector<StereoCalibration>& calibrations,
                                      const AccuracyOptions& options) {
  std::vector<std::unique_ptr<StereoTracker>> trackers;
  std::vector<Scorer> scorers;
  for (const StereoCalibration& calibration : calibrations) {
    trackers.push_back(std::make_unique<StereoTracker>(calibration));
    scorers.emplace_back(options.identity_radius_m);
  }
  int64_t total = 0, done = 0;
  for (const std::string& scenario : options.scenarios) {
    total += static_cast<int64_t>(
        FrameIndices(SyntheticScenarioFrames(scenario), options.frames_per_scenario).size());
  }
  for (const std::string& scenario : options.scenarios) {
    const SyntheticSource source(scenario, false, options.image_size, {}, options.timing);
    StereoFrame frame;
    for (int64_t index : FrameIndices(source.frames(), options.frames_per_scenario)) {
      source.Render(index, frame);
      const Truth& truth = *frame.truth;
      std::vector<std::string> visible;
      for (const auto& [finger, xyz] : truth) {
        if (Visible(source.renderer(), xyz, options.visibility_margin_px))
          visible.push_back(finger);
      }
      const std::string where = scenario + "#" + std::to_string(index);
      for (size_t c = 0; c < trackers.size(); ++c) {
        StereoFrame seen = frame;  // shares the images
        if (!options.carry_across_skew) seen.skew_ns = 0;
        const StereoResult tracked = trackers[c]->Process(seen);
        scorers[c].Add(where, truth, visible, tracked.fingertips, trackers[c]->fingers());
      }
      if (options.on_frame) options.on_frame(++done, total);
    }
  }
  std::vector<TrackingFigures> out;
  for (Scorer& scorer : scorers) out.push_back(scorer.Finish());
  return out;
}

double Focal(const cv::Mat& M, int axis) { return M.at<double>(axis, axis); }

}  // namespace

std::vector<std::pair<cv::Mat, cv::Mat>> RenderSyntheticBoardPairs(cv::Size image_size) {
  const SyntheticSource boards("calibration", false, image_size);
  std::vector<std::pair<cv::Mat, cv::Mat>> pairs;
  StereoFrame frame;
  for (int k = 0; k < kSyntheticBoardPairs; ++k) {
    boards.Render(SyntheticBoardFrame(k), frame);
    pairs.emplace_back(frame.left.clone(), frame.right.clone());
  }
  return pairs;
}

TrackingFigures MeasureTracking(const StereoCalibration& calibration,
                                const AccuracyOptions& options) {
  return TrackAll({calibration}, options).front();
}

FastMotionReport MeasureFastMotion(cv::Size image_size, double skew_s,
                                   std::function<void(int64_t, int64_t)> on_frame) {
  const StereoCalibration known = SyntheticRigCalibration(image_size);
  AccuracyOptions options;
  options.scenarios = {"fast-tap", "fast-pinch"};
  options.image_size = image_size;
  int64_t frames = 0;
  for (const std::string& s : options.scenarios) frames += SyntheticScenarioFrames(s);
  int64_t offset = 0;
  options.on_frame = [&](int64_t done, int64_t) {
    if (on_frame) on_frame(offset + done, 3 * frames);
  };
  FastMotionReport report;
  report.skew_s = skew_s;
  report.synced = MeasureTracking(known, options);
  offset += frames;
  options.timing.skew_s = skew_s;
  report.skewed = MeasureTracking(known, options);
  offset += frames;
  options.carry_across_skew = false;
  report.skewed_uncorrected = MeasureTracking(known, options);
  return report;
}

AccuracyReport MeasureAccuracy(const AccuracyOptions& options) {
  std::cerr << "accuracy: calibrating from the rendered boards of the calibration scenario...\n";
  const CalibrationResult solved =
      CalibrateFromSyntheticBoards(options.image_size, kAccuracyBoardEveryNth);
  const StereoCalibration& estimated = solved.calibration;
  const StereoCalibration known = SyntheticRigCalibration(options.image_size);
  AccuracyReport report;
  report.calibration_rms_px = estimated.rms;
  report.calibration_epipolar_px = estimated.epipolar_error;
  report.calibration_pairs = estimated.pairs_used;
  report.calibration_model = DistortionModelName(solved.report.left.fit.model);
  report.predicted_error_mm = solved.report.predicted_error_mm;
  report.calibration_warnings = solved.report.warnings;
  report.baseline_error_mm = std::abs(estimated.BaselineM() - known.BaselineM()) * 1e3;
  for (int axis = 0; axis < 2; ++axis) {
    report.focal_error_px = std::max({report.focal_error_px,
                                      std::abs(Focal(estimated.M1, axis) - Focal(known.M1, axis)),
                                      std::abs(Focal(estimated.M2, axis) - Focal(known.M2, axis))});
  }
  cv::Mat rvec;
  cv::Rodrigues(cv::Mat(estimated.R * known.R.t()), rvec);
  report.rotation_error_deg = cv::norm(rvec) * 180.0 / CV_PI;
  std::cerr << "accuracy: tracking with the estimated and the known calibration...\n";
  const std::vector<TrackingFigures> figures = TrackAll({estimated, known}, options);
  report.estimated = figures[0];
  report.known = figures[1];
  return report;
}

}  // namespace teleop::vision
