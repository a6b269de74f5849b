#include "server/recorder.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

namespace teleop::server {

namespace fs = std::filesystem;

void Recorder::Start(const std::string& dir) {
  if (dir.empty()) throw std::runtime_error("record: no folder given");
  Stop();
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "left", ec);
  if (!ec) fs::create_directories(fs::path(dir) / "right", ec);
  if (ec) throw std::runtime_error("record: cannot create '" + dir + "': " + ec.message());
  const fs::path lines = fs::path(dir) / "frames.jsonl";
  if (fs::exists(lines)) throw std::runtime_error("record: '" + lines.string() + "' exists already");
  file_.open(lines, std::ios::out | std::ios::app);
  if (!file_) throw std::runtime_error("record: cannot write '" + lines.string() + "'");
  dir_ = dir;
  frames_ = 0;
  last_error_.clear();
}

void Recorder::Stop() {
  if (file_.is_open()) file_.close();
}

bool Recorder::Write(const vision::StereoFrame& frame, nlohmann::json track_line) {
  if (!file_.is_open()) return false;
  char name[32];
  std::snprintf(name, sizeof name, "%06lld.png", static_cast<long long>(frames_));
  const fs::path root(dir_);
  bool ok = false;
  try {
    ok = cv::imwrite((root / "left" / name).string(), frame.left) &&
         cv::imwrite((root / "right" / name).string(), frame.right);
  } catch (const cv::Exception& e) {
    last_error_ = e.what();
  }
  if (ok) {
    track_line["frame"] = frames_;
    file_ << track_line.dump() << '\n';
    file_.flush();
    ok = static_cast<bool>(file_);
  }
  if (!ok) {
    if (last_error_.empty()) last_error_ = "writing frame " + std::to_string(frames_) + " into '" + dir_ + "' failed";
    Stop();
    return false;
  }
  ++frames_;
  return true;
}

nlohmann::json Recorder::Json() const {
  return {{"recording", recording()}, {"dir", dir_}, {"frames", frames_}, {"error", last_error_}};
}

}  // namespace teleop::server
