#include "server/net/metrics.h"

#include <cctype>
#include <set>
#include <sstream>
#include <string>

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

/// `value` as a Prometheus label value: quotes, backslashes and newlines escaped.
std::string Label(const std::string& value) {
  std::string label;
  for (const char c : value) {
    if (c == '"' || c == '\\') label += '\\';
    label += c == '\n' ? std::string("\\n") : std::string(1, c);
  }
  return label;
}

/// A histogram bound as Prometheus writes one (shortest round-trip decimal).
std::string Bound(double value) {
  std::ostringstream text;
  for (int digits = 1; digits <= 17; ++digits) {
    text.str("");
    text.precision(digits);
    text << value;
    if (std::stod(text.str()) == value) break;
  }
  return text.str();
}

void HistogramHeader(std::ostringstream& out, const std::string& name, const std::string& help) {
  out << "# HELP " << name << ' ' << help << "\n# TYPE " << name << " histogram\n";
}

/// One histogram's _bucket (cumulative, le="+Inf" last), _sum and _count lines from
/// Histogram::Json ({"le","buckets","count","sum"}); `labels` ends with ',' when not empty.
/// Malformed input gives no lines.
void HistogramLines(std::ostringstream& out, const std::string& name, const std::string& labels,
                    const nlohmann::json& histogram) {
  if (!histogram.is_object() || !histogram.contains("le") || !histogram["le"].is_array() ||
      !histogram.contains("buckets") || !histogram["buckets"].is_array() ||
      histogram["le"].size() != histogram["buckets"].size() || !histogram.contains("count") ||
      !histogram["count"].is_number() || !histogram.contains("sum") ||
      !histogram["sum"].is_number()) {
    return;
  }
  for (size_t i = 0; i < histogram["le"].size(); ++i) {
    const nlohmann::json& le = histogram["le"][i];
    if (!le.is_number()) return;
    out << name << "_bucket{" << labels << "le=\"" << Bound(le.get<double>()) << "\"} "
        << Number(histogram["buckets"][i]) << '\n';
  }
  const std::string bare = labels.empty() ? "" : "{" + labels.substr(0, labels.size() - 1) + "}";
  out << name << "_bucket{" << labels << "le=\"+Inf\"} " << Number(histogram["count"]) << '\n'
      << name << "_sum" << bare << ' ' << Number(histogram["sum"]) << '\n'
      << name << "_count" << bare << ' ' << Number(histogram["count"]) << '\n';
}

/// The pipeline's figures (stats.get): counts as counters (`*_total`), the rest as gauges;
/// its "histograms" (FramePublisher::HistogramsJson) as the histograms
/// teleop_stage_latency_seconds{stage} and teleop_truth_error_meters.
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
  if (stats.contains("robot") && stats["robot"].is_object()) {
    Gauge(out, "teleop_robot_commands_sent_total", "counter", "Joint commands sent to the robot.",
          Number(stats["robot"].value("sent", 0)));
    Gauge(out, "teleop_robot_errors_total", "counter", "Joint commands the robot output failed.",
          Number(stats["robot"].value("errors", 0)));
  }
  if (!stats.contains("histograms") || !stats["histograms"].is_object()) return;
  const nlohmann::json& histograms = stats["histograms"];
  if (histograms.contains("stage_latency_seconds") &&
      histograms["stage_latency_seconds"].is_object()) {
    HistogramHeader(out, "teleop_stage_latency_seconds",
                    "Time of each pipeline stage per frame, since the start.");
    for (const auto& [stage, histogram] : histograms["stage_latency_seconds"].items())
      HistogramLines(out, "teleop_stage_latency_seconds", "stage=\"" + Label(stage) + "\",",
                     histogram);
  }
  if (histograms.contains("truth_error_meters")) {
    HistogramHeader(out, "teleop_truth_error_meters",
                    "3D fingertip error against the synthetic truth, per fingertip and frame.");
    HistogramLines(out, "teleop_truth_error_meters", "", histograms["truth_error_meters"]);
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
