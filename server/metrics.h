#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace teleop::server {

/// HTTP counters and the Prometheus text rendering of /metrics.
class Metrics {
 public:
  /// Counts one HTTP response with status `status` (1xx..5xx).
  void CountResponse(int status);
  /// Counts one WebSocket upgrade, `control` if it got the control role.
  void CountUpgrade(bool control);
  /// Counts one bad WebSocket client message (error reply sent).
  void CountBadMessage() { bad_messages_.fetch_add(1, std::memory_order_relaxed); }
  /// Prometheus text exposition (version 0.0.4) of these counters and of `hub_stats`
  /// (Hub::Stats()) and `system_stats` (the controller's "stats.get", may be null).
  std::string Render(const nlohmann::json& hub_stats, const nlohmann::json& system_stats) const;

 private:
  std::array<std::atomic<uint64_t>, 6> responses_{};  ///< index = status / 100
  std::atomic<uint64_t> upgrades_observer_{0};
  std::atomic<uint64_t> upgrades_control_{0};
  std::atomic<uint64_t> bad_messages_{0};
};

}  // namespace teleop::server
