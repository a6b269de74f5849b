#include "server/app/source_supervisor.h"

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <vector>

namespace teleop::server::app {

SourceSupervisor::SourceSupervisor(const std::string& spec, ReopenPolicy policy)
    : policy_(policy), source_(vision::OpenSource(spec, true)), spec_(spec) {}

void SourceSupervisor::Replace(const std::string& spec) {
  auto source = vision::OpenSource(spec, true);
  source_ = std::move(source);
  spec_ = spec;
  state_ = "starting";
  error_.clear();
  reopen_error_.clear();
  failures_ = 0;
  backoff_ = std::chrono::milliseconds(0);
  next_due_ = Clock::now();
}

bool SourceSupervisor::Paced() const {
  return source_ && source_->fps() > 0 && !spec_.starts_with("cameras:") &&
         !spec_.starts_with("sbs:");
}

vision::FrameStatus SourceSupervisor::Next(vision::StereoFrame& frame) {
  if (!source_) return vision::FrameStatus::kNotReady;
  const auto now = Clock::now();
  vision::FrameStatus status;
  // Sources that deliver no encoded images leave these alone: never keep a former source's.
  frame.left_encoded = {};
  frame.right_encoded = {};
  try {
    status = source_->Next(frame);
  } catch (const std::exception& e) {
    // A source's own failure, reported like any other (a driver may throw).
    status = vision::FrameStatus::kFailed;
    error_ = std::string("the source threw: ") + e.what();
  }
  if (status == vision::FrameStatus::kFrame) OnFrame(frame, now);
  if (status == vision::FrameStatus::kFailed || status == vision::FrameStatus::kEnd)
    OnTrouble(status);
  return status;
}

void SourceSupervisor::OnFrame(vision::StereoFrame& frame, Clock::time_point now) {
  if (Paced()) {
    next_due_ =
        std::max(next_due_ + std::chrono::nanoseconds(static_cast<int64_t>(1e9 / source_->fps())),
                 now - std::chrono::milliseconds(100));
  }
  if (state_ != "ok") {
    if (state_ != "starting") std::cerr << "serve: " << source_->Describe() << ": frames again\n";
    state_ = "ok";
    failures_ = 0;
    backoff_ = std::chrono::milliseconds(0);
  }
  RebaseStamp(frame);
  MeasureSkew(frame);
}

void SourceSupervisor::MeasureSkew(const vision::StereoFrame& frame) {
  skews_ns_.push_back(frame.skew_ns);
  if (previous_stamp_ns_ >= 0 && frame.stamp_ns > previous_stamp_ns_)
    periods_ns_.push_back(frame.stamp_ns - previous_stamp_ns_);
  previous_stamp_ns_ = frame.stamp_ns;
  while (skews_ns_.size() > kSkewWindow) skews_ns_.pop_front();
  while (periods_ns_.size() > kSkewWindow) periods_ns_.pop_front();
  const nlohmann::json skew = SkewJson();
  if (!skew["warning"].is_null() && !skew_warned_)
    std::cerr << "serve: " << skew["warning"].get<std::string>() << "\n";
  skew_warned_ = !skew["warning"].is_null();
}

nlohmann::json SourceSupervisor::SkewJson() const {
  nlohmann::json out = {{"last_ms", nullptr},
                        {"max_abs_ms", nullptr},
                        {"period_ms", nullptr},
                        {"fraction", nullptr},
                        {"warn_fraction", kSkewWarnFraction},
                        {"warning", nullptr}};
  if (skews_ns_.empty() || periods_ns_.empty()) return out;
  int64_t max_abs = 0;
  for (const int64_t skew : skews_ns_) max_abs = std::max(max_abs, skew < 0 ? -skew : skew);
  // The median interval: a dropped frame or a reopen does not change the period.
  std::vector<int64_t> periods(periods_ns_.begin(), periods_ns_.end());
  std::nth_element(periods.begin(), periods.begin() + periods.size() / 2, periods.end());
  const double period_ms = 1e-6 * static_cast<double>(periods[periods.size() / 2]);
  const double max_abs_ms = 1e-6 * static_cast<double>(max_abs);
  out["last_ms"] = 1e-6 * static_cast<double>(skews_ns_.back());
  out["max_abs_ms"] = max_abs_ms;
  out["period_ms"] = period_ms;
  out["fraction"] = max_abs_ms / period_ms;
  if (max_abs_ms > kSkewWarnFraction * period_ms) {
    char text[400];
    std::snprintf(text, sizeof(text),
                  "the cameras expose up to %.1f ms apart (%.0f %% of the %.1f ms frame period): "
                  "fast fingertips are extrapolated across the skew; synchronise the cameras "
                  "(hardware trigger or one stereo device) for the best depth",
                  max_abs_ms, 100.0 * max_abs_ms / period_ms, period_ms);
    out["warning"] = text;
  }
  return out;
}

void SourceSupervisor::OnTrouble(vision::FrameStatus status) {
  const auto now = Clock::now();
  if (status == vision::FrameStatus::kEnd) {
    if (state_ != "ended")
      std::cerr << "serve: " << source_->Describe() << ": no more frames; holding\n";
    state_ = "ended";
    error_ = "the source has no more frames";
    return;
  }
  if (!source_->last_error().empty()) error_ = source_->last_error();
  if (error_.empty()) error_ = "the source failed";
  if (state_ != "failed") {
    state_ = "failed";
    if (backoff_.count() == 0) backoff_ = policy_.backoff;
    next_reopen_ = now + backoff_;
  }
  if (++failures_ % 50 == 1)
    std::cerr << "serve: " << source_->Describe() << ": " << error_ << "\n";
  if (now >= next_reopen_) TryReopen();
}

void SourceSupervisor::TryReopen() {
  // Reopening runs on the pipeline thread: a device or folder, never the network.
  ++reopens_;
  try {
    source_ = vision::OpenSource(spec_, true);
    std::cerr << "serve: reopened " << source_->Describe() << "\n";
    reopen_error_.clear();
    next_due_ = Clock::now();
  } catch (const std::exception& e) {
    reopen_error_ = std::string("reopen failed: ") + e.what();
  }
  backoff_ = std::min(policy_.max_backoff, 2 * backoff_);
  next_reopen_ = Clock::now() + backoff_;
}

void SourceSupervisor::RebaseStamp(vision::StereoFrame& frame) {
  int64_t stamp = 0;
  bool overflow = __builtin_add_overflow(frame.stamp_ns, stamp_offset_ns_, &stamp);
  if (!overflow && have_stamp_ && stamp <= last_stamp_ns_) {
    // A reopened or changed source starts its clock again: continue after the last stamp,
    // one frame period later (at most 1 s).
    const double fps = source_->fps() > 0 ? source_->fps() : 30.0;
    const auto period = static_cast<int64_t>(1e9 / std::max(fps, 1.0));
    overflow = __builtin_add_overflow(last_stamp_ns_, period, &stamp) ||
               __builtin_sub_overflow(stamp, frame.stamp_ns, &stamp_offset_ns_);
  }
  if (overflow) {
    // Only after ~292 years of stamps, or a source's absurd ones: start again at its own.
    std::cerr << "serve: frame stamps overflow; they start again at the source's\n";
    stamp_offset_ns_ = 0;
    stamp = frame.stamp_ns;
  }
  frame.stamp_ns = stamp;
  last_stamp_ns_ = stamp;
  have_stamp_ = true;
}

std::optional<vision::StereoCalibration> SourceSupervisor::known_calibration() const {
  return source_->known_calibration();
}

std::string SourceSupervisor::Describe() const { return source_->Describe(); }

double SourceSupervisor::fps() const { return source_->fps(); }

nlohmann::json SourceSupervisor::Json() const {
  std::string error = error_;
  if (!reopen_error_.empty()) error += (error.empty() ? "" : "; ") + reopen_error_;
  return {
      {"spec", spec_},
      {"state", state_},
      {"error", state_ == "ok" || error.empty() ? nlohmann::json(nullptr) : nlohmann::json(error)},
      {"reopens", reopens_}};
}

}  // namespace teleop::server::app
