#include "server/net/audit_log.h"

#include <chrono>
#include <ctime>
#include <deque>
#include <fstream>
#include <stdexcept>
#include <string>

namespace teleop::server::net {

namespace {

std::string IsoUtc(std::chrono::system_clock::time_point when) {
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(when.time_since_epoch()).count();
  const std::time_t seconds = static_cast<std::time_t>(ms / 1000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[40];
  const size_t used = std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
  std::snprintf(text + used, sizeof text - used, ".%03dZ", static_cast<int>(ms % 1000));
  return text;
}

std::filesystem::path Rotated(const std::filesystem::path& path, int index) {
  return path.string() + "." + std::to_string(index);
}

}  // namespace

AuditLog::AuditLog(std::filesystem::path path, size_t max_bytes, int keep_rotated)
    : path_(std::move(path)), max_bytes_(max_bytes), keep_rotated_(std::max(1, keep_rotated)) {
  if (path_.empty()) return;
  std::error_code ec;
  if (path_.has_parent_path()) std::filesystem::create_directories(path_.parent_path(), ec);
  std::lock_guard lock(mutex_);
  OpenLocked();
}

AuditLog::~AuditLog() {
  if (file_ != nullptr) std::fclose(file_);
}

void AuditLog::OpenLocked() {
  file_ = std::fopen(path_.c_str(), "ae");
  if (file_ == nullptr) throw std::runtime_error("cannot append to audit log " + path_.string());
  std::error_code ec;
  const auto size = std::filesystem::file_size(path_, ec);
  bytes_ = ec ? 0 : static_cast<size_t>(size);
}

void AuditLog::RotateLocked() {
  std::fclose(file_);
  file_ = nullptr;
  std::error_code ec;
  std::filesystem::remove(Rotated(path_, keep_rotated_), ec);
  for (int i = keep_rotated_ - 1; i >= 1; --i)
    std::filesystem::rename(Rotated(path_, i), Rotated(path_, i + 1), ec);
  std::filesystem::rename(path_, Rotated(path_, 1), ec);
  OpenLocked();
}

void AuditLog::Append(nlohmann::json entry) {
  if (path_.empty()) return;
  const auto now = std::chrono::system_clock::now();
  entry["stamp"] = IsoUtc(now);
  entry["stamp_ns"] =
      std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count();
  const std::string line =
      entry.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  std::lock_guard lock(mutex_);
  if (file_ == nullptr) return;
  if (bytes_ > 0 && bytes_ + line.size() > max_bytes_) {
    try {
      RotateLocked();
    } catch (const std::exception&) {
      return;  // the file could not be reopened: nothing to write to
    }
  }
  std::fwrite(line.data(), 1, line.size(), file_);
  std::fflush(file_);
  bytes_ += line.size();
}

nlohmann::json AuditLog::Tail(size_t limit) const {
  nlohmann::json out = nlohmann::json::array();
  if (path_.empty() || limit == 0) return out;
  std::lock_guard lock(mutex_);
  std::deque<std::string> lines;  // newest last
  for (int i = 0; i <= keep_rotated_ && lines.size() < limit; ++i) {
    std::ifstream in(i == 0 ? path_ : Rotated(path_, i));
    if (!in) continue;
    std::deque<std::string> file_lines;
    for (std::string line; std::getline(in, line);) {
      if (line.empty()) continue;
      file_lines.push_back(std::move(line));
      if (file_lines.size() > limit) file_lines.pop_front();
    }
    while (!file_lines.empty() && lines.size() < limit) {
      lines.push_front(std::move(file_lines.back()));
      file_lines.pop_back();
    }
  }
  for (const std::string& line : lines) {
    auto parsed = nlohmann::json::parse(line, nullptr, false);
    if (!parsed.is_discarded()) out.push_back(std::move(parsed));
  }
  return out;
}

}  // namespace teleop::server::net
