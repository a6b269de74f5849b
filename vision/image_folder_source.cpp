#include "vision/image_folder_source.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "vision/encoded_image.h"

namespace teleop::vision {

namespace fs = std::filesystem;

namespace {

std::string LowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool IsImageName(const fs::path& path) {
  static const std::set<std::string> kExtensions = {".png",  ".jpg", ".jpeg", ".bmp", ".tif",
                                                    ".tiff", ".pgm", ".ppm",  ".webp"};
  return kExtensions.count(LowerExtension(path)) > 0 && path.filename().string()[0] != '.';
}

std::vector<std::string> ListImages(const fs::path& dir) {
  if (!fs::is_directory(dir))
    throw std::runtime_error("image folder " + dir.string() + " does not exist");
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file() && IsImageName(entry.path()))
      names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string SizeText(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

/// Reads an 8-bit grey or BGR image through DecodeImage (the live sources' decoder), keeping
/// a JPEG's bytes in `encoded` (cleared otherwise); empty Mat if unreadable.
cv::Mat ReadImage(const std::string& path, EncodedImage& encoded) {
  encoded = {};
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const std::streamoff size = in ? static_cast<std::streamoff>(in.tellg()) : 0;
  if (size <= 0 || size > std::numeric_limits<int>::max()) return {};
  cv::Mat bytes(1, static_cast<int>(size), CV_8UC1);
  in.seekg(0);
  if (!in.read(bytes.ptr<char>(), size)) return {};
  cv::Mat image = DecodeImage(bytes);
  const std::string ext = LowerExtension(path);
  if (!image.empty() && (ext == ".jpg" || ext == ".jpeg")) encoded = {bytes, "jpg"};
  return image;
}

}  // namespace

ImageFolderSource::ImageFolderSource(const std::string& dir, bool loop) : dir_(dir), loop_(loop) {
  if (!fs::is_directory(dir)) throw std::runtime_error("image folder " + dir + " does not exist");
  const fs::path root(dir);
  names_ = ListImages(root / "left");
  std::vector<std::string> right = ListImages(root / "right");
  if (names_.empty())
    throw std::runtime_error("image folder " + (root / "left").string() + " has no images");
  if (right.empty())
    throw std::runtime_error("image folder " + (root / "right").string() + " has no images");
  ReadJsonl();
  TrimCutOffTail(right);
  if (names_.size() != right.size()) {
    throw std::runtime_error("image folder " + dir + ": left/ has " +
                             std::to_string(names_.size()) + " images but right/ has " +
                             std::to_string(right.size()));
  }
  for (size_t i = 0; i < names_.size(); ++i) {
    if (names_[i] != right[i]) {
      throw std::runtime_error("image folder " + dir + ": left/ and right/ names differ (left/" +
                               names_[i] + " vs right/" + right[i] + ")");
    }
    keys_.push_back(KeyOf(names_[i], i));
    if (!stamps_.count(keys_.back()) && keys_.back() > kMaxStampNs / 1'000'000'000 * kDefaultFps) {
      throw std::runtime_error("image folder " + dir + ": frame number " +
                               std::to_string(keys_.back()) + " (" + names_[i] +
                               ") is too large to give it a stamp; list its stamp_ns in "
                               "frames.jsonl");
    }
  }
  StereoFrame first;
  const std::string error = ReadPair(0, first);
  if (!error.empty()) throw std::runtime_error(error);
  size_ = first.left.size();
  const fs::path calibration = root / "stereo.yml";
  if (fs::exists(calibration)) {
    calibration_ = LoadCalibration(calibration.string());
    CheckImageSize(*calibration_, size_);
  }
}

int64_t ImageFolderSource::StampOf(int64_t key) const {
  const auto it = stamps_.find(key);
  // 30 fps without a stamp; the constructor keeps this within [0, kMaxStampNs].
  return it != stamps_.end() ? it->second
                             : static_cast<int64_t>(std::llround(key * 1e9 / kDefaultFps));
}

int64_t ImageFolderSource::KeyOf(const std::string& name, size_t position) {
  const std::string stem = fs::path(name).stem().string();
  const bool numeric =
      !stem.empty() && stem.size() < 18 &&
      std::all_of(stem.begin(), stem.end(), [](unsigned char c) { return std::isdigit(c); });
  return numeric ? std::stoll(stem) : static_cast<int64_t>(position);
}

void ImageFolderSource::TrimCutOffTail(std::vector<std::string>& right) {
  // A recording cut off mid-frame: a torn last line of frames.jsonl, an image on one side
  // only, or (with DIR/replay.jsonl) images after the last line. Keep the complete frames:
  // images on both sides whose line was written. Anything missing before that is an error.
  const bool recording = fs::exists(fs::path(dir_) / "replay.jsonl");
  if (last_line_frame_ < 0 || !(torn_line_ || names_ != right || recording)) return;
  const std::set<std::string> left_set(names_.begin(), names_.end()),
      right_set(right.begin(), right.end());
  std::vector<std::string> kept;
  for (size_t i = 0; i < names_.size(); ++i) {
    const bool both = right_set.count(names_[i]) > 0;
    if (KeyOf(names_[i], i) > last_line_frame_) continue;
    if (both)
      kept.push_back(names_[i]);
    else
      return;  // a hole inside the recording: the count check below names it
  }
  for (size_t i = 0; i < right.size(); ++i) {
    if (!left_set.count(right[i]) && KeyOf(right[i], i) <= last_line_frame_) return;
  }
  if (kept.empty()) return;
  names_ = kept;
  right = kept;
}

std::string ImageFolderSource::ReadPair(size_t i, StereoFrame& frame) const {
  const std::string left_path = (fs::path(dir_) / "left" / names_[i]).string();
  const std::string right_path = (fs::path(dir_) / "right" / names_[i]).string();
  for (const std::string& path : {left_path, right_path}) {
    if (!fs::exists(path)) return "cannot read image " + path + " (missing)";
  }
  frame.left = ReadImage(left_path, frame.left_encoded);
  if (frame.left.empty())
    return "cannot read image " + left_path + " (unreadable, corrupt or not 8-bit)";
  frame.right = ReadImage(right_path, frame.right_encoded);
  if (frame.right.empty())
    return "cannot read image " + right_path + " (unreadable, corrupt or not 8-bit)";
  if (frame.left.size() != frame.right.size()) {
    return "left/right image sizes differ: " + left_path + " is " + SizeText(frame.left.size()) +
           " but " + right_path + " is " + SizeText(frame.right.size());
  }
  if (!size_.empty() && frame.left.size() != size_) {
    return "image " + left_path + " is " + SizeText(frame.left.size()) + ", the first pair was " +
           SizeText(size_);
  }
  return {};
}

void ImageFolderSource::ReadJsonl() {
  for (const char* name : {"frames.jsonl", "truth.jsonl"}) {
    const fs::path path = fs::path(dir_) / name;
    if (!fs::exists(path)) continue;
    std::ifstream in(path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const bool frames = std::string(name) == "frames.jsonl";
    std::istringstream lines(text);
    std::string line;
    int line_number = 0;
    size_t consumed = 0;
    while (std::getline(lines, line)) {
      ++line_number;
      consumed += line.size() + 1;
      const bool last_unterminated = consumed > text.size();
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const std::string where = path.string() + " line " + std::to_string(line_number);
      try {
        const nlohmann::json j = nlohmann::json::parse(line);
        // get<int64_t>() of a float like 3e95 is undefined behaviour (found by image_folder_fuzz).
        const auto integer = [&](const char* key) {
          const nlohmann::json& value = j.at(key);
          if (!value.is_number_integer())
            throw std::runtime_error("malformed " + where + ": '" + key + "' must be an integer");
          return value.get<int64_t>();
        };
        const int64_t frame = integer("frame");
        if (j.contains("stamp_ns")) {
          const int64_t stamp = integer("stamp_ns");
          if (stamp < 0 || stamp > kMaxStampNs)
            throw std::runtime_error("malformed " + where + ": 'stamp_ns' must be in [0, " +
                                     std::to_string(kMaxStampNs) + "]");
          stamps_[frame] = stamp;
        }
        if (frames && (j.contains("left_stamp_ns") || j.contains("right_stamp_ns"))) {
          // Per-camera stamps (unsynchronised cameras): the frame is at the later one.
          const int64_t left = integer("left_stamp_ns"), right = integer("right_stamp_ns");
          for (const int64_t stamp : {left, right}) {
            if (stamp < 0 || stamp > kMaxStampNs)
              throw std::runtime_error("malformed " + where +
                                       ": 'left_stamp_ns' and 'right_stamp_ns' must be in [0, " +
                                       std::to_string(kMaxStampNs) + "]");
          }
          stamps_[frame] = std::max(left, right);
          skews_[frame] = right - left;
        }
        if (frames) last_line_frame_ = std::max(last_line_frame_, frame);
        if (std::string(name) == "truth.jsonl") {
          auto& tips = truth_[frame];
          for (const auto& [finger, xyz] : j.at("fingertips").items()) {
            tips[finger] = xyz.get<std::array<double, 3>>();
          }
        }
      } catch (const nlohmann::json::exception& e) {
        if (frames && last_unterminated) {  // a recording cut off mid-line: ignore the torn line
          torn_line_ = true;
          break;
        }
        throw std::runtime_error("malformed " + where + ": " + e.what());
      }
    }
  }
  if (stamps_.size() >= 2) {
    const double span_s = (stamps_.rbegin()->second - stamps_.begin()->second) * 1e-9;
    if (span_s > 0) fps_ = (stamps_.size() - 1) / span_s;
  }
}

FrameStatus ImageFolderSource::EndOverflowed() {
  last_error_ = "image folder " + dir_ + ": the stamps of its loops overflow";
  loop_ = false;
  next_ = names_.size();
  return FrameStatus::kEnd;
}

FrameStatus ImageFolderSource::Next(StereoFrame& frame) {
  if (next_ >= names_.size()) {
    if (!loop_) return FrameStatus::kEnd;
    // Stamps are in [0, kMaxStampNs], so the span cannot overflow; the sum of loops can.
    const int64_t period = static_cast<int64_t>(std::llround(1e9 / std::max(fps_, 1e-3)));
    int64_t offset = 0;
    if (__builtin_add_overflow(loop_offset_ns_,
                               StampOf(keys_.back()) - StampOf(keys_.front()) + period, &offset))
      return EndOverflowed();
    loop_offset_ns_ = offset;
    next_ = 0;
    ++loops_;
  }
  const size_t i = next_++;
  const std::string error = ReadPair(i, frame);
  if (!error.empty()) {
    last_error_ = error;
    return FrameStatus::kFailed;
  }
  const int64_t key = keys_[i];
  frame.index = loops_ * static_cast<int64_t>(names_.size()) + static_cast<int64_t>(i);
  if (__builtin_add_overflow(loop_offset_ns_, StampOf(key), &frame.stamp_ns))
    return EndOverflowed();
  const auto skew = skews_.find(key);
  frame.skew_ns = skew != skews_.end() ? skew->second : 0;
  const auto truth = truth_.find(key);
  if (truth != truth_.end()) {
    frame.truth = truth->second;
  } else {
    frame.truth.reset();
  }
  return FrameStatus::kFrame;
}

}  // namespace teleop::vision
