#pragma once

// WebSocket framing below the session (RFC 6455): the read-side frame scanner, the stream
// layer that gates Beast's own writes against the session's batches, and server frame headers.

#include <algorithm>
#include <array>
#include <boost/asio/compose.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <chrono>
#include <cstdint>
#include <deque>
#include <mutex>

#include "server/net/streams.h"

namespace teleop::server::net {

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

/// The stream under a server-side websocket::stream: a PlainStream or TlsStream
/// (server/net/streams.h) whose decrypted reads pass through a WsFrameScanner.
template <class NextLayer>
class WsScanningStream {
 public:
  using executor_type = typename NextLayer::executor_type;

  /// Takes the connected stream.
  explicit WsScanningStream(NextLayer&& next)
      : next_(std::move(next)),
        beast_wait_(next_.get_executor()),
        batch_wait_(next_.get_executor()) {}
  /// The executor (the connection's strand).
  executor_type get_executor() noexcept { return next_.get_executor(); }
  /// The stream below (TCP, or TLS over TCP).
  NextLayer& next_layer() noexcept { return next_; }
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

  /// Claims the socket for one of the session's batches unless one of Beast's frames
  /// waits, is being written or is only partly written (then WaitForBeast()).
  /// Thread-safe: a batch may be sent from any thread that holds the session's write.
  bool TryBeginBatch() {
    std::lock_guard lock(gate_mutex_);
    if (beast_waiting_ || beast_writing_ || beast_frame_open_) return false;
    batch_writing_ = true;
    return true;
  }
  /// Calls `handler(error_code)` once Beast's frame is out (the strand, 10 ms at most).
  template <class Handler>
  void WaitForBeast(Handler&& handler) {
    batch_wait_.expires_after(std::chrono::milliseconds(10));
    batch_wait_.async_wait(std::forward<Handler>(handler));
  }
  /// Releases the socket after a batch; returns whether a Beast frame waits for it, which
  /// WakeBeast() on the strand then lets go at once (else it goes within 10 ms).
  /// Thread-safe.
  bool EndBatch() {
    std::lock_guard lock(gate_mutex_);
    batch_writing_ = false;
    return beast_waiting_;
  }
  /// Wakes a Beast frame waiting for a batch (strand only).
  void WakeBeast() { beast_wait_.cancel(); }

 private:
  template <class MutableBuffers>
  struct ReadOp {
    WsScanningStream<NextLayer>& stream;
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
    WsScanningStream<NextLayer>& stream;
    ConstBuffers buffers;
    bool started = false;
    template <class Self>
    void operator()(Self& self, boost::beast::error_code ec = {}, size_t bytes = 0) {
      if (!started) {  // here `ec` can only be the wake-up (cancel) of beast_wait_
        std::unique_lock lock(stream.gate_mutex_);
        if (stream.batch_writing_) {
          stream.beast_waiting_ = true;
          lock.unlock();
          stream.beast_wait_.expires_after(std::chrono::milliseconds(10));
          return stream.beast_wait_.async_wait(std::move(self));
        }
        stream.beast_waiting_ = false;
        stream.beast_writing_ = true;
        lock.unlock();
        started = true;
        return stream.next_.async_write_some(buffers, std::move(self));
      }
      bool frame_open = false;
      {
        std::lock_guard lock(stream.gate_mutex_);
        stream.beast_writing_ = false;
        // After a short write Beast goes on with the rest of its frame, before anything else.
        frame_open = stream.beast_frame_open_ = !ec && bytes < boost::asio::buffer_size(buffers);
      }
      if (!frame_open) stream.batch_wait_.cancel();  // wakes a waiting batch
      self.complete(ec, bytes);
    }
  };

  NextLayer next_;
  WsFrameScanner scanner_;
  // The write gate between Beast's frames and the session's batches. The timers are the
  // strand's; the flags are guarded by gate_mutex_, as a batch may start on any thread.
  boost::asio::steady_timer beast_wait_;  // a Beast frame waiting for a batch
  boost::asio::steady_timer batch_wait_;  // a batch waiting for a Beast frame
  std::mutex gate_mutex_;
  bool beast_waiting_ = false;
  bool beast_writing_ = false;
  bool beast_frame_open_ = false;
  bool batch_writing_ = false;
};

/// WebSocket teardown of a WsScanningStream: that of the stream below (a TLS stream
/// sends its close_notify first).
template <class NextLayer, class Handler>
void async_teardown(boost::beast::role_type role, WsScanningStream<NextLayer>& stream,
                    Handler&& handler) {
  using boost::beast::websocket::async_teardown;
  async_teardown(role, stream.next_layer(), std::forward<Handler>(handler));
}
/// Synchronous teardown (unused by the server, required by Beast's interface).
template <class NextLayer>
void teardown(boost::beast::role_type role, WsScanningStream<NextLayer>& stream,
              boost::beast::error_code& ec) {
  using boost::beast::websocket::teardown;
  teardown(role, stream.next_layer(), ec);
}

/// The server-side WebSocket over `NextLayer` (PlainStream or TlsStream).
template <class NextLayer>
using WsStream = boost::beast::websocket::stream<WsScanningStream<NextLayer>>;

/// Longest header of an unmasked (server to client) WebSocket frame.
inline constexpr size_t kMaxFrameHeader = 10;

/// Writes the header of one unmasked, final WebSocket frame (RFC 6455 §5.2) of `length`
/// payload bytes, text or `binary`, into `out`; returns its size (2, 4 or 10 bytes).
size_t EncodeFrameHeader(bool binary, uint64_t length, unsigned char* out);

}  // namespace teleop::server::net
