#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <set>

#include "common/progress.h"
#include "server/bench/bench.h"
#include "vision/accuracy.h"
#include "vision/calibration.h"
#include "vision/image_folder_source.h"
#include "vision/stereo_matcher.h"

namespace teleop::server::bench {

namespace {

namespace tv = teleop::vision;

/// The figures of one tracking run under `suffix` ("" or "_known_calibration").
void PutTracking(nlohmann::json& out, const tv::TrackingFigures& figures,
                 const std::string& suffix) {
  out["accuracy_mean_mm" + suffix] = figures.mean_mm;
  out["accuracy_p95_mm" + suffix] = figures.p95_mm;
  out["accuracy_max_mm" + suffix] = figures.max_mm;
  out["detection_rate" + suffix] = figures.detection_rate;
  out["identity_errors" + suffix] = figures.identity_errors;
  out["false_detections" + suffix] = figures.false_detections;
  nlohmann::json fingers = nlohmann::json::object();
  for (const auto& [name, finger] : figures.fingers) {
    fingers[name] = {{"visible", finger.visible},
                     {"detected", finger.detected},
                     {"mean_mm", finger.mean_mm},
                     {"max_mm", finger.max_mm},
                     {"worst_frame", finger.worst_frame}};
  }
  out["accuracy_per_finger" + suffix] = fingers;
}

/// The fast scenarios (exact rig, 8 ms exposure blur): synced, 5 ms skew carried across,
/// and the same skew uncorrected; their DESIGN.md §9 target.
void PutFastMotion(nlohmann::json& out) {
  std::unique_ptr<common::Progress> progress;
  const tv::FastMotionReport fast =
      tv::MeasureFastMotion({1280, 720}, 0.005, [&progress](int64_t done, int64_t total) {
        if (!progress)
          progress = std::make_unique<common::Progress>("bench fast motion", total, "frames");
        progress->Update(done);
      });
  if (progress) progress->Finish();
  out["fast_scenarios"] = "fast-tap,fast-pinch";
  out["fast_skew_ms"] = fast.skew_s * 1e3;
  const std::pair<const char*, const tv::TrackingFigures*> runs[] = {
      {"_fast_synced", &fast.synced},
      {"_fast_skewed", &fast.skewed},
      {"_fast_skewed_uncorrected", &fast.skewed_uncorrected}};
  for (const auto& [suffix, figures] : runs) PutTracking(out, *figures, suffix);
  const auto met = [](const tv::TrackingFigures& f, double max_mm) {
    return f.detection_rate >= 0.98 && f.identity_errors == 0 && f.max_mm <= max_mm;
  };
  out["fast_targets_met"] = met(fast.synced, 1.0) && met(fast.skewed, 2.0);
}

/// One pass over the POV-Ray frames with one calibration.
struct PovrayRun {
  int frames = 0, visible = 0, detected = 0, occluded_reported = 0;
  double sum_mm = 0.0, max_mm = 0.0, occluded_max_mm = 0.0;
  double mean_mm() const { return detected > 0 ? sum_mm / detected : 0.0; }
};

/// Each frame of `dir` searched whole with `calibration`; the fingers scenes.json marks
/// occluded are scored apart.
PovrayRun TrackPovray(const std::filesystem::path& dir, const nlohmann::json& scenes,
                      const tv::StereoCalibration& calibration) {
  tv::ImageFolderSource source(dir.string(), false);
  tv::StereoTracker tracker(calibration);
  tv::StereoFrame frame;
  PovrayRun run;
  while (source.Next(frame) == tv::FrameStatus::kFrame) {
    if (!frame.truth) continue;
    ++run.frames;
    const nlohmann::json note = scenes.value(std::to_string(frame.index), nlohmann::json::object());
    const std::set<std::string> occluded = note.value("occluded", std::set<std::string>{});
    for (const tv::FingertipObservation& tip :
         tracker.Process(frame.left, frame.right).fingertips) {
      const auto truth = frame.truth->find(tip.finger);
      if (truth == frame.truth->end()) continue;
      double mm = 0.0;
      for (int j = 0; j < 3; ++j) mm += std::pow(tip.position_m[j] - truth->second[j], 2);
      mm = 1e3 * std::sqrt(mm);
      if (occluded.count(tip.finger)) {
        run.occluded_reported += tip.detected ? 1 : 0;
        if (tip.detected) run.occluded_max_mm = std::max(run.occluded_max_mm, mm);
        continue;
      }
      ++run.visible;
      if (!tip.detected) continue;
      ++run.detected;
      run.sum_mm += mm;
      run.max_mm = std::max(run.max_mm, mm);
    }
    frame = tv::StereoFrame{};
  }
  return run;
}

/// The rig calibrated from the POV-Ray boards (DIR/boards/left/*.png with the right ones of
/// the same names, the default 9x6 25 mm board, as `calibrate` takes them); nullopt without
/// them.
std::optional<tv::CalibrationResult> CalibrateFromPovrayBoards(const std::filesystem::path& dir) {
  const std::filesystem::path left_dir = dir / "boards/left";
  if (!std::filesystem::is_directory(left_dir)) return std::nullopt;
  std::vector<std::filesystem::path> lefts;
  for (const auto& entry : std::filesystem::directory_iterator(left_dir)) {
    if (entry.path().extension() == ".png") lefts.push_back(entry.path());
  }
  std::sort(lefts.begin(), lefts.end());
  tv::StereoCalibrator calibrator;
  for (const std::filesystem::path& left : lefts) {
    calibrator.AddPair(
        cv::imread(left.string(), cv::IMREAD_GRAYSCALE),
        cv::imread((dir / "boards/right" / left.filename()).string(), cv::IMREAD_GRAYSCALE));
  }
  if (static_cast<int>(calibrator.pairs().size()) < tv::kMinCalibrationPairs) return std::nullopt;
  return calibrator.SolveWithReport(0.45);
}

/// The frames tracked with the calibration from the POV-Ray boards, against `exact`.
void PutPovrayCalibrated(nlohmann::json& out, const std::filesystem::path& dir,
                         const nlohmann::json& scenes, const tv::StereoCalibration& known,
                         const PovrayRun& exact) {
  for (const char* key : {"povray_calibrated_mean_mm", "povray_calibrated_max_mm",
                          "povray_calibrated_ratio_to_exact", "povray_calibration_pairs"})
    out[key] = nullptr;
  const std::optional<tv::CalibrationResult> solved = CalibrateFromPovrayBoards(dir);
  if (!solved) {
    std::cerr << "  accuracy: no POV-Ray boards at " << (dir / "boards").string() << "\n";
    return;
  }
  const tv::StereoCalibration& c = solved->calibration;
  const PovrayRun run = TrackPovray(dir, scenes, c);
  out["povray_calibration_pairs"] = c.pairs_used;
  out["povray_calibration_model"] = tv::DistortionModelName(solved->report.left.fit.model);
  out["povray_calibration_rms_px"] = c.rms;
  out["povray_calibration_warnings"] = solved->report.warnings;
  out["povray_calibration_predicted_error_mm"] = solved->report.predicted_error_mm;
  out["povray_calibration_left_principal_error_px"] =
      cv::norm(cv::Point2d(c.M1.at<double>(0, 2) - known.M1.at<double>(0, 2),
                           c.M1.at<double>(1, 2) - known.M1.at<double>(1, 2)));
  out["povray_calibrated_detection_rate"] =
      run.visible > 0 ? static_cast<double>(run.detected) / run.visible : 0.0;
  out["povray_calibrated_mean_mm"] = run.mean_mm();
  out["povray_calibrated_max_mm"] = run.max_mm;
  const double ratio = exact.mean_mm() > 0.0 ? run.mean_mm() / exact.mean_mm() : 0.0;
  out["povray_calibrated_ratio_to_exact"] = ratio;
  std::cerr << "  accuracy POV-Ray calibrated from " << c.pairs_used << " boards ("
            << tv::DistortionModelName(solved->report.left.fit.model) << "): " << run.detected
            << "/" << run.visible << " unoccluded fingertips, " << run.mean_mm() << " mm mean, "
            << run.max_mm << " mm max (" << ratio << "x the exact rig's)\n";
}

/// The POV-Ray frames (tests/data/povray of the source tree this was built from: another
/// renderer's images, with their exact calibration), each searched whole: they are 7 separate
/// scenes, not a sequence (with tracking windows, a marker that jumped out of its window is
/// only found by the next frame's full-frame pass); then again with the calibration from the
/// POV-Ray boards of the same rig.
void PutPovray(nlohmann::json& out) {
  const std::filesystem::path dir = std::filesystem::path(TELEOP_SOURCE_DIR) / "tests/data/povray";
  out["povray_dir"] = dir.string();
  for (const char* key : {"povray_frames", "povray_mean_mm", "povray_max_mm",
                          "povray_detection_rate", "povray_occluded_reported"})
    out[key] = nullptr;
  if (!std::filesystem::exists(dir / "scenes.json")) {
    std::cerr << "  accuracy: no POV-Ray frames at " << dir.string() << "\n";
    return;
  }
  std::ifstream scenes_file(dir / "scenes.json");
  const nlohmann::json scenes = nlohmann::json::parse(scenes_file);
  const std::optional<tv::StereoCalibration> known =
      tv::ImageFolderSource(dir.string(), false).known_calibration();
  if (!known) return;
  const PovrayRun run = TrackPovray(dir, scenes, *known);
  out["povray_frames"] = run.frames;
  out["povray_detection_rate"] =
      run.visible > 0 ? static_cast<double>(run.detected) / run.visible : 0.0;
  out["povray_mean_mm"] = run.mean_mm();
  out["povray_max_mm"] = run.max_mm;
  out["povray_occluded_reported"] = run.occluded_reported;
  out["povray_occluded_reported_max_mm"] = run.occluded_max_mm;
  std::cerr << "  accuracy POV-Ray (" << run.frames << " frames, exact rig): " << run.detected
            << "/" << run.visible << " unoccluded fingertips, " << run.mean_mm() << " mm mean, "
            << run.max_mm << " mm max; " << run.occluded_reported
            << " occluded fingertips reported\n";
  PutPovrayCalibrated(out, dir, scenes, *known, run);
}

}  // namespace

nlohmann::json BenchAccuracy() {
  tv::AccuracyOptions options;  // demo (idle, button-press, pinch), every frame, 1280x720
  std::unique_ptr<common::Progress> progress;
  options.on_frame = [&progress](int64_t done, int64_t total) {
    if (!progress) progress = std::make_unique<common::Progress>("bench accuracy", total, "frames");
    progress->Update(done);
  };
  const tv::AccuracyReport report = tv::MeasureAccuracy(options);
  if (progress) progress->Finish();
  nlohmann::json out;
  std::string scenarios;
  for (const std::string& s : options.scenarios) scenarios += (scenarios.empty() ? "" : ",") + s;
  out["accuracy_scenarios"] = scenarios;
  out["accuracy_image_size"] =
      std::to_string(options.image_size.width) + "x" + std::to_string(options.image_size.height);
  out["frames"] = report.estimated.frames;
  out["markers_visible"] = report.estimated.markers_visible;
  out["distance_m"] = report.estimated.mean_depth_m;
  PutTracking(out, report.estimated, "");
  PutTracking(out, report.known, "_known_calibration");
  out["calibration_pairs"] = report.calibration_pairs;
  out["calibration_rms_px"] = report.calibration_rms_px;
  out["calibration_epipolar_px"] = report.calibration_epipolar_px;
  out["baseline_error_mm"] = report.baseline_error_mm;
  out["focal_error_px"] = report.focal_error_px;
  out["rotation_error_deg"] = report.rotation_error_deg;
  out["calibration_model"] = report.calibration_model;
  out["calibration_predicted_error_mm"] = report.predicted_error_mm;
  out["calibration_warnings"] = report.calibration_warnings;
  const double ratio =
      report.known.mean_mm > 0.0 ? report.estimated.mean_mm / report.known.mean_mm : 0.0;
  out["accuracy_mean_ratio_to_known"] = ratio;
  const bool met = report.estimated.mean_mm <= 0.3 && report.estimated.max_mm <= 1.0 &&
                   report.estimated.identity_errors == 0 &&
                   report.estimated.detection_rate >= 0.99 && ratio <= 2.0;
  out["accuracy_targets_met"] = met;
  PutFastMotion(out);
  PutPovray(out);
  return out;
}

}  // namespace teleop::server::bench
