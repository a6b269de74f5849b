#include "server/app/teleop_system.h"

#include <filesystem>
#include <iostream>

#include "common/steady_clock.h"
#include "server/app/config.h"

namespace teleop::server::app {

namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

TeleopSystem::TeleopSystem(SystemOptions options, Publisher& publisher)
    : options_(std::move(options)),
      source_(options_.source, {options_.reopen_backoff, options_.max_reopen_backoff}),
      tee_(publisher, [this] { return publisher_.epoch_offset_ns(); }),
      publisher_(tee_, {options_.camera_rate_hz, options_.camera_width_px}),
      grasps_(options_.grasps_dir) {
  const TeleopConfig config =
      options_.config_path.empty() ? DefaultConfig() : LoadConfigFile(options_.config_path);
  if (!options_.calibration_path.empty() && std::filesystem::exists(options_.calibration_path)) {
    calibration_ = vision::LoadCalibration(options_.calibration_path);
    calibration_origin_ = "file";
  } else if (auto known = source_.known_calibration()) {
    calibration_ = std::move(known);
    calibration_origin_ = "source";
  }
  pipeline_ = Pipeline::Create(options_.urdf_path, calibration_, config);
  pipeline_->SetAsynchronousQuality(true);  // Qhull's 6-D hulls stay off the frame loop
  CheckRobotOutputJoints(config.robot_output, pipeline_->model());
  if (!options_.robot_spec.empty())
    robot_ = OpenRobotOutput(options_.robot_spec, config.robot_output, options_.ws_link_factory);
  if (!options_.record_dir.empty()) StartRecording(options_.record_dir, options_.record_mcap);
  init_pending_ = options_.auto_init;
}

TeleopSystem::~TeleopSystem() { Stop(); }

void TeleopSystem::Start() {
  std::lock_guard lock(thread_mutex_);
  if (running_) return;
  running_ = true;
  commands_.Open();
  thread_ = std::thread([this] { Loop(); });
}

void TeleopSystem::Stop() {
  std::lock_guard lock(thread_mutex_);
  if (!running_) return;
  commands_.Close();
  thread_.join();
  running_ = false;
  StopRecording();
}

ServiceResult TeleopSystem::Call(const std::string& name, const nlohmann::json& args) {
  const auto timeout = name == "calibration.solve" ? options_.solve_timeout : options_.call_timeout;
  return commands_.Call(name, args, timeout);
}

template <class Step>
void TeleopSystem::Guarded(const char* what, Step&& step) {
  try {
    step();
  } catch (const std::exception& e) {
    last_frame_error_ = std::string(what) + ": " + e.what();
    // Logged, counted, and the loop goes on with the next frame (rate-limited log).
    const int64_t count = ++frame_errors_;
    if (count <= 10 || count % 100 == 0)
      std::cerr << "serve: error #" << count << " in " << last_frame_error_ << "\n";
  }
}

void TeleopSystem::Loop() {
  last_frame_time_ = Clock::now();
  source_.StartPacing(last_frame_time_);
  while (true) {
    commands_.WaitUntil(source_.Paced() ? source_.next_due() : Clock::now());
    if (commands_.closed()) break;
    commands_.RunPending([this](const std::string& name, const nlohmann::json& args) {
      return Execute(name, args);
    });
    const auto now = Clock::now();
    if (publisher_.StatsDue(now)) Guarded("stats", [&] { publisher_.PublishStats(StatsJson()); });
    if (now - last_frame_time_ >= options_.stale_after) {
      // No frame for a while: let the pipeline hold and report it.
      Guarded("tick", [&] { PublishResult(pipeline_->Tick(common::SteadyNowNs())); });
      last_frame_time_ = now;
    }
    if (source_.Paced() && now < source_.next_due()) continue;
    const vision::FrameStatus status = source_.Next(frame_);
    if (status == vision::FrameStatus::kFrame) {
      Guarded("frame", [&] { OnFrame(frame_); });
      continue;
    }
    // Nothing to do until the next frame could be there: poll a live source briefly.
    const auto pause = std::chrono::milliseconds(status == vision::FrameStatus::kNotReady ? 1 : 20);
    commands_.WaitUntil(Clock::now() + pause);
  }
}

void TeleopSystem::OnFrame(vision::StereoFrame& frame) {
  have_frame_ = true;
  last_frame_time_ = Clock::now();
  if (init_pending_ && pipeline_->calibrated()) {
    pipeline_->StartInitialization();
    init_pending_ = false;
  }
  const FrameResult result = pipeline_->Process(frame);
  ++frames_;
  limit_violations_ += result.mapping.limit_violations;
  if (!result.vision_error.empty()) ++vision_errors_;
  if (options_.frame_hook) options_.frame_hook(frame);
  if (recorder_.recording() && !recorder_.Write(frame, TrackLine(result))) {
    std::cerr << "serve: recording stopped: " << recorder_.last_error() << "\n";
    StopRecording();
  }
  if (robot_) robot_->Send(CommandFrom(result));
  publisher_.CountFrame(frame, result);
  PublishResult(result);
  publisher_.PublishCameras(frame, calibrator_.board(), calibration_ ? &*calibration_ : nullptr);
}

void TeleopSystem::PublishResult(const FrameResult& result) {
  publisher_.PublishResult(result, SourceJson(), FingerMarkers(pipeline_->config()),
                           robot_ ? robot_->Json() : nlohmann::json(nullptr));
}

nlohmann::json TeleopSystem::StatsJson() const {
  nlohmann::json stats = {{"frames", frames_.load()},
                          {"source_fps", source_.fps()},
                          {"frame_errors", frame_errors_.load()},
                          {"last_frame_error", last_frame_error_},
                          {"vision_errors", vision_errors_},
                          {"limit_violations", limit_violations_},
                          {"source_state", source_.state()},
                          {"source_failures", source_.failures()},
                          {"source_reopens", source_.reopens()},
                          {"recording", recorder_.recording()},
                          {"recorded_frames", recorder_.frames()},
                          {"camera_skew", source_.SkewJson()}};
  stats.update(publisher_.WindowJson());
  if (robot_) stats["robot"] = robot_->Json();
  return stats;
}

nlohmann::json TeleopSystem::StateJson() const {
  return {{"source", source_.spec()},
          {"frames", frames_.load()},
          {"stamp_ns", publisher_.last_stamp_ns()},
          {"calibrated", pipeline_->calibrated()},
          {"status", publisher_.last_status()},
          {"joint_state", publisher_.last_joint_state()},
          {"record", RecordJson()},
          {"source_error", source_.error()},
          {"scene_geometry", pipeline_->mapper().scene().geometry()
                                 ? SceneGeometryJson(*pipeline_->mapper().scene().geometry())
                                 : nlohmann::json(nullptr)}};
}

}  // namespace teleop::server::app
