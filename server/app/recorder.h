#pragma once

#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vision/stereo_frame.h"

namespace teleop::server::app {

/// Writes a recording in DESIGN.md §6's layout while serving: DIR/left/NNNNNN.EXT and
/// DIR/right/NNNNNN.EXT (each written under a dot-name then renamed, so a visible image is
/// always whole): the cameras' own bytes when the frame has both (StereoFrame::left_encoded,
/// e.g. .jpg from MJPEG webcams), else lossless .png; and DIR/frames.jsonl (one track line a
/// frame with "left_image" and "right_image", the files' paths in DIR; append-only, flushed
/// per line, written after both images), so `track --source images:DIR` replays it; a recording cut
/// off anywhere replays up to its last complete line. DIR/replay.jsonl (optional, StartReplayLog)
/// keeps the pipeline's journal so a recording started mid-run replays to the same joint states.
/// Not thread-safe: used from the pipeline thread.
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

  /// Writes DIR/replay.jsonl: `header` (PipelineJournal::Header), then `preroll` (the
  /// journal lines so far). Returns false (keeping the reason) if it cannot be written.
  bool StartReplayLog(const nlohmann::json& header, const std::vector<std::string>& preroll);
  /// Appends one live journal entry with "at": the index of the next recorded frame.
  /// "observe" entries are skipped (the recorded images carry them).
  void AppendReplay(const nlohmann::json& entry);

  bool recording() const { return file_.is_open(); }
  const std::string& dir() const { return dir_; }
  int64_t frames() const { return frames_; }
  const std::string& last_error() const { return last_error_; }
  /// {"recording","dir","frames","error"}.
  nlohmann::json Json() const;

 private:
  std::string dir_;
  std::ofstream file_;
  std::ofstream replay_;
  int64_t frames_ = 0;
  std::string last_error_;
};

}  // namespace teleop::server::app
