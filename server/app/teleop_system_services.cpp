#include <algorithm>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "server/app/config.h"
#include "server/app/teleop_system.h"
#include "vision/stereo_calibration.h"

namespace teleop::server::app {

namespace {

ServiceResult BadRequest(const std::exception& e) {
  return ServiceResult::Error(400, "bad_request", e.what());
}

nlohmann::json CoverageJson(const vision::CalibrationCoverage& coverage) {
  return {{"x", coverage.x},
          {"y", coverage.y},
          {"size", coverage.size},
          {"skew", coverage.skew},
          {"good_enough", coverage.good_enough}};
}

/// What calibration.solve reports of the report: per camera the chosen model, the held-out
/// RMS of every model and the std devs of f and the principal point; the predicted 3D error.
nlohmann::json CalibrationReportJson(const vision::CalibrationReport& report) {
  nlohmann::json cameras = nlohmann::json::object();
  for (const vision::CameraReport* camera : {&report.left, &report.right}) {
    const vision::IntrinsicsFit& fit = camera->fit;
    nlohmann::json scores = nlohmann::json::object();
    for (const vision::ModelScore& score : fit.scores)
      scores[vision::DistortionModelName(score.model)] = score.heldout_rms_px;
    const std::vector<double> std_devs(
        fit.std_devs.begin(), fit.std_devs.begin() + std::min<size_t>(4, fit.std_devs.size()));
    cameras[camera->camera] = {{"model", vision::DistortionModelName(fit.model)},
                               {"heldout_rms_px", scores},
                               {"std_fx_fy_cx_cy_px", std_devs},
                               {"views_tilted", camera->views_tilted}};
  }
  return {{"cameras", cameras},
          {"working_distance_m", report.working_distance_m},
          {"predicted_error_mm", report.predicted_error_mm},
          {"predicted_by", report.predicted_by},
          {"warnings", report.warnings}};
}

}  // namespace

/// The handlers of the services of server/api/services.h, which Execute looks up by name: a
/// new service is one table entry there plus one function and one map entry here.
struct TeleopSystem::ServiceHandlers {
  using Handler = ServiceResult (*)(TeleopSystem& system, const nlohmann::json& args);

  /// Every handler by service name, built once.
  static const std::map<std::string, Handler>& ByName() {
    static const std::map<std::string, Handler> kHandlers = {
        {"state.get", &StateGet},
        {"stats.get", &StatsGet},
        {"config.get", &ConfigGet},
        {"config.put", &ConfigPut},
        {"config.save", &ConfigSave},
        {"mapping.get", &MappingGet},
        {"mapping.put", &MappingPut},
        {"calibration.get", &CalibrationGet},
        {"calibration.put", &CalibrationPut},
        {"calibration.capture", &CalibrationCapture},
        {"calibration.solve", &CalibrationSolve},
        {"calibration.save", &CalibrationSave},
        {"init", &Init},
        {"estop", &EStop},
        {"resume", &Resume},
        {"clutch", &Clutch},
        {"record.start", &RecordStart},
        {"record.stop", &RecordStop},
        {"source.get", &SourceGet},
        {"source.put", &SourcePut},
        {"grasps.list", &GraspsList},
        {"grasps.save", &GraspsSave},
        {"grasps.get", &GraspsGet},
        {"grasps.delete", &GraspsDelete},
        {"grasps.trajectory", &GraspsTrajectory},
        {"grasps.execute", &GraspsExecute},
        {"grasps.cancel", &GraspsCancel},
    };
    return kHandlers;
  }

  static ServiceResult StateGet(TeleopSystem& s, const nlohmann::json&) {
    return ServiceResult::Ok(s.StateJson());
  }
  static ServiceResult StatsGet(TeleopSystem& s, const nlohmann::json&) {
    nlohmann::json stats = s.StatsJson();
    stats["histograms"] = s.publisher_.HistogramsJson();
    return ServiceResult::Ok(std::move(stats));
  }
  static ServiceResult ConfigGet(TeleopSystem& s, const nlohmann::json&) {
    return ServiceResult::Ok(s.pipeline_->GetConfig());
  }
  static ServiceResult ConfigPut(TeleopSystem& s, const nlohmann::json& args) {
    try {
      s.pipeline_->SetConfig(args);
    } catch (const std::invalid_argument& e) {
      return BadRequest(e);
    }
    return ServiceResult::Ok(s.pipeline_->GetConfig());
  }
  static ServiceResult ConfigSave(TeleopSystem& s, const nlohmann::json& args) {
    return s.SaveConfig(args);
  }
  static ServiceResult MappingGet(TeleopSystem& s, const nlohmann::json&) {
    return ServiceResult::Ok(s.pipeline_->GetMapping());
  }
  static ServiceResult MappingPut(TeleopSystem& s, const nlohmann::json& args) {
    try {
      s.pipeline_->SetMapping(args);
    } catch (const std::invalid_argument& e) {
      return BadRequest(e);
    }
    return ServiceResult::Ok(s.pipeline_->GetMapping());
  }
  static ServiceResult Init(TeleopSystem& s, const nlohmann::json&) {
    if (!s.pipeline_->calibrated()) {
      return ServiceResult::Error(409, "not_calibrated",
                                  "initialization needs a stereo calibration first");
    }
    if (!s.have_frame_)
      return ServiceResult::Error(409, "no_frames", "no frame has arrived from the source yet");
    s.pipeline_->StartInitialization();
    s.init_pending_ = false;
    return ServiceResult::Ok({{"started", true}});
  }
  static ServiceResult EStop(TeleopSystem& s, const nlohmann::json&) {
    s.pipeline_->EStop();
    return ServiceResult::Ok({{"estop", true}});
  }
  static ServiceResult Resume(TeleopSystem& s, const nlohmann::json&) {
    s.pipeline_->Resume();
    return ServiceResult::Ok({{"estop", false}});
  }
  static ServiceResult Clutch(TeleopSystem& s, const nlohmann::json& args) {
    if (!args.contains("engaged") || !args["engaged"].is_boolean()) {
      return ServiceResult::Error(400, "bad_request", "clutch needs {\"engaged\": true|false}");
    }
    s.pipeline_->SetClutch(args["engaged"].get<bool>());
    return ServiceResult::Ok({{"engaged", args["engaged"]}});
  }
  static ServiceResult RecordStart(TeleopSystem& s, const nlohmann::json& args) {
    if (!args.contains("dir") || !args["dir"].is_string()) {
      return ServiceResult::Error(400, "bad_request", "record.start needs {\"dir\": FOLDER}");
    }
    if (args.contains("mcap") && !args["mcap"].is_boolean())
      return ServiceResult::Error(400, "bad_request", "record.start: 'mcap' must be true or false");
    if (s.recorder_.recording())
      return ServiceResult::Error(409, "recording", "already recording into " + s.recorder_.dir());
    try {
      s.StartRecording(args["dir"].get<std::string>(), args.value("mcap", false));
    } catch (const std::runtime_error& e) {
      return ServiceResult::Error(400, "bad_request", e.what());
    }
    return ServiceResult::Ok(s.RecordJson());
  }
  static ServiceResult RecordStop(TeleopSystem& s, const nlohmann::json&) {
    s.StopRecording();
    return ServiceResult::Ok(s.RecordJson());
  }
  static ServiceResult SourceGet(TeleopSystem& s, const nlohmann::json&) {
    return ServiceResult::Ok({{"source", s.source_.spec()},
                              {"describe", s.source_.Describe()},
                              {"fps", s.source_.fps()}});
  }
  static ServiceResult SourcePut(TeleopSystem& s, const nlohmann::json& args) {
    return s.SetSource(args);
  }
  static ServiceResult GraspsList(TeleopSystem& s, const nlohmann::json&) { return s.ListGrasps(); }
  static ServiceResult GraspsSave(TeleopSystem& s, const nlohmann::json& args) {
    return s.SaveGrasp(args);
  }
  static ServiceResult GraspsGet(TeleopSystem& s, const nlohmann::json& args) {
    return s.GetGrasp(args);
  }
  static ServiceResult GraspsDelete(TeleopSystem& s, const nlohmann::json& args) {
    return s.DeleteGrasp(args);
  }
  static ServiceResult GraspsTrajectory(TeleopSystem& s, const nlohmann::json& args) {
    return s.PlanGrasp(args, false);
  }
  static ServiceResult GraspsExecute(TeleopSystem& s, const nlohmann::json& args) {
    return s.PlanGrasp(args, true);
  }
  static ServiceResult GraspsCancel(TeleopSystem& s, const nlohmann::json&) {
    return s.CancelGrasp();
  }
  static ServiceResult CalibrationGet(TeleopSystem& s, const nlohmann::json&) {
    return ServiceResult::Ok(s.CalibrationJson());
  }
  static ServiceResult CalibrationPut(TeleopSystem& s, const nlohmann::json& args) {
    if (!args.contains("yaml") || !args["yaml"].is_string()) {
      return ServiceResult::Error(400, "bad_request", "calibration.put needs the FileStorage text");
    }
    try {
      auto calibration = vision::LoadCalibrationFromString(args["yaml"].get<std::string>());
      if (s.have_frame_) vision::CheckImageSize(calibration, s.frame_.left.size());
      s.UseCalibration(std::move(calibration), "uploaded");
    } catch (const std::exception& e) {
      return ServiceResult::Error(400, "bad_calibration", e.what());
    }
    return ServiceResult::Ok(s.CalibrationJson());
  }
  static ServiceResult CalibrationCapture(TeleopSystem& s, const nlohmann::json&) {
    if (!s.have_frame_)
      return ServiceResult::Error(409, "no_frames", "no frame has arrived from the source yet");
    const vision::PairResult pair = s.calibrator_.AddPair(s.frame_.left, s.frame_.right);
    return ServiceResult::Ok({{"added", pair.added()},
                              {"reason", pair.reason},
                              {"pairs", s.calibrator_.pairs().size()},
                              {"coverage", CoverageJson(s.calibrator_.Coverage())}});
  }
  static ServiceResult CalibrationSolve(TeleopSystem& s, const nlohmann::json&) {
    if (static_cast<int>(s.calibrator_.pairs().size()) < vision::kMinCalibrationPairs) {
      return ServiceResult::Error(
          409, "too_few_pairs",
          "solve needs at least " + std::to_string(vision::kMinCalibrationPairs) +
              " board pairs, have " + std::to_string(s.calibrator_.pairs().size()));
    }
    std::optional<vision::CalibrationResult> solved;
    try {
      solved = s.calibrator_.SolveWithReport();
    } catch (const std::exception& e) {
      return ServiceResult::Error(422, "solve_failed", e.what());
    }
    const nlohmann::json report = CalibrationReportJson(solved->report);
    s.UseCalibration(std::move(solved->calibration), "solved");
    return ServiceResult::Ok({{"rms", s.calibration_->rms},
                              {"epipolar_error", s.calibration_->epipolar_error},
                              {"baseline_m", s.calibration_->BaselineM()},
                              {"pairs_used", s.calibration_->pairs_used},
                              {"report", report}});
  }
  static ServiceResult CalibrationSave(TeleopSystem& s, const nlohmann::json& args) {
    if (!s.calibration_)
      return ServiceResult::Error(409, "not_calibrated", "there is no calibration to save");
    std::string path = s.options_.calibration_path;
    if (args.contains("path")) {
      if (!args["path"].is_string())
        return ServiceResult::Error(400, "bad_request", "'path' must be a string");
      path = args["path"];
    }
    if (path.empty())
      return ServiceResult::Error(400, "bad_request",
                                  "no --calibration path: give {\"path\": FILE}");
    try {
      vision::SaveCalibration(*s.calibration_, path);
    } catch (const std::exception& e) {
      return ServiceResult::Error(500, "save_failed", e.what());
    }
    return ServiceResult::Ok({{"saved", path}});
  }
};

ServiceResult TeleopSystem::Execute(const std::string& name, const nlohmann::json& args) {
  const auto& handlers = ServiceHandlers::ByName();
  const auto handler = handlers.find(name);
  if (handler == handlers.end())
    return ServiceResult::Error(404, "unknown_service", "no service '" + name + "'");
  return handler->second(*this, args);
}

std::vector<std::string> TeleopSystem::HandledServices() {
  std::vector<std::string> names;
  for (const auto& [name, handler] : ServiceHandlers::ByName()) names.push_back(name);
  return names;
}

ServiceResult TeleopSystem::SetSource(const nlohmann::json& args) {
  if (!args.contains("source") || !args["source"].is_string()) {
    return ServiceResult::Error(400, "bad_request", "source.put needs {\"source\": SPEC}");
  }
  try {
    source_.Replace(args["source"].get<std::string>());
  } catch (const std::exception& e) {
    return BadRequest(e);
  }
  have_frame_ = false;
  if (calibration_origin_ != "file" && calibration_origin_ != "uploaded" &&
      calibration_origin_ != "solved") {
    if (auto known = source_.known_calibration()) UseCalibration(std::move(*known), "source");
  }
  return ServiceResult::Ok(
      {{"source", source_.spec()}, {"describe", source_.Describe()}, {"fps", source_.fps()}});
}

ServiceResult TeleopSystem::SaveConfig(const nlohmann::json& args) {
  std::string path = options_.config_path;
  if (args.is_object() && args.contains("path")) {
    if (!args["path"].is_string())
      return ServiceResult::Error(400, "bad_request", "'path' must be a string");
    path = args["path"];
    // An operator's path must name a JSON file: the token holder cannot overwrite e.g. a
    // dot-file or a key file of the server's user with the configuration.
    if (std::filesystem::path(path).extension() != ".json")
      return ServiceResult::Error(400, "bad_path", "'path' must name a .json file");
  }
  if (path.empty())
    return ServiceResult::Error(400, "bad_request", "no --config path: give {\"path\": FILE}");
  try {
    common::WriteFileAtomically(path, pipeline_->GetConfig().dump(2) + "\n");
  } catch (const std::exception& e) {
    return ServiceResult::Error(500, "save_failed", e.what());
  }
  return ServiceResult::Ok({{"saved", path}});
}

nlohmann::json TeleopSystem::CalibrationJson() const {
  nlohmann::json out = {{"calibrated", calibration_.has_value()},
                        {"origin", calibration_origin_},
                        {"path", options_.calibration_path},
                        {"capture",
                         {{"pairs", calibrator_.pairs().size()},
                          {"min_pairs", vision::kMinCalibrationPairs},
                          {"coverage", CoverageJson(calibrator_.Coverage())}}}};
  if (calibration_) {
    out["image_width"] = calibration_->image_size.width;
    out["image_height"] = calibration_->image_size.height;
    out["rms"] = calibration_->rms;
    out["epipolar_error"] = calibration_->epipolar_error;
    out["baseline_m"] = calibration_->BaselineM();
    out["pairs_used"] = calibration_->pairs_used;
    out["yaml"] = vision::CalibrationToString(*calibration_, "yaml");
  }
  return out;
}

}  // namespace teleop::server::app
