#pragma once

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>

namespace teleop::server::net {

/// The audit trail (DESIGN.md §7): one JSON object per line, appended and flushed line by
/// line, so an incident on the robot can be traced back to the command, the role, the lease
/// holder and the client address. When the file passes `max_bytes` it is renamed to
/// FILE.1 (FILE.1 to FILE.2, ... up to `keep_rotated`) and a new one is started. Token and
/// cookie values never reach it: callers pass summaries (AuditArgs) only. Thread-safe.
class AuditLog {
 public:
  /// Appends to `path` (its folder is created); an empty path keeps no log. Throws
  /// std::runtime_error naming the file if it cannot be opened for appending.
  explicit AuditLog(std::filesystem::path path, size_t max_bytes = 16 * 1024 * 1024,
                    int keep_rotated = 3);
  ~AuditLog();
  AuditLog(const AuditLog&) = delete;
  AuditLog& operator=(const AuditLog&) = delete;

  /// Appends `entry` with "stamp" (UTC, ISO 8601 with ms) and "stamp_ns" (Unix epoch ns) set.
  void Append(nlohmann::json entry);
  /// The newest `limit` entries, oldest first (from the current file, then the rotated ones).
  nlohmann::json Tail(size_t limit) const;
  /// The file appended to (empty: no log).
  const std::filesystem::path& path() const { return path_; }

 private:
  void OpenLocked();
  void RotateLocked();

  const std::filesystem::path path_;
  const size_t max_bytes_;
  const int keep_rotated_;
  mutable std::mutex mutex_;
  std::FILE* file_ = nullptr;
  size_t bytes_ = 0;
};

}  // namespace teleop::server::net
