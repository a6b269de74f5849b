#include "server/net/metrics.h"

#include <cctype>
#include <set>
#include <sstream>

namespace teleop::server::net {

void Metrics::CountResponse(int status) {
  const int index = status / 100;
  if (index >= 1 && index <= 5) responses_[index].fetch_add(1, std::memory_order_relaxed);
}

void Metrics::CountUpgrade(bool control) {
  (control ? upgrades_control_ : upgrades_observer_).fetch_add(1, std::memory_order_relaxed);
}

namespace {

void Gauge(std::ostringstream& out, const std::string& name, const std::string& type,
           const std::string& help, const std::string& value) {
  out << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n'
      << name << ' ' << value << '\n';
}

std::string Number(const nlohmann::json& value) {
  if (value.is_number()) return value.dump();
  if (value.is_boolean()) return value.get<bool>() ? "1" : "0";
  return "NaN";
}

std::string MetricName(const std::string& key) {
  std::string name = "teleop_" + key;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') c = '_';
  }
  return name;
}

/// The pipeline's figures (stats.get): counts as counters (`*_total`), the rest as gauges;
/// the stage latencies and the truth error as one gauge family each, labelled by stage or
/// statistic (a fixed set of label values).
void RenderSystem(std::ostringstream& out, const nlohmann::json& stats) {
  static const std::set<std::string> kCounts = {"frames",         "frame_errors",
                                                "vision_errors",  "source_failures",
                                                "source_reopens", "recorded_frames"};
  for (const auto& [key, value] : stats.items()) {
    if (!value.is_number() && !value.is_boolean()) continue;
    if (kCounts.contains(key)) {
      Gauge(out, MetricName(key) + "_total", "counter", "Pipeline count " + key + ".",
            Number(value));
    } else {
      Gauge(out, MetricName(key), "gauge", "Pipeline figure " + key + ".", Number(value));
    }
  }
  if (stats.contains("timings_us") && stats["timings_us"].is_object()) {
    out << "# HELP teleop_stage_latency_seconds Time of each pipeline stage, last frame.\n"
        << "# TYPE teleop_stage_latency_seconds gauge\n";
    for (const auto& [key, value] : stats["timings_us"].items()) {
      if (!value.is_number()) continue;
      std::string stage = key.ends_with("_us") ? key.substr(0, key.size() - 3) : key;
      out << "teleop_stage_latency_seconds{stage=\"" << stage << "\"} "
          << value.get<double>() * 1e-6 << '\n';
    }
  }
  if (stats.contains("truth_error_mm") && stats["truth_error_mm"].is_object()) {
    const nlohmann::json& error = stats["truth_error_mm"];
    out << "# HELP teleop_truth_error_meters 3D fingertip error against the synthetic truth, "
           "last stats window.\n"
        << "# TYPE teleop_truth_error_meters gauge\n";
    for (const char* stat : {"mean", "max"}) {
      if (error.contains(stat) && error[stat].is_number())
        out << "teleop_truth_error_meters{stat=\"" << stat << "\"} "
            << error[stat].get<double>() * 1e-3 << '\n';
    }
    Gauge(out, "teleop_truth_error_samples", "gauge",
          "Fingertips compared with the truth in the last stats window.",
          Number(error.value("samples", 0)));
  }
  if (stats.contains("robot") && stats["robot"].is_object()) {
    Gauge(out, "teleop_robot_commands_sent_total", "counter", "Joint commands sent to the robot.",
          Number(stats["robot"].value("sent", 0)));
    Gauge(out, "teleop_robot_errors_total", "counter", "Joint commands the robot output failed.",
          Number(stats["robot"].value("errors", 0)));
  }
}

}  // namespace

std::string Metrics::Render(const nlohmann::json& hub_stats,
                            const nlohmann::json& system_stats) const {
  std::ostringstream out;
  out << "# HELP teleop_http_responses_total HTTP responses by status class.\n"
      << "# TYPE teleop_http_responses_total counter\n";
  for (int i = 1; i <= 5; ++i) {
    out << "teleop_http_responses_total{code=\"" << i << "xx\"} " << responses_[i].load() << '\n';
  }
  out << "# HELP teleop_ws_upgrades_total WebSocket connections accepted by role.\n"
      << "# TYPE teleop_ws_upgrades_total counter\n"
      << "teleop_ws_upgrades_total{role=\"observer\"} " << upgrades_observer_.load() << '\n'
      << "teleop_ws_upgrades_total{role=\"operator\"} " << upgrades_control_.load() << '\n';
  Gauge(out, "teleop_ws_bad_messages_total", "counter",
        "Client WebSocket messages refused with an error reply.",
        std::to_string(bad_messages_.load()));
  Gauge(out, "teleop_ws_clients", "gauge", "WebSocket clients connected.",
        Number(hub_stats.value("clients", 0)));
  Gauge(out, "teleop_ws_published_total", "counter", "Messages published to the hub.",
        Number(hub_stats.value("published", 0)));
  Gauge(out, "teleop_ws_sent_total", "counter", "WebSocket messages written to clients.",
        Number(hub_stats.value("sent", 0)));
  Gauge(out, "teleop_ws_drops_total", "counter",
        "Messages replaced by a newer one before a client took them.",
        Number(hub_stats.value("drops", 0)));
  Gauge(out, "teleop_ws_write_timeouts_total", "counter",
        "WebSocket clients closed because a write stalled.",
        Number(hub_stats.value("write_timeouts", 0)));
  Gauge(out, "teleop_http_connections_open", "gauge",
        "HTTP connections open (WebSockets excluded).", std::to_string(http_open_.load()));
  Gauge(out, "teleop_ws_sessions_open", "gauge", "WebSocket sessions alive.",
        std::to_string(ws_open_.load()));
  Gauge(out, "teleop_ws_max_queue", "gauge", "Largest per-client queue (messages).",
        Number(hub_stats.value("max_queue", 0)));
  // Per-client figures stay in /stats: a label value per connection would grow forever.
  if (system_stats.is_object()) RenderSystem(out, system_stats);
  return out.str();
}

}  // namespace teleop::server::net
