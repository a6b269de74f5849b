#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "server/app/teleop_system.h"

namespace teleop::server::app {

void TeleopSystem::StartRecording(const std::string& dir, bool mcap) {
  const std::string mcap_path = (std::filesystem::path(dir) / "recording.mcap").string();
  if (mcap && !dir.empty() && std::filesystem::exists(mcap_path))
    throw std::runtime_error("record: '" + mcap_path + "' exists already");
  recorder_.Start(dir);
  if (mcap) {
    try {
      mcap_ = std::make_unique<McapRecording>(mcap_path);
    } catch (const std::runtime_error&) {
      recorder_.Stop();
      throw;
    }
    tee_.set_recording(mcap_.get());
  } else {
    mcap_.reset();
  }
  // The replay starts without image tracks (a full-frame search): so does the live run.
  pipeline_->RestartTracking();
  RecordCalibration();
  if (!recorder_.StartReplayLog(pipeline_->journal().Header(), pipeline_->journal().lines())) {
    std::cerr << "serve: recording without a replay log: " << recorder_.last_error() << "\n";
  }
  pipeline_->journal().set_sink(
      [this](const nlohmann::json& entry) { recorder_.AppendReplay(entry); });
}

void TeleopSystem::UseCalibration(vision::StereoCalibration calibration, std::string origin) {
  pipeline_->SetCalibration(calibration);
  calibration_ = std::move(calibration);
  calibration_origin_ = std::move(origin);
  RecordCalibration();
}

void TeleopSystem::RecordCalibration() {
  if (!recorder_.recording() || !calibration_) return;
  const std::string path = (std::filesystem::path(recorder_.dir()) / "stereo.yml").string();
  try {
    vision::SaveCalibration(*calibration_, path);
  } catch (const std::exception& e) {
    std::cerr << "serve: recording without its calibration: " << e.what() << "\n";
  }
}

void TeleopSystem::StopRecording() {
  pipeline_->journal().set_sink(nullptr);
  recorder_.Stop();
  tee_.set_recording(nullptr);
  if (mcap_) mcap_->Close();
}

nlohmann::json TeleopSystem::RecordJson() const {
  nlohmann::json record = recorder_.Json();
  record["mcap"] = mcap_ ? mcap_->Json() : nlohmann::json(nullptr);
  return record;
}

nlohmann::json TeleopSystem::SourceJson() const {
  nlohmann::json source = source_.Json();
  source["frame_errors"] = frame_errors_.load();
  return source;
}

}  // namespace teleop::server::app
