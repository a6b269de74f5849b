#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <boost/asio/compose.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/http_context.h"
#include "server/ws_framing.h"

namespace teleop::server {

/// One WebSocket client at /ws (DESIGN.md §7). Its queue holds at most the newest
/// message per topic (an older unsent one is dropped and counted) plus up to
/// kMaxReplies service replies. Everything queued goes out together: the session frames
/// each message itself and writes the batch with one gather write on its strand, so a
/// frame's messages cost one system call per client, not one per message (Beast still
/// reads, and writes its own control frames, never interleaved with a batch).
///
/// Client ops (JSON text): {"op":"subscribe","topic":T}, {"op":"unsubscribe","topic":T},
/// {"op":"call_service","service":S,"args":{...},"id":X} -> {"op":"service_response",
/// "id":X,"service":S,"status":HTTP,"ok":bool,"result":{...}}. Any bad message gets
/// {"op":"error","id":X?,"error":{"code":C,"message":M}} and the connection stays up.
class WebsocketSession : public std::enable_shared_from_this<WebsocketSession> {
 public:
  static constexpr size_t kMaxReplies = 64;  ///< queued replies kept per client

  /// Takes the socket of an upgraded HTTP connection; `control` grants mutating services.
  WebsocketSession(boost::asio::ip::tcp::socket&& socket, std::shared_ptr<ServerContext> context,
                   bool control);
  ~WebsocketSession();

  /// Accepts the upgrade `request` and starts reading.
  void Run(boost::beast::http::request<boost::beast::http::string_body> request);
  /// Queues `buffer` for topic number `topic` (an index into Hub::Topics()) if
  /// subscribed, replacing (and counting as a drop) an unsent older one of the same
  /// topic. `published_ns` (steady clock) is when the hub got it; without `wake` it waits
  /// for the next Wake() (or write). Thread-safe, never blocks on the socket.
  void Enqueue(size_t topic, std::shared_ptr<const std::string> buffer, bool binary,
               int64_t published_ns, bool wake = true);
  /// Starts a write if anything is queued and none is in flight. Thread-safe.
  void Wake();
  /// Queues a JSON reply (service response or error). Thread-safe.
  void Reply(const nlohmann::json& message);
  /// Whether this client receives `topic`. Thread-safe.
  bool Subscribed(const std::string& topic) const;
  /// {"id","role","subscribed":[...],"sent","drops","queued" (topic messages waiting,
  /// at most one per topic),"replies_queued"}. Thread-safe.
  nlohmann::json Stats() const;
  /// Handles one complete client message (`was_text`: it came as a text frame): parses
  /// and dispatches it, answering through Reply(). Public as a seam for tests and fuzzing.
  void HandleMessage(const std::string& text, bool was_text);
  /// Closes the connection if a write has been waiting for the client longer than
  /// `limit_ns` at `now_ns` (steady clock); returns whether it did. Thread-safe.
  bool CloseIfStalled(int64_t now_ns, int64_t limit_ns);
  /// Process-unique id of this session.
  uint64_t id() const { return id_; }

 private:
  struct Pending {
    std::shared_ptr<const std::string> buffer;  // null: nothing pending for the topic
    bool binary = false;
    int64_t published_ns = 0;
  };
  struct Outgoing {  // one message of a batch, with its frame header
    std::shared_ptr<const std::string> buffer;
    bool binary = false;
    size_t topic = SIZE_MAX;  // index into Hub::Topics(); SIZE_MAX for a reply
    int64_t published_ns = 0;
    std::array<unsigned char, kMaxFrameHeader> header{};
  };

  void OnAccept(boost::beast::error_code ec);
  void DoRead();
  void OnRead(boost::beast::error_code ec, size_t bytes);
  void HandleCall(const nlohmann::json& request, const nlohmann::json& id);
  void ReplyError(const nlohmann::json& id, const std::string& code, const std::string& message);
  void ScheduleWriteLocked();
  void WriteNext();
  void OnWrite(boost::beast::error_code ec, size_t bytes);
  void Fail(boost::beast::error_code ec, const char* what);

  boost::beast::websocket::stream<WsScanningStream> ws_;
  std::shared_ptr<ServerContext> context_;
  const bool control_;
  const uint64_t id_;
  boost::beast::flat_buffer read_buffer_;
  bool oversized_ = false;
  std::vector<Outgoing> batch_;  // the messages of the write in flight (strand only)
  std::vector<boost::asio::const_buffer> batch_buffers_;
  std::atomic<int64_t> write_started_ns_{0};  // steady ns of the write in flight, 0 if none

  mutable std::mutex mutex_;      // guards everything below
  uint64_t subscribed_ = 0;       // bit i: Hub::Topics()[i]
  std::vector<Pending> pending_;  // by topic index
  std::deque<size_t> order_;      // topic indices with a pending message, oldest first
  std::deque<std::shared_ptr<const std::string>> replies_;
  bool writing_ = false;
  bool closed_ = false;
  uint64_t sent_ = 0;
  uint64_t drops_ = 0;
};

}  // namespace teleop::server
