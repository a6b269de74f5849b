#include <glob.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/progress.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "vision/calibration.h"
#include "vision/stereo_calibration.h"

namespace teleop::server::cli {

namespace {

/// "9x6" -> (9, 6) inner corners.
cv::Size ParseBoard(const std::string& text) {
  int cols = 0, rows = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%dx%d%c", &cols, &rows, &tail) != 2 || cols < 2 || rows < 2)
    throw std::invalid_argument(
        "--board expects COLSxROWS inner corners, each at least 2 (e.g. 9x6), got '" + text + "'");
  return {cols, rows};
}

/// Regular files matching a shell pattern, sorted by name.
std::vector<std::string> ExpandGlob(const std::string& pattern, const std::string& flag) {
  glob_t matches{};
  const int status = ::glob(pattern.c_str(), 0, nullptr, &matches);
  std::vector<std::string> files;
  if (status == 0) {
    for (size_t i = 0; i < matches.gl_pathc; ++i)
      if (std::filesystem::is_regular_file(matches.gl_pathv[i]))
        files.emplace_back(matches.gl_pathv[i]);
  }
  ::globfree(&matches);
  if (status != 0 && status != GLOB_NOMATCH)
    throw std::runtime_error("cannot expand --" + flag + " '" + pattern + "'");
  if (files.empty()) throw std::runtime_error("no files match --" + flag + " '" + pattern + "'");
  return files;
}

/// Refuses an output path that SaveCalibration would refuse, before the slow part.
void CheckOutput(const std::string& output) {
  const std::filesystem::path path(output);
  const std::string ext = path.extension().string();
  if (ext != ".yml" && ext != ".yaml" && ext != ".xml" && ext != ".json")
    throw std::invalid_argument("--output must end in .yml, .yaml, .xml or .json, got '" + output +
                                "'");
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  if (!std::filesystem::is_directory(dir))
    throw std::runtime_error("--output folder '" + dir.string() + "' does not exist");
}

std::string Name(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

/// One camera's chosen model, its held-out scores and its parameters with std devs.
void PrintCamera(std::ostream& out, const vision::CameraReport& camera) {
  const vision::IntrinsicsFit& fit = camera.fit;
  out << camera.camera << " camera: distortion model " << vision::DistortionModelName(fit.model)
      << " (held-out RMS px:";
  for (const vision::ModelScore& score : fit.scores)
    out << " " << vision::DistortionModelName(score.model) << " " << std::setprecision(4)
        << score.heldout_rms_px;
  out << ")";
  static const char* kNames[] = {"fx", "fy", "cx", "cy", "k1", "k2",
                                 "p1", "p2", "k3", "k4", "k5", "k6"};
  const double values[4] = {fit.camera_matrix.at<double>(0, 0), fit.camera_matrix.at<double>(1, 1),
                            fit.camera_matrix.at<double>(0, 2), fit.camera_matrix.at<double>(1, 2)};
  for (size_t i = 0; i < 4 + fit.distortion.total() && i < fit.std_devs.size() && i < 12; ++i) {
    if (i >= 4 && fit.std_devs[i] == 0.0) continue;  // not fitted by this model
    const double value = i < 4 ? values[i] : fit.distortion.at<double>(static_cast<int>(i - 4));
    out << (i == 0 || i == 4 ? "\n  " : "  ") << kNames[i] << " "
        << std::setprecision(i < 4 ? 2 : 5) << value << " +- " << std::setprecision(i < 4 ? 3 : 5)
        << fit.std_devs[i];
  }
  out << "\n  boards tilted >= " << std::setprecision(0) << vision::kTiltedViewDeg
      << " deg: " << camera.views_tilted << " of " << fit.camera_from_board.size() << "\n";
}

}  // namespace

int RunCalibrate(const std::vector<std::string>& words) {
  const Args args(words, {"left", "right", "board", "square", "output", "distance"});
  const std::string left_pattern = args.Require("left");
  const std::string right_pattern = args.Require("right");
  const std::string output = args.Require("output");
  const cv::Size board = ParseBoard(args.Get("board", "9x6"));
  const double square = args.GetDouble("square", 0.025);
  if (!std::isfinite(square) || square <= 0.0)
    throw std::invalid_argument("--square expects a positive size in metres, got '" +
                                args.Get("square") + "'");
  const double distance = args.GetDouble("distance", 0.5);
  if (!std::isfinite(distance) || distance <= 0.0)
    throw std::invalid_argument("--distance expects the working distance in metres, got '" +
                                args.Get("distance") + "'");
  CheckOutput(output);
  const std::vector<std::string> lefts = ExpandGlob(left_pattern, "left");
  const std::vector<std::string> rights = ExpandGlob(right_pattern, "right");
  if (lefts.size() != rights.size())
    throw std::runtime_error("--left matches " + std::to_string(lefts.size()) +
                             " files but --right matches " + std::to_string(rights.size()) +
                             "; pairs are taken in name order, so the counts must agree");

  vision::StereoCalibrator calibrator(board, square);
  std::vector<std::string> skipped;
  common::Progress progress("calibrate", static_cast<int64_t>(lefts.size()), "pairs");
  for (size_t i = 0; i < lefts.size(); ++i) {
    progress.Update(static_cast<int64_t>(i));
    const std::string pair = Name(lefts[i]) + " + " + Name(rights[i]);
    const cv::Mat left = cv::imread(lefts[i], cv::IMREAD_COLOR);
    const cv::Mat right = cv::imread(rights[i], cv::IMREAD_COLOR);
    if (left.empty() || right.empty()) {
      skipped.push_back(pair + ": unreadable image " + (left.empty() ? lefts[i] : rights[i]));
      continue;
    }
    const vision::PairResult result = calibrator.AddPair(left, right);
    if (!result.added()) skipped.push_back(pair + ": " + result.reason);
  }
  progress.Update(static_cast<int64_t>(lefts.size()));
  progress.Finish();
  const int used = static_cast<int>(calibrator.pairs().size());
  std::cout << "pairs found: " << lefts.size() << "\npairs used: " << used
            << "\npairs skipped: " << skipped.size() << "\n";
  for (const std::string& line : skipped) std::cout << "  skipped " << line << "\n";
  if (used < vision::kMinCalibrationPairs)
    throw std::runtime_error("too few usable board pairs: " + std::to_string(used) + " of " +
                             std::to_string(lefts.size()) + " (need at least " +
                             std::to_string(vision::kMinCalibrationPairs) + "); nothing written");

  const vision::CalibrationResult result = calibrator.SolveWithReport(distance);
  const vision::StereoCalibration& calibration = result.calibration;
  vision::SaveCalibration(calibration, output);
  std::cout << std::fixed;
  PrintCamera(std::cout, result.report.left);
  PrintCamera(std::cout, result.report.right);
  std::cout << std::setprecision(2) << "predicted 3D error at " << distance << " m ("
            << result.report.predicted_by << "): " << std::setprecision(3)
            << result.report.predicted_error_mm << " mm\n";
  for (const std::string& warning : result.report.warnings)
    std::cout << "warning: " << warning << "\n";
  std::cout << std::fixed << "image size: " << calibration.image_size.width << "x"
            << calibration.image_size.height << std::setprecision(4)
            << "\nRMS reprojection error: " << calibration.rms
            << " px\nmean epipolar error: " << calibration.epipolar_error << " px\n"
            << std::setprecision(5) << "baseline: " << calibration.BaselineM() << " m\nwrote "
            << output << std::endl;
  return 0;
}

}  // namespace teleop::server::cli
