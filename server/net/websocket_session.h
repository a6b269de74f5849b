#pragma once

#include <sys/uio.h>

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
#include <span>
#include <string>
#include <vector>

#include "server/net/http_context.h"
#include "server/net/published_message.h"
#include "server/net/ws_framing.h"

namespace teleop::server::net {

/// One WebSocket client at /ws (DESIGN.md §7). Its queue holds at most the newest
/// message per topic (an older unsent one is dropped and counted) plus up to
/// kMaxReplies service replies. Everything queued goes out together: the session frames
/// each message itself and writes the batch with one gather write, so a frame's messages
/// cost one system call per client, not one per message (Beast still reads, and writes
/// its own control frames, never interleaved with a batch). A publisher's Deliver() sends the
/// batch at once from its own thread (non-blocking: no post and no completion handler per
/// client); only what the socket does not take goes on as an async_write on the strand.
///
/// Client ops (JSON text): {"op":"subscribe","topic":T}, {"op":"unsubscribe","topic":T},
/// {"op":"call_service","service":S,"args":{...},"id":X} -> {"op":"service_response",
/// "id":X,"service":S,"status":HTTP,"ok":bool,"result":{...}}; S is a name or ROS name of
/// the service table (server/api/services.h), whose role an observer's call must allow
/// (else 403; an unknown S is 404). Any bad message gets
/// {"op":"error","id":X?,"error":{"code":C,"message":M}} and the connection stays up.
class WebsocketSession : public std::enable_shared_from_this<WebsocketSession> {
 public:
  static constexpr size_t kMaxReplies = 64;  ///< queued replies kept per client

  /// Takes the socket of an upgraded HTTP connection; `control` grants operator services.
  WebsocketSession(boost::asio::ip::tcp::socket&& socket, std::shared_ptr<ServerContext> context,
                   bool control);
  ~WebsocketSession();

  /// Accepts the upgrade `request` and starts reading.
  void Run(boost::beast::http::request<boost::beast::http::string_body> request);
  /// Queues each of `messages` whose topic this client is subscribed to, replacing (and
  /// counting as a drop) an unsent older one of the same topic, then, if no write is in
  /// flight, sends everything queued from the calling thread without blocking (the rest,
  /// if the socket is full, from the strand). Thread-safe, never blocks on the socket.
  void Deliver(std::span<const PublishedMessage> messages);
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
  // The write path. Whoever sets `writing_` owns the write (batch_, batch_buffers_,
  // iovecs_) until it clears it; a post to the strand hands it over.
  void ScheduleWriteLocked();                               // the write starts on the strand
  void WriteNowLocked(std::unique_lock<std::mutex>& lock);  // it starts on this thread
  bool TakeBatchLocked();  // moves everything queued into batch_; false if nothing was
  size_t FrameMessages();  // batch_ -> batch_buffers_ with frame headers; the byte count
  void SendNow();          // one non-blocking sendmsg, the rest from the strand
  void FinishSend();       // after a SendNow() that wrote everything
  void CountBatch();
  void WriteNext();   // strand: takes and writes the next batch, if any
  void WriteBatch();  // strand: async_write of batch_ once Beast's frame is out
  void WriteOut();    // strand: async_write of what batch_buffers_ still holds
  void OnWrite(boost::beast::error_code ec, size_t bytes);
  void Fail(boost::beast::error_code ec, const char* what);

  boost::beast::websocket::stream<WsScanningStream> ws_;
  std::shared_ptr<ServerContext> context_;
  const bool control_;
  const uint64_t id_;
  boost::beast::flat_buffer read_buffer_;
  bool oversized_ = false;
  // A second descriptor of the socket for sends off the strand: Beast may close its own
  // at any time on the strand, and this one stays valid (never reused) until the
  // destructor. -1 if it could not be made: every write then goes through the strand.
  int direct_fd_ = -1;
  // The write in flight (whoever holds `writing_`: the thread that started it, then the
  // strand).
  std::vector<Outgoing> batch_;
  std::vector<boost::asio::const_buffer> batch_buffers_;
  std::vector<iovec> iovecs_;
  std::atomic<int64_t> write_started_ns_{0};  // steady ns of the write in flight, 0 if none

  mutable std::mutex mutex_;               // guards everything below
  uint64_t subscribed_ = 0;                // bit i: Hub::Topics()[i]
  std::vector<PublishedMessage> pending_;  // by topic index; null buffer: none pending
  std::deque<size_t> order_;               // topic indices with a pending message, oldest first
  std::deque<std::shared_ptr<const std::string>> replies_;
  bool writing_ = false;
  bool closed_ = false;
  uint64_t sent_ = 0;
  uint64_t drops_ = 0;
};

}  // namespace teleop::server::net
