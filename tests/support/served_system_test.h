#pragma once

// The real TeleopSystem behind the real HTTP server, for the server suites.

#include <memory>
#include <string>
#include <utility>

#include "server/net/http_server.h"
#include "server/app/teleop_system.h"

namespace teleop::server::testing {

/// The real TeleopSystem behind the real HTTP server on an ephemeral loopback port. It
/// stops in the one safe order, the server first (no publisher may still hold a session
/// when the server's io_context goes), then the pipeline.
class ServedSystem {
 public:
  /// Starts the system with `options` and a server that takes `token` for control.
  ServedSystem(app::SystemOptions options, const std::string& token)
      : hub_(std::make_shared<net::Hub>()),
        system_(std::make_unique<app::TeleopSystem>(std::move(options), *hub_)) {
    net::ServerOptions server_options;
    server_options.port = 0;
    server_options.token = token;
    server_ = std::make_unique<net::HttpServer>(server_options, *system_, hub_);
    server_->Start();
    system_->Start();
  }
  ~ServedSystem() {
    server_->Stop();
    system_->Stop();
  }
  ServedSystem(const ServedSystem&) = delete;
  ServedSystem& operator=(const ServedSystem&) = delete;

  app::TeleopSystem& system() { return *system_; }
  net::HttpServer& server() { return *server_; }
  net::Hub& hub() { return *hub_; }
  unsigned short port() const { return server_->port(); }

 private:
  std::shared_ptr<net::Hub> hub_;
  std::unique_ptr<app::TeleopSystem> system_;
  std::unique_ptr<net::HttpServer> server_;
};

}  // namespace teleop::server::testing
