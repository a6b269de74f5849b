#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "server/api/publisher.h"
#include "server/app/board_preview.h"
#include "server/app/histogram.h"
#include "server/app/pipeline.h"
#include "vision/fingertip.h"
#include "vision/stereo_calibration.h"
#include "vision/stereo_frame.h"

namespace teleop::server::app {

/// How often and how large camera images go out (to subscribers only).
struct CameraStreamOptions {
  double rate_hz = 10.0;  ///< JPEG camera frames per second; 0 or less: none
  int width_px = 640;     ///< JPEG width (downscaled with INTER_AREA, never up)
};

/// What one frame's result becomes on the network (DESIGN.md §7 topics): joint states,
/// status, scene and markers as one batch; camera JPEGs at their own rate; the live board
/// preview of the calibration wizard; and the /stats window (frame rate, stage timings,
/// 3D error against a synthetic source's truth). Used from the pipeline thread.
class FramePublisher {
 public:
  using Clock = std::chrono::steady_clock;

  FramePublisher(Publisher& publisher, CameraStreamOptions cameras);

  /// Publishes `result`'s messages as one frame; `source` is the /status "source" object,
  /// `robot` (unless null) its "robot" object (RobotOutput::Json: commanded and measured).
  /// Markers are published only for results of a real frame (not of a stale tick).
  void PublishResult(const FrameResult& result, nlohmann::json source,
                     const std::vector<vision::FingerMarker>& markers,
                     nlohmann::json robot = nullptr);
  /// Counts a processed frame in the stats window: timings, truth error (when known).
  void CountFrame(const vision::StereoFrame& frame, const FrameResult& result);
  /// Camera JPEGs (when due and subscribed), each camera's CameraInfo from `calibration`
  /// (when due, subscribed, and made for the frame's image size; nullptr: none) and the
  /// board preview of a `board` chessboard.
  void PublishCameras(const vision::StereoFrame& frame, cv::Size board,
                      const vision::StereoCalibration* calibration = nullptr);
  /// Whether a /stats message is due (once a second).
  bool StatsDue(Clock::time_point now) const;
  /// Publishes /stats: `stats` (the system's figures) plus this window's and the network's,
  /// then starts a new window.
  void PublishStats(nlohmann::json stats);
  /// Maps `stamp_ns` (capture) to the epoch (see epoch_offset_ns), updating the offset.
  int64_t MapToEpoch(int64_t stamp_ns);
  /// This window's figures: {"fps","timings_us","truth_error_mm"?}.
  nlohmann::json WindowJson() const;
  /// Since the start: {"stage_latency_seconds":{stage (TimingsJson's key without "_us"):
  /// Histogram::Json},"truth_error_meters":Histogram::Json} (StageLatencyBucketsSeconds,
  /// TruthErrorBucketsMeters).
  nlohmann::json HistogramsJson() const;

  /// What is added to a capture stamp (ns) to give the Unix-epoch stamp of a published ROS
  /// message: the wall clock minus the capture stamp at the first frame, raised only if a
  /// later capture stamp would go back in time (a new source), so published stamps never
  /// decrease within a run. 0 before the first frame.
  int64_t epoch_offset_ns() const { return epoch_offset_ns_; }
  /// The last published joint state, status and capture stamp (for state.get).
  const nlohmann::json& last_joint_state() const { return last_joint_state_; }
  const nlohmann::json& last_status() const { return last_status_; }
  int64_t last_stamp_ns() const { return last_stamp_ns_; }

 private:
  Publisher& publisher_;
  CameraStreamOptions cameras_;
  BoardPreview board_preview_;
  nlohmann::json last_status_ = nlohmann::json::object();
  nlohmann::json last_joint_state_ = nlohmann::json::object();
  nlohmann::json last_timings_ = nlohmann::json::object();
  int64_t last_stamp_ns_ = 0;
  int64_t epoch_offset_ns_ = 0;
  int64_t last_epoch_ns_ = -1;  // the newest published epoch stamp, -1 before the first
  Clock::time_point last_camera_, last_stats_, window_start_;
  double fps_ = 0.0;
  int64_t window_frames_ = 0;
  double truth_error_sum_m_ = 0.0, truth_error_max_m_ = 0.0;
  int64_t truth_error_samples_ = 0;
  std::map<std::string, Histogram> stage_latency_;
  Histogram truth_error_{TruthErrorBucketsMeters()};
};

}  // namespace teleop::server::app
