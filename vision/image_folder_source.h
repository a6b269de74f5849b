#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "vision/stereo_calibration.h"
#include "vision/stereo_frame.h"

namespace teleop::vision {

/// The `images:DIR` source: DIR/left/ and DIR/right/ hold same-named images (png, jpg,
/// jpeg, bmp, tif, tiff, pgm, ppm, webp; other files and dot-files are ignored), played
/// in name order. A JPEG's bytes come with its frame (StereoFrame::left_encoded), so a
/// recording of a JPEG replay keeps them. Optional DIR/frames.jsonl (lines with "frame" and
/// "stamp_ns", e.g. a recording or `track` output) gives the stamps (with "left_stamp_ns" and
/// "right_stamp_ns", each camera's: the frame is at the later, StereoFrame::skew_ns their
/// difference) and DIR/truth.jsonl (lines
/// {"frame":N,"fingertips":{"thumb":[x,y,z],...}}) the truth; a line belongs to the image
/// whose numeric name is N (or, for non-numeric names, to the N-th pair). Without
/// stamps, frame i is at i / 30 s. Images are read as 8-bit grey or BGR. A recording cut
/// off mid-frame (frames.jsonl's last line torn, the last image on one side only, or with
/// DIR/replay.jsonl images past the last line) plays up to its last complete frame.
/// DIR/stereo.yml, if present, is the folder's calibration.
class ImageFolderSource : public FrameSource {
 public:
  /// Opens and checks the folder: refuses a missing folder, an empty one, left/right
  /// counts or names that differ, an unreadable or corrupt first pair, left/right
  /// sizes that differ, malformed JSONL (also a stamp_ns outside [0, kMaxStampNs]), a
  /// frame number too large to get a stamp at 30 fps. Throws std::runtime_error naming
  /// the file.
  ImageFolderSource(const std::string& dir, bool loop);

  /// A pair that cannot be read later (corrupt, sizes differ from the first pair)
  /// gives kFailed with last_error() naming the file, and is skipped.
  FrameStatus Next(StereoFrame& frame) override;
  std::string Describe() const override { return "images:" + dir_; }
  std::string last_error() const override { return last_error_; }
  double fps() const override { return fps_; }
  /// Every pair once (those that fail to read included); -1 when looping.
  int64_t frame_count() const override { return loop_ ? -1 : static_cast<int64_t>(names_.size()); }
  /// DIR/stereo.yml if there is one (a recording or `render` output keeps its calibration
  /// there; the constructor refuses a broken one).
  std::optional<StereoCalibration> known_calibration() const override { return calibration_; }

  /// Number of image pairs.
  size_t size() const { return names_.size(); }
  /// The largest stamp_ns a frames.jsonl line may give (~31.7 years); larger or negative
  /// ones are refused naming the line, so stamp arithmetic cannot overflow.
  static constexpr int64_t kMaxStampNs = 1'000'000'000'000'000'000;
  /// The rate of a folder without stamps: frame number N is at N / kDefaultFps seconds.
  static constexpr int64_t kDefaultFps = 30;

 private:
  void ReadJsonl();
  /// Drops a cut-off recording's incomplete last frames (see the class comment).
  void TrimCutOffTail(std::vector<std::string>& right);
  /// Frame number of an image name: its numeric stem, else its position.
  static int64_t KeyOf(const std::string& name, size_t position);
  /// Stamp of frame number `key`: its stamp_ns from frames.jsonl, else the key at 30 fps.
  int64_t StampOf(int64_t key) const;
  /// Ends the source for good (a loop whose stamps would overflow int64).
  FrameStatus EndOverflowed();
  /// Reads pair `i` into `frame`'s images (a JPEG's bytes into its encoded images); returns
  /// an error message, empty on success.
  std::string ReadPair(size_t i, StereoFrame& frame) const;

  std::string dir_;
  bool loop_;
  std::optional<StereoCalibration> calibration_;
  std::vector<std::string> names_;
  std::vector<int64_t> keys_;  ///< frame number of each pair (numeric name or position)
  std::map<int64_t, int64_t> stamps_;
  std::map<int64_t, int64_t> skews_;  ///< right minus left capture time, where lines give both
  std::map<int64_t, std::map<std::string, std::array<double, 3>>> truth_;
  cv::Size size_;
  double fps_ = kDefaultFps;
  size_t next_ = 0;
  int64_t loops_ = 0;
  int64_t loop_offset_ns_ = 0;
  std::string last_error_;
  int64_t last_line_frame_ = -1;  ///< largest "frame" of a complete frames.jsonl line
  bool torn_line_ = false;        ///< frames.jsonl ended in a torn line
};

}  // namespace teleop::vision
