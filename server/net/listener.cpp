#include "server/net/listener.h"

#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <iostream>
#include <stdexcept>

#include "server/net/http_session.h"

namespace teleop::server::net {

namespace beast = boost::beast;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

Listener::Listener(asio::io_context& io, const tcp::endpoint& endpoint,
                   std::shared_ptr<ServerContext> context)
    : io_(io), acceptor_(asio::make_strand(io)), context_(std::move(context)) {
  const auto where = endpoint.address().to_string() + ":" + std::to_string(endpoint.port());
  beast::error_code ec;
  acceptor_.open(endpoint.protocol(), ec);
  if (!ec) acceptor_.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) acceptor_.bind(endpoint, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + where + ": " + ec.message());
}

void Listener::Run() { DoAccept(); }

unsigned short Listener::port() const {
  beast::error_code ec;
  return acceptor_.local_endpoint(ec).port();
}

std::string Listener::address() const {
  beast::error_code ec;
  return acceptor_.local_endpoint(ec).address().to_string();
}

void Listener::Stop() {
  asio::post(acceptor_.get_executor(), [self = shared_from_this()] {
    beast::error_code ec;
    self->acceptor_.close(ec);
  });
}

void Listener::DoAccept() {
  acceptor_.async_accept(asio::make_strand(io_),
                         beast::bind_front_handler(&Listener::OnAccept, shared_from_this()));
}

void Listener::OnAccept(beast::error_code ec, tcp::socket socket) {
  if (ec == asio::error::operation_aborted || !acceptor_.is_open()) return;
  if (ec) {
    std::cerr << "accept: " << ec.message() << "\n";
  } else {
    beast::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);
    StartHttpConnection(std::move(socket), context_);
  }
  DoAccept();
}

}  // namespace teleop::server::net
