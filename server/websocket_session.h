#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include "server/http_context.h"

namespace teleop::server {

/// One WebSocket client at /ws (DESIGN.md §7). Writes go one at a time on the
/// session's strand; its queue holds at most the newest message per topic (an older
/// unsent one is dropped and counted) plus up to kMaxReplies service replies.
///
/// Client ops (JSON text): {"op":"subscribe","topic":T}, {"op":"unsubscribe","topic":T},
/// {"op":"call_service","service":S,"args":{...},"id":X} -> {"op":"service_response",
/// "id":X,"service":S,"status":HTTP,"ok":bool,"result":{...}}. Any bad message gets
/// {"op":"error","id":X?,"error":{"code":C,"message":M}} and the connection stays up.
class WebsocketSession : public std::enable_shared_from_this<WebsocketSession> {
 public:
  static constexpr size_t kMaxReplies = 64;  ///< queued replies kept per client

  /// Takes the socket of an upgraded HTTP connection; `control` grants mutating services.
  WebsocketSession(boost::asio::ip::tcp::socket&& socket, std::shared_ptr<ServerContext> context, bool control);
  ~WebsocketSession();

  /// Accepts the upgrade `request` and starts reading.
  void Run(boost::beast::http::request<boost::beast::http::string_body> request);
  /// Queues `buffer` for `topic` if subscribed, replacing (and counting as a drop) an
  /// unsent older one of the same topic. Thread-safe, never blocks on the socket.
  void Enqueue(const std::string& topic, std::shared_ptr<const std::string> buffer, bool binary);
  /// Queues a JSON reply (service response or error). Thread-safe.
  void Reply(const nlohmann::json& message);
  /// Whether this client receives `topic`. Thread-safe.
  bool Subscribed(const std::string& topic) const;
  /// {"id","role","subscribed":[...],"sent","drops","queued" (topic messages waiting,
  /// at most one per topic),"replies_queued"}. Thread-safe.
  nlohmann::json Stats() const;
  /// Process-unique id of this session.
  uint64_t id() const { return id_; }

 private:
  struct Pending {
    std::shared_ptr<const std::string> buffer;
    bool binary = false;
  };

  void OnAccept(boost::beast::error_code ec);
  void DoRead();
  void OnRead(boost::beast::error_code ec, size_t bytes);
  void HandleMessage(const std::string& text, bool was_text);
  void HandleCall(const nlohmann::json& request, const nlohmann::json& id);
  void ReplyError(const nlohmann::json& id, const std::string& code, const std::string& message);
  void ScheduleWriteLocked();
  void WriteNext();
  void OnWrite(boost::beast::error_code ec, size_t bytes);
  void Fail(boost::beast::error_code ec, const char* what);

  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_;
  std::shared_ptr<ServerContext> context_;
  const bool control_;
  const uint64_t id_;
  boost::beast::flat_buffer read_buffer_;
  bool oversized_ = false;
  std::shared_ptr<const std::string> in_flight_;

  mutable std::mutex mutex_;  // guards everything below
  std::set<std::string> subscribed_;
  std::map<std::string, Pending> pending_;
  std::deque<std::string> order_;
  std::deque<std::shared_ptr<const std::string>> replies_;
  bool writing_ = false;
  bool closed_ = false;
  uint64_t sent_ = 0;
  uint64_t drops_ = 0;
};

}  // namespace teleop::server
