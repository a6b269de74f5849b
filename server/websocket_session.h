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

namespace teleop::server {

/// Tracks WebSocket frame headers in the bytes a server reads and rewrites the opcode
/// of each text frame to binary, remembering per data message whether it was text.
/// Beast then never validates UTF-8 (it would fail the connection with 1007); the
/// session validates it itself and replies with a JSON error instead.
class WsFrameScanner {
 public:
  /// Scans the next `size` bytes read from the client, in place.
  void Scan(unsigned char* data, size_t size);
  /// Whether the oldest data message not yet popped was sent as text.
  bool PopWasText();

 private:
  enum class State { kFirst, kLength, kExtended, kMask, kPayload };
  void EndOfHeader();

  State state_ = State::kFirst;
  bool masked_ = false;
  int left_ = 0;  // extended length or mask bytes still to come
  uint64_t length_ = 0;
  uint64_t payload_left_ = 0;
  std::deque<bool> was_text_;
};

/// The stream under a server-side websocket::stream: a beast::tcp_stream whose reads
/// pass through a WsFrameScanner.
class WsScanningStream {
 public:
  using executor_type = boost::beast::tcp_stream::executor_type;

  /// Takes the connected socket.
  explicit WsScanningStream(boost::asio::ip::tcp::socket&& socket)
      : next_(std::move(socket)),
        beast_wait_(next_.get_executor()),
        batch_wait_(next_.get_executor()) {}
  /// The executor (the connection's strand).
  executor_type get_executor() noexcept { return next_.get_executor(); }
  /// The TCP stream below.
  boost::beast::tcp_stream& next_layer() noexcept { return next_; }
  /// The scanner of what was read.
  WsFrameScanner& scanner() noexcept { return scanner_; }

  /// Reads some bytes and scans them before the completion handler sees them.
  template <class MutableBuffers, class Token>
  auto async_read_some(const MutableBuffers& buffers, Token&& token) {
    return boost::asio::async_compose<Token, void(boost::beast::error_code, size_t)>(
        ReadOp<MutableBuffers>{*this, buffers}, token, next_);
  }
  /// Writes some bytes of Beast's own frames (the upgrade response, pong, ping, close)
  /// unchanged; while the session's batch write is on the wire it waits for it, so
  /// frames never interleave.
  template <class ConstBuffers, class Token>
  auto async_write_some(const ConstBuffers& buffers, Token&& token) {
    return boost::asio::async_compose<Token, void(boost::beast::error_code, size_t)>(
        WriteOp<ConstBuffers>{*this, buffers}, token, next_);
  }

  /// Whether one of Beast's frames waits, is being written or is only partly written: the
  /// session must not start a batch then, but WaitForBeast().
  bool BeastBusy() const { return beast_waiting_ || beast_writing_ || beast_frame_open_; }
  /// Calls `handler(error_code)` once Beast's frame is out (the strand, 10 ms at most).
  template <class Handler>
  void WaitForBeast(Handler&& handler) {
    batch_wait_.expires_after(std::chrono::milliseconds(10));
    batch_wait_.async_wait(std::forward<Handler>(handler));
  }
  /// Marks the session's batch as on the wire.
  void BeginBatch() { batch_writing_ = true; }
  /// Marks the batch as written; a Beast frame waiting for it goes now.
  void EndBatch() {
    batch_writing_ = false;
    if (beast_waiting_) beast_wait_.cancel();
  }

 private:
  template <class MutableBuffers>
  struct ReadOp {
    WsScanningStream& stream;
    MutableBuffers buffers;
    bool started = false;
    template <class Self>
    void operator()(Self& self, boost::beast::error_code ec = {}, size_t bytes = 0) {
      if (!started) {
        started = true;
        return stream.next_.async_read_some(buffers, std::move(self));
      }
      size_t left = bytes;
      for (auto it = boost::asio::buffer_sequence_begin(buffers);
           left > 0 && it != boost::asio::buffer_sequence_end(buffers); ++it) {
        const boost::asio::mutable_buffer piece = *it;
        const size_t used = std::min(left, piece.size());
        stream.scanner_.Scan(static_cast<unsigned char*>(piece.data()), used);
        left -= used;
      }
      self.complete(ec, bytes);
    }
  };

  template <class ConstBuffers>
  struct WriteOp {
    WsScanningStream& stream;
    ConstBuffers buffers;
    bool started = false;
    template <class Self>
    void operator()(Self& self, boost::beast::error_code ec = {}, size_t bytes = 0) {
      if (!started) {  // here `ec` can only be the wake-up (cancel) of beast_wait_
        if (stream.batch_writing_) {
          stream.beast_waiting_ = true;
          stream.beast_wait_.expires_after(std::chrono::milliseconds(10));
          return stream.beast_wait_.async_wait(std::move(self));
        }
        stream.beast_waiting_ = false;
        started = true;
        stream.beast_writing_ = true;
        return stream.next_.async_write_some(buffers, std::move(self));
      }
      stream.beast_writing_ = false;
      // After a short write Beast goes on with the rest of its frame, before anything else.
      stream.beast_frame_open_ = !ec && bytes < boost::asio::buffer_size(buffers);
      if (!stream.beast_frame_open_) stream.batch_wait_.cancel();  // wakes a waiting batch
      self.complete(ec, bytes);
    }
  };

  boost::beast::tcp_stream next_;
  WsFrameScanner scanner_;
  // The write gate between Beast's frames and the session's batches (strand only).
  boost::asio::steady_timer beast_wait_;  // a Beast frame waiting for a batch
  boost::asio::steady_timer batch_wait_;  // a batch waiting for a Beast frame
  bool beast_waiting_ = false;
  bool beast_writing_ = false;
  bool beast_frame_open_ = false;
  bool batch_writing_ = false;
};

/// WebSocket teardown of a WsScanningStream: that of its TCP stream.
template <class Handler>
void async_teardown(boost::beast::role_type role, WsScanningStream& stream, Handler&& handler) {
  boost::beast::async_teardown(role, stream.next_layer(), std::forward<Handler>(handler));
}
/// Synchronous teardown (unused by the server, required by Beast's interface).
inline void teardown(boost::beast::role_type role, WsScanningStream& stream,
                     boost::beast::error_code& ec) {
  boost::beast::teardown(role, stream.next_layer(), ec);
}

/// Longest header of an unmasked (server to client) WebSocket frame.
inline constexpr size_t kMaxFrameHeader = 10;

/// Writes the header of one unmasked, final WebSocket frame (RFC 6455 §5.2) of `length`
/// payload bytes, text or `binary`, into `out`; returns its size (2, 4 or 10 bytes).
size_t EncodeFrameHeader(bool binary, uint64_t length, unsigned char* out);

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
