#include "server/net/ws_client.h"

#include <boost/asio/connect.hpp>
#include <boost/asio/post.hpp>
#include <stdexcept>

namespace teleop::server::net {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace http = beast::http;
using tcp = boost::asio::ip::tcp;

WsUrl ParseWsUrl(const std::string& url) {
  const std::string scheme = "ws://";
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("'" + url + "': " + why + " (expected ws://HOST:PORT/PATH)");
  };
  if (url.rfind(scheme, 0) != 0) throw bad("not a ws:// URL");
  const std::string rest = url.substr(scheme.size());
  const size_t slash = rest.find('/');
  const std::string authority = rest.substr(0, slash);
  WsUrl parts;
  if (slash != std::string::npos) parts.target = rest.substr(slash);
  std::string port;
  if (!authority.empty() && authority[0] == '[') {
    const size_t close = authority.find(']');
    if (close == std::string::npos) throw bad("unclosed [ in the host");
    parts.host = authority.substr(1, close - 1);
    if (close + 1 < authority.size()) {
      if (authority[close + 1] != ':') throw bad("junk after the IPv6 address");
      port = authority.substr(close + 2);
    }
  } else {
    const size_t colon = authority.find(':');
    parts.host = authority.substr(0, colon);
    if (colon != std::string::npos) port = authority.substr(colon + 1);
  }
  if (parts.host.empty()) throw bad("no host");
  if (port.empty()) port = "80";
  if (port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5 ||
      std::stoi(port) < 1 || std::stoi(port) > 65535)
    throw bad("port must be a number 1..65535");
  parts.port = port;
  return parts;
}

WsClient::WsClient(const std::string& url, std::string subprotocol, Handlers handlers,
                   WsClientOptions options)
    : url_(url),
      parts_(ParseWsUrl(url)),
      subprotocol_(std::move(subprotocol)),
      handlers_(std::move(handlers)),
      options_(options),
      backoff_(options.min_backoff) {}

WsClient::~WsClient() {
  io_.stop();
  if (thread_.joinable()) thread_.join();
}

void WsClient::Start() {
  if (thread_.joinable()) return;
  boost::asio::post(io_, [this] { Connect(); });
  thread_ = std::thread([this] { io_.run(); });
}

nlohmann::json WsClient::Stats() const {
  std::lock_guard lock(error_mutex_);
  return {{"url", url_},          {"connected", connected_.load()}, {"connects", connects_.load()},
          {"sent", sent_.load()}, {"dropped", dropped_.load()},     {"last_error", last_error_}};
}

void WsClient::Send(std::string payload, bool binary) {
  boost::asio::post(io_, [this, payload = std::move(payload), binary]() mutable {
    if (!connected_) {
      ++dropped_;
      return;
    }
    if (queue_.size() >= options_.max_queue) {
      queue_.pop_front();
      ++dropped_;
    }
    queue_.push_back({std::move(payload), binary});
    if (!writing_) DoWrite();
  });
}

void WsClient::Connect() {
  const uint64_t generation = generation_;
  connection_ = std::make_shared<Connection>(io_);
  resolver_.async_resolve(
      parts_.host, parts_.port,
      [this, generation](beast::error_code ec, tcp::resolver::results_type results) {
        OnResolve(generation, ec, std::move(results));
      });
}

void WsClient::OnResolve(uint64_t generation, beast::error_code ec,
                         tcp::resolver::results_type results) {
  if (generation != generation_) return;
  if (ec) return Fail("resolve", ec);
  beast::get_lowest_layer(connection_->stream).expires_after(options_.connect_timeout);
  beast::get_lowest_layer(connection_->stream)
      .async_connect(
          results, [this, generation, keep = connection_](
                       beast::error_code ec, const tcp::endpoint&) { OnConnect(generation, ec); });
}

void WsClient::OnConnect(uint64_t generation, beast::error_code ec) {
  if (generation != generation_) return;
  if (ec) return Fail("connect", ec);
  // Beast's own timeouts from here on (the TCP stream's would also cut an idle connection).
  beast::get_lowest_layer(connection_->stream).expires_never();
  auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::client);
  timeouts.handshake_timeout = options_.connect_timeout;
  connection_->stream.set_option(timeouts);
  connection_->stream.set_option(
      websocket::stream_base::decorator([this](websocket::request_type& request) {
        request.set(http::field::user_agent, "bh4-teleop");
        if (!subprotocol_.empty()) request.set(http::field::sec_websocket_protocol, subprotocol_);
      }));
  const std::string host = parts_.host.find(':') != std::string::npos
                               ? "[" + parts_.host + "]:" + parts_.port
                               : parts_.host + ":" + parts_.port;
  connection_->stream.async_handshake(connection_->response, host, parts_.target,
                                      [this, generation, keep = connection_](beast::error_code ec) {
                                        OnHandshake(generation, ec);
                                      });
}

void WsClient::OnHandshake(uint64_t generation, beast::error_code ec) {
  if (generation != generation_) return;
  if (ec) return Fail("handshake", ec);
  if (!subprotocol_.empty() &&
      connection_->response[http::field::sec_websocket_protocol] != subprotocol_) {
    return Fail("handshake: the server did not accept subprotocol " + subprotocol_, {});
  }
  backoff_ = options_.min_backoff;
  ++connects_;
  connected_ = true;
  {
    std::lock_guard lock(error_mutex_);
    last_error_.clear();
  }
  if (handlers_.on_open) handlers_.on_open();
  DoRead();
}

void WsClient::DoRead() {
  const uint64_t generation = generation_;
  connection_->stream.async_read(connection_->read_buffer,
                                 [this, generation, keep = connection_](
                                     beast::error_code ec, size_t) { OnRead(generation, ec); });
}

void WsClient::OnRead(uint64_t generation, beast::error_code ec) {
  if (generation != generation_) return;
  if (ec) return Fail("read", ec);
  beast::flat_buffer& buffer = connection_->read_buffer;
  const std::string payload = beast::buffers_to_string(buffer.data());
  buffer.consume(buffer.size());
  if (handlers_.on_message) handlers_.on_message(payload, connection_->stream.got_binary());
  DoRead();
}

void WsClient::DoWrite() {
  writing_ = true;
  const uint64_t generation = generation_;
  connection_->stream.binary(queue_.front().binary);
  connection_->writing = std::move(queue_.front().payload);
  queue_.pop_front();
  connection_->stream.async_write(boost::asio::buffer(connection_->writing),
                                  [this, generation, keep = connection_](
                                      beast::error_code ec, size_t) { OnWrite(generation, ec); });
}

void WsClient::OnWrite(uint64_t generation, beast::error_code ec) {
  if (generation != generation_) return;
  if (ec) return Fail("write", ec);
  ++sent_;
  writing_ = false;
  if (!queue_.empty()) DoWrite();
}

void WsClient::Fail(const std::string& what, beast::error_code ec) {
  ++generation_;
  const bool was_connected = connected_.exchange(false);
  const std::string reason = ec ? what + ": " + ec.message() : what;
  {
    std::lock_guard lock(error_mutex_);
    last_error_ = reason;
  }
  dropped_ += queue_.size();
  queue_.clear();
  writing_ = false;
  // The stream is replaced, not reused: its pending handlers (which keep it alive) complete
  // with the old generation and do nothing. Closing the socket makes them complete at once.
  if (connection_) {
    beast::error_code ignored;
    beast::get_lowest_layer(connection_->stream).socket().close(ignored);
  }
  if (was_connected && handlers_.on_close) handlers_.on_close(reason);
  retry_timer_.expires_after(backoff_);
  backoff_ = std::min(backoff_ * 2, options_.max_backoff);
  retry_timer_.async_wait([this](beast::error_code ec) {
    if (!ec) Connect();
  });
}

std::unique_ptr<WsLink> MakeWsClient(const std::string& url, const std::string& subprotocol,
                                     WsLink::Handlers handlers) {
  return std::make_unique<WsClient>(url, subprotocol, std::move(handlers));
}

}  // namespace teleop::server::net
