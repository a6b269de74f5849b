#pragma once

#include <cstdint>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "vision/stereo_frame.h"

namespace teleop::server {

/// Writes a recording in DESIGN.md §6's layout while serving: DIR/left/NNNNNN.png,
/// DIR/right/NNNNNN.png (lossless) and DIR/frames.jsonl (one track line a frame,
/// append-only, flushed per line), so `track --source images:DIR` replays it. Not
/// thread-safe: used from the pipeline thread.
class Recorder {
 public:
  /// Starts recording into `dir` (created; must not already hold frames.jsonl).
  /// Throws std::runtime_error naming the folder on failure.
  void Start(const std::string& dir);
  /// Stops (closes the file). Idempotent.
  void Stop();
  /// Writes one frame and its track line; the line's "frame" becomes the recording's
  /// own index (0, 1, ...), the stamp stays the capture stamp. Returns false (and
  /// stops, keeping the reason in last_error()) if a write fails.
  bool Write(const vision::StereoFrame& frame, nlohmann::json track_line);

  bool recording() const { return file_.is_open(); }
  const std::string& dir() const { return dir_; }
  int64_t frames() const { return frames_; }
  const std::string& last_error() const { return last_error_; }
  /// {"recording","dir","frames","error"}.
  nlohmann::json Json() const;

 private:
  std::string dir_;
  std::ofstream file_;
  int64_t frames_ = 0;
  std::string last_error_;
};

}  // namespace teleop::server
