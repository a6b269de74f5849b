#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <memory>
#include <string>

#include "server/net/http_context.h"

namespace teleop::server::net {

/// Accepts TCP connections and starts an HttpSession on its own strand for each.
class Listener : public std::enable_shared_from_this<Listener> {
 public:
  /// Opens, binds and listens on `endpoint`; throws std::runtime_error naming it if
  /// that fails (address in use, bad address).
  Listener(boost::asio::io_context& io, const boost::asio::ip::tcp::endpoint& endpoint,
           std::shared_ptr<ServerContext> context);
  /// Starts accepting.
  void Run();
  /// The bound port (the real one when asked for port 0).
  unsigned short port() const;
  /// The bound address, e.g. "127.0.0.1".
  std::string address() const;
  /// Stops accepting (from any thread).
  void Stop();

 private:
  void DoAccept();
  void OnAccept(boost::beast::error_code ec, boost::asio::ip::tcp::socket socket);

  boost::asio::io_context& io_;
  boost::asio::ip::tcp::acceptor acceptor_;
  std::shared_ptr<ServerContext> context_;
};

}  // namespace teleop::server::net
