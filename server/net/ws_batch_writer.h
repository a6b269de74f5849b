#pragma once

// The write path of one WebSocket session: it takes the session's pending batch (every
// message queued since the last write), writes it, reports it written or the write failed,
// and tells the session's stall check how long the write in flight has waited.

#include <atomic>
#include <boost/beast/core/error.hpp>
#include <boost/beast/websocket/stream.hpp>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "server/net/ws_framing.h"

namespace teleop::server::net {

/// One message of a batch.
struct WsOutgoing {
  std::shared_ptr<const std::string> buffer;
  bool binary = false;
  size_t topic = SIZE_MAX;   ///< index into Hub::Topics(); SIZE_MAX for a reply
  int64_t published_ns = 0;  ///< steady ns when the hub got it; 0 for a reply
};

/// What a WsBatchWriter needs of its session.
class WsBatchSource {
 public:
  /// Moves everything queued into `batch` (cleared first) and returns true; or, if nothing
  /// is queued or the session closed, ends the session's write (so the next message
  /// queued starts one) and returns false. Thread-safe.
  virtual bool TakeBatch(std::vector<WsOutgoing>& batch) = 0;
  /// Every message of `batch` is out on the socket (any thread).
  virtual void BatchWritten(const std::vector<WsOutgoing>& batch) = 0;
  /// The write failed with `ec`: the connection is done (the strand).
  virtual void WriteFailed(boost::beast::error_code ec) = 0;
  /// A reference that keeps the session (and its stream) alive while a write is queued.
  virtual std::shared_ptr<void> KeepAlive() = 0;

 protected:
  ~WsBatchSource() = default;
};

/// Writes a session's batches. A write started (Write() or WriteNow()) goes on until the
/// source's TakeBatch() returns false; the session starts one only when none is going on.
///
/// Two strategies (ServerOptions::ws_direct_send):
/// - Beast's: each message of a batch is one websocket::stream::async_write on the strand,
///   one after the other (one post per batch, one completion per message).
/// - Direct: the writer frames the batch itself and the publisher's thread sends all of it
///   with one non-blocking sendmsg() on a second descriptor of the socket; only what the
///   socket does not take goes on as an async_write on the strand. Beast's own frames
///   (pong, ping, close) are gated by WsScanningStream so they never interleave.
/// A TLS stream always takes Beast's path: the direct send writes plain bytes on the TCP
/// socket under the stream.
class WsBatchWriter {
 public:
  /// The writer of `source`'s batches on `ws` (both outlive it): the direct send if
  /// `direct_send`, the stream is plain and a second descriptor could be made; else Beast's
  /// path. Defined for PlainStream and TlsStream.
  template <class NextLayer>
  static std::unique_ptr<WsBatchWriter> Make(bool direct_send, WsStream<NextLayer>& ws,
                                             WsBatchSource& source);
  virtual ~WsBatchWriter() = default;

  /// Starts writing on the strand: takes the source's batch there and writes it, then the
  /// next one, until there is none. Thread-safe.
  virtual void Write() = 0;
  /// Starts writing from this thread: the direct send takes the source's batch and sends
  /// as much as the socket takes without blocking (the rest from the strand); Beast's path
  /// is Write(). Thread-safe.
  virtual void WriteNow() { Write(); }
  /// Returns true once, and forgets the write, if the write in flight started more than
  /// `limit_ns` before `now_ns` (steady clock): a client that stopped reading. Thread-safe.
  bool TakeStall(int64_t now_ns, int64_t limit_ns);
  /// Ends the connection for the peer now (the session failed; the strand).
  virtual void Shutdown() {}

 protected:
  explicit WsBatchWriter(WsBatchSource& source) : source_(source) {}
  void WriteNext();               // strand: takes and writes the next batch, if any
  virtual void WriteBatch() = 0;  // strand: writes batch_
  void Finished();                // batch_ is out: report it, then WriteNext()
  void Failed(boost::beast::error_code ec);
  void MarkStarted();
  void MarkIdle() { write_started_ns_.store(0, std::memory_order_relaxed); }

  WsBatchSource& source_;
  std::vector<WsOutgoing> batch_;  // the write in flight (owned by whoever holds the write)

 private:
  std::atomic<int64_t> write_started_ns_{0};  // steady ns of the write in flight, 0 if none
};

}  // namespace teleop::server::net
