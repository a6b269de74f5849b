#include <filesystem>
#include <optional>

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

}  // namespace

ServiceResult TeleopSystem::Execute(const std::string& name, const nlohmann::json& args) {
  if (name == "state.get") return ServiceResult::Ok(StateJson());
  if (name == "stats.get") return ServiceResult::Ok(StatsJson());
  if (name == "config.get") return ServiceResult::Ok(pipeline_->GetConfig());
  if (name == "mapping.get") return ServiceResult::Ok(pipeline_->GetMapping());
  if (name == "config.put" || name == "mapping.put") {
    try {
      if (name == "config.put")
        pipeline_->SetConfig(args);
      else
        pipeline_->SetMapping(args);
    } catch (const std::invalid_argument& e) {
      return BadRequest(e);
    }
    return ServiceResult::Ok(name == "config.put" ? pipeline_->GetConfig()
                                                  : pipeline_->GetMapping());
  }
  if (name == "init") {
    if (!pipeline_->calibrated()) {
      return ServiceResult::Error(409, "not_calibrated",
                                  "initialization needs a stereo calibration first");
    }
    if (!have_frame_)
      return ServiceResult::Error(409, "no_frames", "no frame has arrived from the source yet");
    pipeline_->StartInitialization();
    init_pending_ = false;
    return ServiceResult::Ok({{"started", true}});
  }
  if (name == "estop") {
    pipeline_->EStop();
    return ServiceResult::Ok({{"estop", true}});
  }
  if (name == "resume") {
    pipeline_->Resume();
    return ServiceResult::Ok({{"estop", false}});
  }
  if (name == "clutch") {
    if (!args.contains("engaged") || !args["engaged"].is_boolean()) {
      return ServiceResult::Error(400, "bad_request", "clutch needs {\"engaged\": true|false}");
    }
    pipeline_->SetClutch(args["engaged"].get<bool>());
    return ServiceResult::Ok({{"engaged", args["engaged"]}});
  }
  if (name == "record.start") {
    if (!args.contains("dir") || !args["dir"].is_string()) {
      return ServiceResult::Error(400, "bad_request", "record.start needs {\"dir\": FOLDER}");
    }
    if (recorder_.recording())
      return ServiceResult::Error(409, "recording", "already recording into " + recorder_.dir());
    try {
      StartRecording(args["dir"].get<std::string>());
    } catch (const std::runtime_error& e) {
      return ServiceResult::Error(400, "bad_request", e.what());
    }
    return ServiceResult::Ok(recorder_.Json());
  }
  if (name == "record.stop") {
    StopRecording();
    return ServiceResult::Ok(recorder_.Json());
  }
  if (name == "source.get") {
    return ServiceResult::Ok({{"source", source_.spec()},
                              {"describe", source_.Describe()},
                              {"fps", source_.fps()}});
  }
  if (name == "source.put") return SetSource(args);
  if (name == "config.save") return SaveConfig(args);
  if (name.starts_with("calibration.")) return ExecuteCalibration(name, args);
  return ServiceResult::Error(404, "unknown_service", "no service '" + name + "'");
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

ServiceResult TeleopSystem::ExecuteCalibration(const std::string& name,
                                               const nlohmann::json& args) {
  if (name == "calibration.get") return ServiceResult::Ok(CalibrationJson());
  if (name == "calibration.put") {
    if (!args.contains("yaml") || !args["yaml"].is_string()) {
      return ServiceResult::Error(400, "bad_request", "calibration.put needs the FileStorage text");
    }
    try {
      auto calibration = vision::LoadCalibrationFromString(args["yaml"].get<std::string>());
      if (have_frame_) vision::CheckImageSize(calibration, frame_.left.size());
      UseCalibration(std::move(calibration), "uploaded");
    } catch (const std::exception& e) {
      return ServiceResult::Error(400, "bad_calibration", e.what());
    }
    return ServiceResult::Ok(CalibrationJson());
  }
  if (name == "calibration.capture") {
    if (!have_frame_)
      return ServiceResult::Error(409, "no_frames", "no frame has arrived from the source yet");
    const vision::PairResult pair = calibrator_.AddPair(frame_.left, frame_.right);
    return ServiceResult::Ok({{"added", pair.added()},
                              {"reason", pair.reason},
                              {"pairs", calibrator_.pairs().size()},
                              {"coverage", CoverageJson(calibrator_.Coverage())}});
  }
  if (name == "calibration.solve") {
    if (static_cast<int>(calibrator_.pairs().size()) < vision::kMinCalibrationPairs) {
      return ServiceResult::Error(
          409, "too_few_pairs",
          "solve needs at least " + std::to_string(vision::kMinCalibrationPairs) +
              " board pairs, have " + std::to_string(calibrator_.pairs().size()));
    }
    std::optional<vision::StereoCalibration> solved;
    try {
      solved = calibrator_.Solve();
    } catch (const std::exception& e) {
      return ServiceResult::Error(422, "solve_failed", e.what());
    }
    UseCalibration(std::move(*solved), "solved");
    return ServiceResult::Ok({{"rms", calibration_->rms},
                              {"epipolar_error", calibration_->epipolar_error},
                              {"baseline_m", calibration_->BaselineM()},
                              {"pairs_used", calibration_->pairs_used}});
  }
  if (name == "calibration.save") {
    if (!calibration_)
      return ServiceResult::Error(409, "not_calibrated", "there is no calibration to save");
    std::string path = options_.calibration_path;
    if (args.contains("path")) {
      if (!args["path"].is_string())
        return ServiceResult::Error(400, "bad_request", "'path' must be a string");
      path = args["path"];
    }
    if (path.empty())
      return ServiceResult::Error(400, "bad_request",
                                  "no --calibration path: give {\"path\": FILE}");
    try {
      vision::SaveCalibration(*calibration_, path);
    } catch (const std::exception& e) {
      return ServiceResult::Error(500, "save_failed", e.what());
    }
    return ServiceResult::Ok({{"saved", path}});
  }
  return ServiceResult::Error(404, "unknown_service", "no service '" + name + "'");
}

}  // namespace teleop::server::app
