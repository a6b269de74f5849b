#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace teleop::server::net {

/// HTTP counters and the Prometheus text rendering of /metrics.
class Metrics {
 public:
  /// Counts one HTTP response with status `status` (1xx..5xx).
  void CountResponse(int status);
  /// Counts one WebSocket upgrade, `control` if it got the control role.
  void CountUpgrade(bool control);
  /// Counts one bad WebSocket client message (error reply sent).
  void CountBadMessage() { bad_messages_.fetch_add(1, std::memory_order_relaxed); }
  /// Counts an HTTP connection opened / closed (HttpSession lifetime).
  void HttpConnectionOpened() { http_open_.fetch_add(1, std::memory_order_relaxed); }
  void HttpConnectionClosed() { http_open_.fetch_sub(1, std::memory_order_relaxed); }
  /// Counts a WebSocket session created / destroyed.
  void WsSessionOpened() { ws_open_.fetch_add(1, std::memory_order_relaxed); }
  void WsSessionClosed() { ws_open_.fetch_sub(1, std::memory_order_relaxed); }
  /// HTTP connections (sessions) alive right now, WebSocket ones excluded.
  int64_t http_connections_open() const { return http_open_.load(); }
  /// WebSocket sessions alive right now (joined or still handshaking or closing).
  int64_t ws_sessions_open() const { return ws_open_.load(); }
  /// Prometheus text exposition (version 0.0.4) of these counters and of `hub_stats`
  /// (Hub::Stats()) and `system_stats` (the controller's "stats.get", may be null): counts
  /// as `*_total` counters, the stage latencies as the histogram
  /// teleop_stage_latency_seconds{stage}, the truth error as the histogram
  /// teleop_truth_error_meters (from system_stats' "histograms"); no label value per
  /// connection.
  std::string Render(const nlohmann::json& hub_stats, const nlohmann::json& system_stats) const;

 private:
  std::array<std::atomic<uint64_t>, 6> responses_{};  ///< index = status / 100
  std::atomic<uint64_t> upgrades_observer_{0};
  std::atomic<uint64_t> upgrades_control_{0};
  std::atomic<uint64_t> bad_messages_{0};
  std::atomic<int64_t> http_open_{0};
  std::atomic<int64_t> ws_open_{0};
};

}  // namespace teleop::server::net
