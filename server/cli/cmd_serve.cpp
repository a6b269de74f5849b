#include <pthread.h>

#include <csignal>
#include <iostream>

#include "common/data_paths.h"
#include "server/app/teleop_system.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/net/auth.h"
#include "server/net/http_server.h"
#include "server/net/ws_client.h"

namespace teleop::server::cli {

int RunServe(const std::vector<std::string>& words) {
  const Args args(words,
                  {"source", "calibration", "hand", "config", "bind", "port", "token", "record",
                   "robot", "allow-origin", "web", "tls-cert", "tls-key", "observers",
                   "observer-token", "audit", "lease-timeout", "session-hours", "grasps"},
                  {"allow-plaintext", "record-mcap"});
  const int port = args.GetInt("port", 8080);
  if (port < 0 || port > 65535) throw std::invalid_argument("--port must be 0..65535");

  // Block the stop signals before any thread starts, so only sigwait below sees them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  app::SystemOptions system_options;
  system_options.source = args.Get("source", "synthetic:demo");
  system_options.calibration_path = args.Get("calibration");
  system_options.urdf_path = args.Get("hand", common::DefaultUrdfPath());
  system_options.config_path = args.Get("config");
  system_options.record_dir = args.Get("record");
  system_options.record_mcap = args.Has("record-mcap");
  if (system_options.record_mcap && system_options.record_dir.empty())
    throw std::invalid_argument("--record-mcap needs --record DIR");
  system_options.robot_spec = args.Get("robot");
  system_options.ws_link_factory = net::MakeWsClient;
  if (args.Has("grasps")) system_options.grasps_dir = args.Get("grasps");

  net::ServerOptions server_options;
  server_options.bind = args.Get("bind", "127.0.0.1");
  server_options.port = static_cast<unsigned short>(port);
  server_options.token = args.Has("token") ? args.Get("token") : net::GenerateToken();
  if (server_options.token.empty()) throw std::invalid_argument("--token must not be empty");
  if (args.Has("allow-origin")) server_options.allowed_origins.push_back(args.Get("allow-origin"));
  if (args.Has("web")) server_options.web_dir = args.Get("web");
  if (args.Has("tls-cert") != args.Has("tls-key"))
    throw std::invalid_argument("--tls-cert and --tls-key go together");
  server_options.tls_cert = args.Get("tls-cert");
  server_options.tls_key = args.Get("tls-key");
  const bool tls = args.Has("tls-cert");
  const bool loopback = net::IsLoopbackAddress(server_options.bind);
  const std::string observers = args.Get("observers", loopback ? "open" : "token");
  if (observers != "open" && observers != "token")
    throw std::invalid_argument("--observers must be open or token");
  server_options.observers_open = observers == "open";
  if (!server_options.observers_open) {
    server_options.observer_token =
        args.Has("observer-token") ? args.Get("observer-token") : net::GenerateToken();
    if (server_options.observer_token.empty() ||
        server_options.observer_token == server_options.token)
      throw std::invalid_argument("--observer-token must be non-empty and differ from --token");
  }
  const double lease_s = args.GetDouble("lease-timeout", 5.0);
  if (!(lease_s >= 0.5 && lease_s <= 3600))
    throw std::invalid_argument("--lease-timeout must be 0.5..3600 seconds");
  server_options.lease_timeout = std::chrono::milliseconds(static_cast<int64_t>(lease_s * 1000));
  const int session_hours = args.GetInt("session-hours", 12);
  if (session_hours < 1 || session_hours > 24 * 30)
    throw std::invalid_argument("--session-hours must be 1..720");
  server_options.session_ttl = std::chrono::hours(session_hours);
  server_options.audit_path =
      args.Has("audit") ? std::filesystem::path(args.Get("audit")) : common::DefaultAuditPath();
  if (!loopback && !tls && !args.Has("allow-plaintext")) {
    throw std::invalid_argument(
        "--bind " + server_options.bind +
        " reaches beyond this machine, and without TLS the operator token, the joint states and "
        "the camera images cross the network in clear text: give --tls-cert FILE --tls-key FILE "
        "(`bh4-teleop cert --output DIR --host NAME` makes a self-signed pair) or "
        "--allow-plaintext");
  }

  auto hub = std::make_shared<net::Hub>();
  app::TeleopSystem system(system_options, *hub);
  net::HttpServer server(server_options, system, hub);
  server.Start();
  system.Start();

  if (!loopback && !tls) {
    std::cerr << "bh4-teleop serve: WARNING: serving plain HTTP on " << server_options.bind
              << " (--allow-plaintext): anyone on the network can read the token and the "
                 "images\n";
  }
  const std::string host = server_options.bind == "0.0.0.0" ? "127.0.0.1" : server_options.bind;
  const std::string base =
      std::string(tls ? "https://" : "http://") + host + ":" + std::to_string(server.port()) + "/";
  std::cout << "bh4-teleop serve: " << system_options.source << " on " << server_options.bind << ":"
            << server.port() << "\n  observer: " << base
            << (server_options.observers_open ? "" : "#token=" + server_options.observer_token)
            << "\n  operator: " << base << "#token=" << server_options.token
            << "\n  token:    " << server_options.token
            << "\n  audit:    " << server_options.audit_path.string() << std::endl;
  if (!system_options.record_dir.empty())
    std::cout << "  recording into " << system_options.record_dir
              << (system_options.record_mcap ? " (with recording.mcap)" : "") << std::endl;

  int received = 0;
  sigwait(&signals, &received);
  std::cout << "bh4-teleop serve: stopping (" << (received == SIGINT ? "SIGINT" : "SIGTERM") << ")"
            << std::endl;
  server.Stop();
  system.Stop();
  return 0;
}

}  // namespace teleop::server::cli
