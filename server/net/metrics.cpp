#include "server/net/metrics.h"

#include <cctype>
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
  if (hub_stats.contains("per_client")) {
    out << "# HELP teleop_ws_client_drops_total Drops per client.\n# TYPE "
           "teleop_ws_client_drops_total counter\n";
    for (const auto& client : hub_stats["per_client"]) {
      out << "teleop_ws_client_drops_total{client=\"" << Number(client.value("id", 0)) << "\"} "
          << Number(client.value("drops", 0)) << '\n';
    }
  }
  if (system_stats.is_object()) {
    for (const auto& [key, value] : system_stats.items()) {
      if (!value.is_number() && !value.is_boolean()) continue;
      std::string name = "teleop_" + key;
      for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') c = '_';
      }
      Gauge(out, name, "gauge", "Pipeline figure " + key + ".", Number(value));
    }
  }
  return out.str();
}

}  // namespace teleop::server::net
