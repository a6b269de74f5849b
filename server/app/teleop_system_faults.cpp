#include <algorithm>
#include <filesystem>
#include <iostream>

#include "server/app/teleop_system.h"

namespace teleop::server::app {

namespace {
using Clock = std::chrono::steady_clock;
}  // namespace

void TeleopSystem::OnSourceTrouble(vision::FrameStatus status) {
  const auto now = Clock::now();
  const bool ended = status == vision::FrameStatus::kEnd;
  if (ended) {
    if (source_state_ != "ended")
      std::cerr << "serve: " << source_->Describe() << ": no more frames; holding\n";
    source_state_ = "ended";
    source_error_ = "the source has no more frames";
    return;
  }
  if (source_ && !source_->last_error().empty()) source_error_ = source_->last_error();
  if (source_error_.empty()) source_error_ = "the source failed";
  if (source_state_ != "failed") {
    source_state_ = "failed";
    if (reopen_backoff_.count() == 0) reopen_backoff_ = options_.reopen_backoff;
    next_reopen_ = now + reopen_backoff_;
  }
  if (++source_failures_ % 50 == 1)
    std::cerr << "serve: " << (source_ ? source_->Describe() : source_spec_) << ": "
              << source_error_ << "\n";
  if (now >= next_reopen_) TryReopenSource();
}

void TeleopSystem::TryReopenSource() {
  // Reopening runs on the pipeline thread: a device or folder, never the network.
  ++source_reopens_;
  try {
    source_ = vision::OpenSource(source_spec_, true);
    std::cerr << "serve: reopened " << source_->Describe() << "\n";
    reopen_error_.clear();
    next_due_ = Clock::now();
  } catch (const std::exception& e) {
    reopen_error_ = std::string("reopen failed: ") + e.what();
  }
  reopen_backoff_ = std::min(options_.max_reopen_backoff, 2 * reopen_backoff_);
  next_reopen_ = Clock::now() + reopen_backoff_;
}

void TeleopSystem::RebaseStamp(vision::StereoFrame& frame) {
  int64_t stamp = 0;
  bool overflow = __builtin_add_overflow(frame.stamp_ns, stamp_offset_ns_, &stamp);
  if (!overflow && have_source_stamp_ && stamp <= last_source_stamp_ns_) {
    // A reopened or changed source starts its clock again: continue after the last stamp,
    // one frame period later (at most 1 s).
    const double fps = source_ && source_->fps() > 0 ? source_->fps() : 30.0;
    const auto period = static_cast<int64_t>(1e9 / std::max(fps, 1.0));
    overflow = __builtin_add_overflow(last_source_stamp_ns_, period, &stamp) ||
               __builtin_sub_overflow(stamp, frame.stamp_ns, &stamp_offset_ns_);
  }
  if (overflow) {
    // Only after ~292 years of stamps, or a source's absurd ones: start again at its own.
    std::cerr << "serve: frame stamps overflow; they start again at the source's\n";
    stamp_offset_ns_ = 0;
    stamp = frame.stamp_ns;
  }
  frame.stamp_ns = stamp;
  last_source_stamp_ns_ = stamp;
  have_source_stamp_ = true;
}

void TeleopSystem::StartRecording(const std::string& dir) {
  recorder_.Start(dir);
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
}

nlohmann::json TeleopSystem::SourceJson() const {
  std::string error = source_error_;
  if (!reopen_error_.empty()) error += (error.empty() ? "" : "; ") + reopen_error_;
  return {{"spec", source_spec_},
          {"state", source_state_},
          {"error", source_state_ == "ok" || error.empty() ? nlohmann::json(nullptr)
                                                           : nlohmann::json(error)},
          {"reopens", source_reopens_},
          {"frame_errors", frame_errors_.load()}};
}

}  // namespace teleop::server::app
