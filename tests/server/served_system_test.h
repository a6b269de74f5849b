#pragma once

// The real TeleopSystem behind the real HTTP server, for the server suites.

#include <memory>
#include <string>
#include <utility>

#include "server/http_server.h"
#include "server/teleop_system.h"

namespace teleop::server::testing {

/// The real TeleopSystem behind the real HTTP server on an ephemeral loopback port. It
/// stops in the one safe order, the server first (no publisher may still hold a session
/// when the server's io_context goes), then the pipeline.
class ServedSystem {
 public:
  /// Starts the system with `options` and a server that takes `token` for control.
  ServedSystem(SystemOptions options, const std::string& token)
      : hub_(std::make_shared<Hub>()),
        system_(std::make_unique<TeleopSystem>(std::move(options), *hub_)) {
    ServerOptions server_options;
    server_options.port = 0;
    server_options.token = token;
    server_ = std::make_unique<HttpServer>(server_options, *system_, hub_);
    server_->Start();
    system_->Start();
  }
  ~ServedSystem() {
    server_->Stop();
    system_->Stop();
  }
  ServedSystem(const ServedSystem&) = delete;
  ServedSystem& operator=(const ServedSystem&) = delete;

  TeleopSystem& system() { return *system_; }
  HttpServer& server() { return *server_; }
  Hub& hub() { return *hub_; }
  unsigned short port() const { return server_->port(); }

 private:
  std::shared_ptr<Hub> hub_;
  std::unique_ptr<TeleopSystem> system_;
  std::unique_ptr<HttpServer> server_;
};

}  // namespace teleop::server::testing
