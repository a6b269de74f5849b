#include <pthread.h>

#include <csignal>
#include <iostream>

#include "common/data_paths.h"
#include "server/cli/args.h"
#include "server/net/auth.h"
#include "server/cli/commands.h"
#include "server/net/http_server.h"
#include "server/app/teleop_system.h"

namespace teleop::server::cli {

int RunServe(const std::vector<std::string>& words) {
  const Args args(words, {"source", "calibration", "hand", "config", "bind", "port", "token",
                          "record", "robot", "allow-origin", "web"});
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
  system_options.robot_spec = args.Get("robot");

  net::ServerOptions server_options;
  server_options.bind = args.Get("bind", "127.0.0.1");
  server_options.port = static_cast<unsigned short>(port);
  server_options.token = args.Has("token") ? args.Get("token") : net::GenerateToken();
  if (server_options.token.empty()) throw std::invalid_argument("--token must not be empty");
  if (args.Has("allow-origin")) server_options.allowed_origins.push_back(args.Get("allow-origin"));
  if (args.Has("web")) server_options.web_dir = args.Get("web");

  auto hub = std::make_shared<net::Hub>();
  app::TeleopSystem system(system_options, *hub);
  net::HttpServer server(server_options, system, hub);
  server.Start();
  system.Start();

  const std::string host = server_options.bind == "0.0.0.0" ? "127.0.0.1" : server_options.bind;
  const std::string base = "http://" + host + ":" + std::to_string(server.port()) + "/";
  std::cout << "bh4-teleop serve: " << system_options.source << " on " << server_options.bind << ":"
            << server.port() << "\n  observer: " << base << "\n  operator: " << base
            << "?token=" << server_options.token << "\n  token:    " << server_options.token
            << std::endl;
  if (!system_options.record_dir.empty())
    std::cout << "  recording into " << system_options.record_dir << std::endl;

  int received = 0;
  sigwait(&signals, &received);
  std::cout << "bh4-teleop serve: stopping (" << (received == SIGINT ? "SIGINT" : "SIGTERM") << ")"
            << std::endl;
  server.Stop();
  system.Stop();
  return 0;
}

}  // namespace teleop::server::cli
