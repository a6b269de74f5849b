#include "server/net/http_server.h"

#include <algorithm>
#include <boost/asio/ip/address.hpp>
#include <stdexcept>

#include "server/net/listener.h"

namespace teleop::server::net {

namespace asio = boost::asio;

HttpServer::HttpServer(ServerOptions options, Controller& controller, std::shared_ptr<Hub> hub)
    : context_(std::make_shared<ServerContext>(std::move(options), controller, std::move(hub))),
      io_(std::make_unique<asio::io_context>(std::max(1, context_->options.io_threads))) {}

HttpServer::~HttpServer() { Stop(); }

void HttpServer::Start() {
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(context_->options.bind, ec);
  if (ec)
    throw std::invalid_argument("--bind: not an IP address: '" + context_->options.bind + "'");
  listener_ = std::make_shared<Listener>(
      *io_, asio::ip::tcp::endpoint(address, context_->options.port), context_);
  port_ = listener_->port();
  address_ = listener_->address();
  listener_->Run();
  sweep_ = std::make_unique<asio::steady_timer>(*io_);
  Sweep();
  for (int i = 0; i < std::max(1, context_->options.io_threads); ++i) {
    threads_.emplace_back([io = io_.get()] { io->run(); });
  }
}

void HttpServer::Sweep() {
  const auto limit = context_->options.write_timeout;
  sweep_->expires_after(
      std::clamp(limit / 4, std::chrono::milliseconds(10), std::chrono::milliseconds(1000)));
  sweep_->async_wait([this, limit](boost::system::error_code ec) {
    if (ec) return;
    context_->hub->CloseStalledWriters(limit);
    Sweep();
  });
}

void HttpServer::Stop() {
  if (stopped_) return;
  stopped_ = true;
  if (listener_) listener_->Stop();
  io_->stop();
  for (auto& thread : threads_) thread.join();
  threads_.clear();
  context_->workers.stop();
  context_->workers.join();
  // No publisher may hold a session past this point: the pipeline thread may still publish.
  context_->hub->DetachAll();
  // Destroying the io_context destroys pending handlers, hence the sessions they hold.
  listener_.reset();
  sweep_.reset();
  io_.reset();
}

}  // namespace teleop::server::net
