#include "server/app/teleop_system.h"

#include <filesystem>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "server/app/board_preview.h"
#include "server/app/config.h"
#include "common/steady_clock.h"

namespace teleop::server::app {

namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

TeleopSystem::TeleopSystem(SystemOptions options, Publisher& publisher)
    : options_(std::move(options)), publisher_(publisher) {
  const TeleopConfig config =
      options_.config_path.empty() ? DefaultConfig() : LoadConfigFile(options_.config_path);
  source_ = vision::OpenSource(options_.source, true);
  source_spec_ = options_.source;
  if (!options_.calibration_path.empty() && std::filesystem::exists(options_.calibration_path)) {
    calibration_ = vision::LoadCalibration(options_.calibration_path);
    calibration_origin_ = "file";
  } else if (auto known = source_->known_calibration()) {
    calibration_ = std::move(known);
    calibration_origin_ = "source";
  }
  pipeline_ = Pipeline::Create(options_.urdf_path, calibration_, config);
  if (!options_.robot_spec.empty()) robot_ = OpenRobotOutput(options_.robot_spec);
  if (!options_.record_dir.empty()) StartRecording(options_.record_dir);
  init_pending_ = options_.auto_init;
}

TeleopSystem::~TeleopSystem() { Stop(); }

void TeleopSystem::Start() {
  std::lock_guard lock(mutex_);
  if (running_) return;
  running_ = true;
  stop_ = false;
  thread_ = std::thread([this] { Loop(); });
}

void TeleopSystem::Stop() {
  {
    std::lock_guard lock(mutex_);
    if (!running_) return;
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  std::lock_guard lock(mutex_);
  running_ = false;
  for (auto& command : commands_) {
    command->promise.set_value(ServiceResult::Error(503, "stopping", "the server is stopping"));
  }
  commands_.clear();
  StopRecording();
}

ServiceResult TeleopSystem::Call(const std::string& name, const nlohmann::json& args) {
  auto command = std::make_shared<Command>();
  command->name = name;
  command->args = args;
  auto future = command->promise.get_future();
  {
    std::lock_guard lock(mutex_);
    if (!running_ || stop_)
      return ServiceResult::Error(503, "not_running", "the pipeline is not running");
    commands_.push_back(command);
  }
  wake_.notify_all();
  const auto timeout = name == "calibration.solve" ? options_.solve_timeout : options_.call_timeout;
  if (future.wait_for(timeout) != std::future_status::ready) {
    return ServiceResult::Error(503, "busy", "the pipeline did not answer '" + name + "' in time");
  }
  return future.get();
}

void TeleopSystem::RunCommands() {
  std::deque<std::shared_ptr<Command>> batch;
  {
    std::lock_guard lock(mutex_);
    batch.swap(commands_);
  }
  for (auto& command : batch) {
    ServiceResult result;
    try {
      result = Execute(command->name, command->args);
    } catch (const std::exception& e) {
      result = ServiceResult::Error(500, "internal", e.what());
    }
    command->promise.set_value(std::move(result));
  }
}

bool TeleopSystem::Paced() const {
  return source_ && source_->fps() > 0 && !source_spec_.starts_with("cameras:") &&
         !source_spec_.starts_with("sbs:");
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
  last_frame_time_ = next_due_ = last_camera_ = last_stats_ = fps_window_ = Clock::now();
  while (true) {
    {
      std::unique_lock lock(mutex_);
      const auto due = Paced() ? next_due_ : Clock::now();
      wake_.wait_until(lock, due, [this] { return stop_ || !commands_.empty(); });
      if (stop_) break;
    }
    RunCommands();
    const auto now = Clock::now();
    if (now - last_stats_ >= std::chrono::seconds(1))
      Guarded("stats", [&] { PublishStats(last_stamp_ns_); });
    if (now - last_frame_time_ >= options_.stale_after) {
      // No frame for a while: let the pipeline hold and report it.
      Guarded("tick", [&] { PublishResult(pipeline_->Tick(common::SteadyNowNs())); });
      last_frame_time_ = now;
    }
    if (Paced() && now < next_due_) continue;
    vision::FrameStatus status = vision::FrameStatus::kNotReady;
    if (source_) {
      try {
        status = source_->Next(frame_);
      } catch (const std::exception& e) {
        status = vision::FrameStatus::kFailed;
        source_error_ = std::string("the source threw: ") + e.what();
      }
    }
    if (status == vision::FrameStatus::kFrame) {
      if (Paced())
        next_due_ = std::max(
            next_due_ + std::chrono::nanoseconds(static_cast<int64_t>(1e9 / source_->fps())),
            now - std::chrono::milliseconds(100));
      Guarded("frame", [&] { OnFrame(frame_); });
      continue;
    }
    if (status == vision::FrameStatus::kFailed || status == vision::FrameStatus::kEnd)
      OnSourceTrouble(status);
    std::unique_lock lock(mutex_);
    wake_.wait_for(
        lock,
        std::chrono::milliseconds(status == vision::FrameStatus::kNotReady && source_ ? 1 : 20),
        [this] { return stop_ || !commands_.empty(); });
  }
}

void TeleopSystem::OnFrame(vision::StereoFrame& frame) {
  if (source_state_ != "ok") {
    if (source_state_ != "starting")
      std::cerr << "serve: " << source_->Describe() << ": frames again\n";
    source_state_ = "ok";
    source_failures_ = 0;
    reopen_backoff_ = std::chrono::milliseconds(0);
  }
  RebaseStamp(frame);
  have_frame_ = true;
  last_frame_time_ = Clock::now();
  if (init_pending_ && pipeline_->calibrated()) {
    pipeline_->StartInitialization();
    init_pending_ = false;
  }
  const FrameResult result = pipeline_->Process(frame);
  ++frames_;
  ++fps_frames_;
  if (!result.vision_error.empty()) ++vision_errors_;
  if (options_.frame_hook) options_.frame_hook(frame);
  if (recorder_.recording() && !recorder_.Write(frame, TrackLine(result))) {
    std::cerr << "serve: recording stopped: " << recorder_.last_error() << "\n";
    StopRecording();
  }
  if (robot_) robot_->Send(CommandFrom(result));
  last_timings_ = TimingsJson(result.timings);
  AccumulateTruthError(frame, result);
  PublishResult(result);
  PublishCameras(frame);
}

void TeleopSystem::AccumulateTruthError(const vision::StereoFrame& frame,
                                        const FrameResult& result) {
  if (!frame.truth) return;
  for (const auto& tip : result.fingertips) {
    const auto truth = frame.truth->find(tip.finger);
    if (!tip.detected || truth == frame.truth->end()) continue;
    double squared = 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      const double d = tip.position_m[axis] - truth->second[axis];
      squared += d * d;
    }
    const double error_m = std::sqrt(squared);
    truth_error_sum_m_ += error_m;
    truth_error_max_m_ = std::max(truth_error_max_m_, error_m);
    ++truth_error_samples_;
  }
}

void TeleopSystem::PublishResult(const FrameResult& result) {
  const int64_t stamp = result.stamp_ns;
  last_stamp_ns_ = stamp;
  last_joint_state_ = JointStatesMsg(result);
  last_status_ = StatusMsg(result);
  last_status_["source"] = SourceJson();
  std::vector<Publisher::Message> messages = {{"/hand/joint_states", last_joint_state_},
                                               {"/status", last_status_},
                                               {"/scene", SceneMsg(result.mapping.scene)}};
  if (!result.from_tick)
    messages.push_back(
        {"/vision/markers", MarkersMsg(result, FingerMarkers(pipeline_->config()))});
  publisher_.PublishFrame(messages, stamp);  // each client gets the frame's messages in one write
}

void TeleopSystem::PublishCameras(const vision::StereoFrame& frame) {
  // Live board detection for the calibration wizard, on its own worker thread; one per
  // pipeline thread, so it is joined when this loop's thread ends (Stop()).
  thread_local BoardPreview board_preview;
  board_preview.Offer(frame, calibrator_.board(), publisher_);
  const auto now = Clock::now();
  if (options_.camera_rate_hz <= 0 ||
      now - last_camera_ < std::chrono::duration<double>(1.0 / options_.camera_rate_hz)) {
    return;
  }
  for (const auto& [camera, image] :
       {std::pair<std::string, const cv::Mat*>{"left", &frame.left},
        std::pair<std::string, const cv::Mat*>{"right", &frame.right}}) {
    if (image->empty() || !publisher_.HasSubscribers("/camera/" + camera)) continue;
    cv::Mat small;
    const double scale = std::min(1.0, static_cast<double>(options_.camera_width_px) / image->cols);
    cv::resize(*image, small, cv::Size(), scale, scale, cv::INTER_AREA);
    std::vector<unsigned char> jpeg;
    cv::imencode(".jpg", small, jpeg, {cv::IMWRITE_JPEG_QUALITY, 75});
    publisher_.PublishImage(camera, std::string(jpeg.begin(), jpeg.end()), frame.stamp_ns);
  }
  last_camera_ = now;
}

void TeleopSystem::PublishStats(int64_t stamp_ns) {
  const auto now = Clock::now();
  const double seconds = std::chrono::duration<double>(now - fps_window_).count();
  if (seconds > 0) fps_ = fps_frames_ / seconds;
  fps_frames_ = 0;
  fps_window_ = last_stats_ = now;
  nlohmann::json stats = StatsJson();
  nlohmann::json network = publisher_.NetworkStats();
  nlohmann::json clients = nlohmann::json::array();
  for (const auto& one : network["per_client"]) {
    clients.push_back({{"id", one["id"]},
                       {"role", one["role"]},
                       {"drops", one["drops"]},
                       {"queued", one["queued"]}});
  }
  network["per_client"] = std::move(clients);
  stats["network"] = std::move(network);
  publisher_.Publish("/stats", stats, stamp_ns);
  truth_error_sum_m_ = truth_error_max_m_ = 0.0;
  truth_error_samples_ = 0;
}

nlohmann::json TeleopSystem::StatsJson() const {
  nlohmann::json stats = {{"fps", fps_},
                          {"frames", frames_.load()},
                          {"source_fps", source_ ? source_->fps() : 0.0},
                          {"timings_us", last_timings_},
                          {"frame_errors", frame_errors_.load()},
                          {"last_frame_error", last_frame_error_},
                          {"vision_errors", vision_errors_},
                          {"source_state", source_state_},
                          {"source_failures", source_failures_},
                          {"source_reopens", source_reopens_},
                          {"recording", recorder_.recording()},
                          {"recorded_frames", recorder_.frames()}};
  if (robot_) stats["robot"] = {{"sent", robot_->sent()}, {"errors", robot_->errors()}};
  if (truth_error_samples_ > 0) {
    stats["truth_error_mm"] = {{"mean", 1000.0 * truth_error_sum_m_ / truth_error_samples_},
                               {"max", 1000.0 * truth_error_max_m_},
                               {"samples", truth_error_samples_}};
  }
  return stats;
}

nlohmann::json TeleopSystem::StateJson() const {
  return {{"source", source_spec_},     {"frames", frames_.load()},
          {"stamp_ns", last_stamp_ns_}, {"calibrated", pipeline_->calibrated()},
          {"status", last_status_},     {"joint_state", last_joint_state_},
          {"record", recorder_.Json()}, {"source_error", source_error_}};
}

}  // namespace teleop::server::app
