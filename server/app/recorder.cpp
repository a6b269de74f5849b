#include "server/app/recorder.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace teleop::server::app {

namespace fs = std::filesystem;

namespace {

/// Writes `image` as DIR/.NAME, then renames it to DIR/NAME: a visible image is whole. The
/// encoded bytes as they are when there are some (NAME has their format), else a PNG.
bool WriteImage(const fs::path& dir, const std::string& name, const cv::Mat& image,
                const vision::EncodedImage& encoded) {
  const fs::path hidden = dir / ("." + name), target = dir / name;
  if (encoded.empty()) {
    if (!cv::imwrite(hidden.string(), image)) return false;
  } else {
    std::ofstream out(hidden, std::ios::binary | std::ios::trunc);
    out.write(encoded.bytes.ptr<char>(), static_cast<std::streamsize>(encoded.bytes.total()));
    out.close();
    if (!out) return false;
  }
  std::error_code ec;
  fs::rename(hidden, target, ec);
  return !ec;
}

}  // namespace

void Recorder::Start(const std::string& dir) {
  if (dir.empty()) throw std::runtime_error("record: no folder given");
  Stop();
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "left", ec);
  if (!ec) fs::create_directories(fs::path(dir) / "right", ec);
  if (ec) throw std::runtime_error("record: cannot create '" + dir + "': " + ec.message());
  const fs::path lines = fs::path(dir) / "frames.jsonl";
  if (fs::exists(lines))
    throw std::runtime_error("record: '" + lines.string() + "' exists already");
  file_.open(lines, std::ios::out | std::ios::app);
  if (!file_) throw std::runtime_error("record: cannot write '" + lines.string() + "'");
  dir_ = dir;
  frames_ = 0;
  last_error_.clear();
}

void Recorder::Stop() {
  if (file_.is_open()) file_.close();
  if (replay_.is_open()) replay_.close();
}

bool Recorder::StartReplayLog(const nlohmann::json& header,
                              const std::vector<std::string>& preroll) {
  if (!file_.is_open()) return false;
  const fs::path path = fs::path(dir_) / "replay.jsonl";
  replay_.open(path, std::ios::out | std::ios::trunc);
  if (replay_) {
    replay_ << header.dump() << '\n';
    for (const std::string& line : preroll) replay_ << line << '\n';
    replay_.flush();
  }
  if (!replay_) {
    last_error_ = "cannot write '" + path.string() + "'";
    replay_.close();
    return false;
  }
  return true;
}

void Recorder::AppendReplay(const nlohmann::json& entry) {
  if (!replay_.is_open() || entry.value("op", "") == "observe") return;
  nlohmann::json line = entry;
  line["at"] = frames_;
  replay_ << line.dump() << '\n';
  replay_.flush();
}

bool Recorder::Write(const vision::StereoFrame& frame, nlohmann::json track_line) {
  if (!file_.is_open()) return false;
  // Both cameras' bytes as delivered, or both images as PNG: left/ and right/ names match.
  const bool as_delivered = !frame.left_encoded.empty() && !frame.right_encoded.empty() &&
                            frame.left_encoded.format == frame.right_encoded.format;
  const vision::EncodedImage none;
  char number[32];
  std::snprintf(number, sizeof number, "%06lld", static_cast<long long>(frames_));
  const std::string name =
      std::string(number) + "." + (as_delivered ? frame.left_encoded.format : "png");
  const fs::path root(dir_);
  bool ok = false;
  try {
    ok = WriteImage(root / "left", name, frame.left, as_delivered ? frame.left_encoded : none) &&
         WriteImage(root / "right", name, frame.right, as_delivered ? frame.right_encoded : none);
  } catch (const cv::Exception& e) {
    last_error_ = e.what();
  }
  if (ok) {
    track_line["frame"] = frames_;
    track_line["left_image"] = "left/" + name;
    track_line["right_image"] = "right/" + name;
    file_ << track_line.dump() << '\n';
    file_.flush();
    ok = static_cast<bool>(file_);
  }
  if (!ok) {
    if (last_error_.empty())
      last_error_ = "writing frame " + std::to_string(frames_) + " into '" + dir_ + "' failed";
    Stop();
    return false;
  }
  ++frames_;
  return true;
}

nlohmann::json Recorder::Json() const {
  return {{"recording", recording()}, {"dir", dir_}, {"frames", frames_}, {"error", last_error_}};
}

}  // namespace teleop::server::app
