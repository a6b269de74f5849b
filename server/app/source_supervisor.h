#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "vision/stereo_calibration.h"
#include "vision/stereo_frame.h"

namespace teleop::server::app {

/// How a failing source is reopened: after `backoff`, doubling after each failed reopen up
/// to `max_backoff`, and from the start again once frames flow.
struct ReopenPolicy {
  std::chrono::milliseconds backoff{500};
  std::chrono::milliseconds max_backoff{5000};
};

/// The frame source of a running system and everything about keeping it alive: pacing of
/// finite sources at their frame rate, reopening a failed one with backoff, reporting its
/// state, and capture stamps that keep increasing across a reopen or a change of source.
/// Used from one thread (the pipeline's).
class SourceSupervisor {
 public:
  using Clock = std::chrono::steady_clock;

  /// Opens `spec` (looping, as `serve` plays it). Throws std::invalid_argument /
  /// std::runtime_error with a clear message on a bad spec or a missing device.
  SourceSupervisor(const std::string& spec, ReopenPolicy policy);

  /// Replaces the source by `spec`; on a bad spec it throws and nothing changes.
  void Replace(const std::string& spec);

  /// Whether frames are due at the source's own rate (recorded and synthetic sources;
  /// live cameras deliver at theirs).
  bool Paced() const;
  /// When the next frame is due (Paced sources only).
  Clock::time_point next_due() const { return next_due_; }
  /// Starts pacing from `now` (the frame loop starting).
  void StartPacing(Clock::time_point now) { next_due_ = now; }

  /// Reads the next frame. On kFrame the stamp is rebased (increasing across reopens);
  /// on kFailed or kEnd the trouble is reported and a failed source reopened when due.
  vision::FrameStatus Next(vision::StereoFrame& frame);

  /// The source's exact calibration, if it knows one (synthetic).
  std::optional<vision::StereoCalibration> known_calibration() const;

  const std::string& spec() const { return spec_; }
  std::string Describe() const;
  double fps() const;
  /// "starting", "ok", "failed" or "ended".
  const std::string& state() const { return state_; }
  /// Why the source is not delivering (empty while it is).
  const std::string& error() const { return error_; }
  int64_t failures() const { return failures_; }
  int64_t reopens() const { return reopens_; }
  /// The /status "source" object: {"spec","state","error","reopens"}.
  nlohmann::json Json() const;
  /// A camera skew (|right - left capture time|) above this fraction of the frame period
  /// is warned about: on stderr once, and in SkewJson while it lasts.
  static constexpr double kSkewWarnFraction = 0.25;
  /// The /stats "camera_skew" object, over the last kSkewWindow frames: {"last_ms",
  /// "max_abs_ms","period_ms","fraction" (max_abs / period),"warn_fraction","warning"
  /// (a sentence, or null)}; all null before two frames.
  nlohmann::json SkewJson() const;
  /// Frames the skew figures cover.
  static constexpr size_t kSkewWindow = 60;

 private:
  void OnFrame(vision::StereoFrame& frame, Clock::time_point now);
  void OnTrouble(vision::FrameStatus status);
  void TryReopen();
  void RebaseStamp(vision::StereoFrame& frame);
  /// Measures the frame's camera skew and the frame period (for SkewJson).
  void MeasureSkew(const vision::StereoFrame& frame);

  ReopenPolicy policy_;
  std::unique_ptr<vision::FrameSource> source_;
  std::string spec_;
  std::string state_ = "starting";
  std::string error_;
  std::string reopen_error_;  ///< why the last reopen failed, empty once one succeeded
  Clock::time_point next_due_ = Clock::now();
  Clock::time_point next_reopen_;
  std::chrono::milliseconds backoff_{0};
  int64_t failures_ = 0, reopens_ = 0;
  int64_t stamp_offset_ns_ = 0, last_stamp_ns_ = 0;
  bool have_stamp_ = false;
  std::deque<int64_t> skews_ns_;    ///< the last kSkewWindow frames' skews
  std::deque<int64_t> periods_ns_;  ///< the last kSkewWindow stamp intervals
  int64_t previous_stamp_ns_ = -1;
  bool skew_warned_ = false;
};

}  // namespace teleop::server::app
