#pragma once

#include <atomic>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "server/api/ws_link.h"

namespace teleop::server::net {

/// The parts of a ws://HOST:PORT[/PATH] URL.
struct WsUrl {
  std::string host;  ///< name or address (IPv6 without brackets)
  std::string port;  ///< "80" when the URL has none
  std::string target = "/";
};

/// Parses ws://HOST[:PORT][/PATH] (IPv6 as ws://[::1]:PORT). Throws std::invalid_argument
/// naming the URL for anything else (wss:// included: not supported by this client).
WsUrl ParseWsUrl(const std::string& url);

/// Reconnect and queue settings of a WsClient.
struct WsClientOptions {
  std::chrono::milliseconds min_backoff{200};       ///< first wait after a failure
  std::chrono::milliseconds max_backoff{5000};      ///< the wait doubles up to this
  std::chrono::milliseconds connect_timeout{3000};  ///< resolve + TCP connect + handshake
  size_t max_queue = 64;  ///< frames waiting to be written; the oldest is dropped beyond it
};

/// A WebSocket client over Beast on its own thread and io_context: connects, reconnects
/// with doubling backoff, writes queued frames one at a time and reads until the connection
/// fails. Handlers run on its thread; Send* may be called from any thread.
class WsClient final : public WsLink {
 public:
  /// Throws std::invalid_argument on a malformed `url`. Nothing connects before Start().
  WsClient(const std::string& url, std::string subprotocol, Handlers handlers,
           WsClientOptions options = {});
  /// Stops the thread; the socket closes with it.
  ~WsClient() override;
  WsClient(const WsClient&) = delete;
  WsClient& operator=(const WsClient&) = delete;

  void Start() override;
  void SendText(std::string text) override { Send(std::move(text), false); }
  void SendBinary(std::string bytes) override { Send(std::move(bytes), true); }
  bool connected() const override { return connected_.load(); }
  nlohmann::json Stats() const override;

 private:
  using Stream = boost::beast::websocket::stream<boost::beast::tcp_stream>;
  struct Frame {
    std::string payload;
    bool binary = false;
  };
  /// One connection attempt: everything its pending operations touch, kept alive by them.
  struct Connection {
    explicit Connection(boost::asio::io_context& io) : stream(io) {}
    Stream stream;
    boost::beast::flat_buffer read_buffer;
    boost::beast::websocket::response_type response;
    std::string writing;  ///< the payload of the write in flight
  };

  void Send(std::string payload, bool binary);
  void Connect();
  void OnResolve(uint64_t generation, boost::beast::error_code ec,
                 boost::asio::ip::tcp::resolver::results_type results);
  void OnConnect(uint64_t generation, boost::beast::error_code ec);
  void OnHandshake(uint64_t generation, boost::beast::error_code ec);
  void DoRead();
  void OnRead(uint64_t generation, boost::beast::error_code ec);
  void DoWrite();
  void OnWrite(uint64_t generation, boost::beast::error_code ec);
  /// Drops the connection (`what` failed with `ec`) and schedules the next attempt.
  void Fail(const std::string& what, boost::beast::error_code ec);

  std::string url_;
  WsUrl parts_;
  std::string subprotocol_;
  Handlers handlers_;
  WsClientOptions options_;

  boost::asio::io_context io_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_{
      io_.get_executor()};
  boost::asio::ip::tcp::resolver resolver_{io_};
  boost::asio::steady_timer retry_timer_{io_};
  std::shared_ptr<Connection> connection_;  ///< replaced on each connect
  std::deque<Frame> queue_;
  bool writing_ = false;
  uint64_t generation_ = 0;  ///< bumped by Fail: handlers of an older connection do nothing
  std::chrono::milliseconds backoff_;
  std::thread thread_;

  std::atomic<bool> connected_{false};
  std::atomic<uint64_t> connects_{0}, sent_{0}, dropped_{0};
  mutable std::mutex error_mutex_;
  std::string last_error_;
};

/// The WsLinkFactory of the network side: a WsClient with default options.
std::unique_ptr<WsLink> MakeWsClient(const std::string& url, const std::string& subprotocol,
                                     WsLink::Handlers handlers);

}  // namespace teleop::server::net
