#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <thread>

#include "server/api/publisher.h"
#include "vision/stereo_frame.h"

namespace teleop::server::app {

/// WebSocket topic of the live chessboard detection shown by the calibration wizard.
inline constexpr const char* kBoardTopic = "/calibration/board";

/// How often and how large the live board detection runs.
struct BoardPreviewOptions {
  double rate_hz = 5.0;    ///< at most this many detections (of a stereo pair) per second
  int max_width_px = 640;  ///< images wider than this are downscaled first (INTER_AREA)
};

/// An image reduced for the preview: grey, at most max_width_px wide, and its scale.
struct PreviewImage {
  cv::Mat grey;        ///< CV_8UC1, empty if the input was unreadable
  double scale = 1.0;  ///< grey size / full size
  cv::Size full_size;  ///< size of the original image, px
};

/// Downscales and greys `image` (8-bit, 1 or 3 channels) for DetectPreviewBoard.
PreviewImage ReducePreviewImage(const cv::Mat& image, int max_width_px);

/// Detects a chessboard of `board` inner corners (cols x rows) in a reduced image with
/// vision::DetectBoard (fast check). Returns {"found", "corners": [[x,y]...] in
/// full-resolution px (empty when not found), "image_size": [w,h]}.
nlohmann::json DetectPreviewBoard(const PreviewImage& image, cv::Size board);

/// The /calibration/board message of a stereo pair: {"left":{...},"right":{...},
/// "board":[cols,rows], "stamp_ns", "detect_ms" (both cameras, this thread)}.
nlohmann::json BoardPreviewMsg(const PreviewImage& left, const PreviewImage& right, cv::Size board,
                               int64_t stamp_ns);

/// Live board detection for the calibration wizard, off the frame loop: Offer() (from
/// the frame loop) only reduces the images and hands them to a worker thread, at most
/// rate_hz times a second and only while a client subscribes to kBoardTopic; the next
/// Offer() after the worker finished publishes its message (BoardPreviewMsg plus
/// "reduce_ms", the frame loop's share). Never blocks on the worker.
class BoardPreview {
 public:
  /// Starts the worker thread.
  explicit BoardPreview(BoardPreviewOptions options = {});
  /// Stops and joins the worker thread.
  ~BoardPreview();
  BoardPreview(const BoardPreview&) = delete;
  BoardPreview& operator=(const BoardPreview&) = delete;

  /// Publishes a finished detection on `publisher`, then, if due and the worker is idle,
  /// queues `frame` for detection of a `board` (cols x rows inner corners).
  void Offer(const vision::StereoFrame& frame, cv::Size board, Publisher& publisher);
  /// Detections finished so far.
  uint64_t detections() const;

 private:
  void Work();

  BoardPreviewOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  bool busy_ = false;  ///< a pair is queued or being detected
  std::optional<PreviewImage> left_, right_;
  cv::Size board_;
  int64_t stamp_ns_ = 0;
  double reduce_ms_ = 0.0;
  std::optional<nlohmann::json> result_;
  int64_t result_stamp_ns_ = 0;
  uint64_t detections_ = 0;
  std::chrono::steady_clock::time_point last_start_{};
  std::thread thread_;
};

}  // namespace teleop::server::app
