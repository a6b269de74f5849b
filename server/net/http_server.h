#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "server/api/controller.h"
#include "server/net/http_context.h"
#include "server/net/hub.h"

namespace teleop::server::net {

class Listener;

/// The HTTP + WebSocket server on one port (DESIGN.md §7): the page, /api/v1/, /ws,
/// /metrics, /healthz. Socket work runs on options.io_threads threads, service calls
/// on options.worker_threads threads; the caller's threads are never used.
class HttpServer {
 public:
  /// `controller` must outlive the server; `hub` is what the pipeline publishes to.
  HttpServer(ServerOptions options, Controller& controller, std::shared_ptr<Hub> hub);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds and starts serving. Throws std::runtime_error if the address cannot be bound.
  void Start();
  /// Stops accepting, closes every connection and joins all threads. Idempotent.
  void Stop();
  /// The bound port (after Start; the real one when options.port was 0).
  unsigned short port() const { return port_; }
  /// The bound address (after Start), e.g. "127.0.0.1".
  std::string address() const { return address_; }
  /// State shared by the sessions (hub, metrics, options).
  const std::shared_ptr<ServerContext>& context() const { return context_; }

 private:
  std::shared_ptr<ServerContext> context_;
  std::unique_ptr<boost::asio::io_context> io_;
  std::shared_ptr<Listener> listener_;
  std::unique_ptr<boost::asio::steady_timer> sweep_;  // closes WebSockets whose writes stall
  std::vector<std::thread> threads_;
  void Sweep();

  unsigned short port_ = 0;
  std::string address_;
  bool stopped_ = false;
};

}  // namespace teleop::server::net
