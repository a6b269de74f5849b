#pragma once

#include <algorithm>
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
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "server/net/foxglove_protocol.h"
#include "server/net/http_context.h"
#include "server/net/published_message.h"
#include "server/net/rosbridge_protocol.h"
#include "server/net/service_calls.h"
#include "server/net/ws_batch_writer.h"

namespace teleop::server::net {

/// One WebSocket client at /ws (DESIGN.md §7): its protocol and its queue, whatever stream
/// it runs on (WebsocketConnection<Stream> is the connection itself). Its queue holds the
/// newest unsent messages of each topic, as many as the topic's queue length (1 unless a
/// rosbridge subscribe asked for more, at most RosbridgeProtocol::kMaxQueueLength; an older
/// one beyond it is dropped and counted) plus up to kMaxReplies service replies. Everything queued
/// goes out together as one batch, written by a WsBatchWriter (ServerOptions::ws_direct_send picks
/// how on a plain stream): a publisher's Deliver() starts the write from its own thread if the
/// writer can, a reply from the strand.
///
/// Client messages are rosbridge v2 (RosbridgeProtocol, server/net/rosbridge_protocol.h): a
/// new session receives nothing until it subscribes; any bad message gets a status error
/// and the connection stays up. A client that negotiated the Foxglove subprotocol speaks
/// FoxgloveProtocol instead (server/net/foxglove_protocol.h): the same topics, each message
/// framed as message data with its subscription id. Service calls go through CallService
/// (server/net/service_calls.h): role, control lease, audit.
class WebsocketSession : public std::enable_shared_from_this<WebsocketSession>,
                         protected WsBatchSource,
                         private RosbridgePeer,
                         private FoxglovePeer {
 public:
  static constexpr size_t kMaxReplies = 64;  ///< queued replies kept per client

  virtual ~WebsocketSession();
  WebsocketSession(const WebsocketSession&) = delete;
  WebsocketSession& operator=(const WebsocketSession&) = delete;

  /// Queues each of `messages` whose topic this client is subscribed to, dropping (and
  /// counting) the oldest unsent one of its topic when that topic's queue is full, then, if no
  /// write is in flight, starts one (WsBatchWriter::WriteNow). Thread-safe, never blocks on the
  /// socket.
  void Deliver(std::span<const PublishedMessage> messages);
  /// Queues a JSON reply (service response or error). Thread-safe.
  void Reply(const nlohmann::json& message);
  /// Whether this client receives `topic`. Thread-safe.
  bool Subscribed(const std::string& topic) const;
  /// {"id","role","subscribed":[...],"sent","drops","queued" (topic messages waiting,
  /// at most the queue length per topic),"replies_queued"}. Thread-safe.
  nlohmann::json Stats() const;
  /// Handles one complete client message (`was_text`: it came as a text frame): parses
  /// and dispatches it, answering through Reply(). Public as a seam for tests and fuzzing.
  void HandleMessage(const std::string& text, bool was_text);
  /// Closes the connection if a write has been waiting for the client longer than
  /// `limit_ns` at `now_ns` (steady clock); returns whether it did. Also closes (returning
  /// false) a session that has not authenticated within ServerOptions::ws_auth_deadline.
  /// Thread-safe.
  bool CloseIfStalled(int64_t now_ns, int64_t limit_ns);
  /// Process-unique id of this session.
  uint64_t id() const { return id_; }

 protected:
  /// `grant`: what the upgrade's credentials earned (kOperator grants operator services;
  /// kNone: none yet, the client may only authenticate, within ServerOptions::ws_auth_deadline,
  /// with rosbridge's auth op); `address` is the client's, `session_id` the public id of the
  /// browser session it authenticated with (empty: a token, or none). The connection sets
  /// writer_ in its constructor. `foxglove`: the client negotiated the Foxglove protocol.
  WebsocketSession(std::shared_ptr<ServerContext> context, Access::Grant grant, std::string address,
                   const std::string& session_id, bool foxglove = false);
  /// Marks the session closed, shuts the writer down and logs `ec` unless it is a normal end.
  void Fail(boost::beast::error_code ec, const char* what);
  /// Joins the hub and greets the client (after the handshake, on the strand).
  void Start();
  /// Answers a client message over the size limit (read and discarded as it arrived).
  void RefuseOversized();
  /// Closes the socket now (posted to the strand; a stalled writer).
  virtual void CloseSocket() = 0;

  std::shared_ptr<ServerContext> context_;
  std::unique_ptr<WsBatchWriter> writer_;

 private:
  // The RosbridgePeer part, what protocol_ asks of this session.
  void Send(const nlohmann::json& message) override { Reply(message); }
  // The FoxglovePeer part (Send, CallService and CountBadMessage are shared).
  void SendBinary(std::string bytes) override;
  void SetChannelSubscription(size_t topic, std::optional<uint32_t> subscription) override;
  void QueueReplyLocked(std::shared_ptr<const std::string> buffer, bool binary);
  void SetSubscription(size_t topic, bool on, int64_t throttle_ns, size_t queue_length) override;
  void CallService(const std::string& name, const nlohmann::json& args,
                   std::function<void(const ServiceResult&)> done) override;
  void CountBadMessage() override;
  Access::Check Authenticate(const Access::RosAuth& auth) override;
  const char* RoleNameLocked() const;
  void SetCallerRole(Access::Grant grant);  // caller_'s role and label (the reader's thread)
  // The write side (websocket_session_write.cpp): `writing_` is set while writer_ has a
  // write going on; the WsBatchSource part is what the writer calls.
  void ScheduleWriteLocked();  // starts a write on the strand unless one is going on
  bool TakeBatch(std::vector<WsOutgoing>& batch) override;
  void BatchWritten(const std::vector<WsOutgoing>& batch) override;
  void WriteFailed(boost::beast::error_code ec) override;
  std::shared_ptr<void> KeepAlive() override { return shared_from_this(); }

  const uint64_t id_;
  const int64_t opened_ns_;     // steady clock
  Caller caller_;               // for the lease and the audit log; changed by the reader only
  RosbridgeProtocol protocol_;  // used by the reading side only
  std::unique_ptr<FoxgloveProtocol> foxglove_;         // set: the client speaks Foxglove instead
  mutable std::mutex mutex_;                           // guards everything below
  Access::Grant grant_;                                // what the client's credentials earned
  uint64_t subscribed_ = 0;                            // bit i: Hub::Topics()[i]
  std::vector<std::deque<PublishedMessage>> pending_;  // by topic index, oldest first
  std::vector<size_t> queue_length_;                   // by topic index: most kept pending
  std::vector<int64_t> throttle_ns_;                   // by topic index: rosbridge throttle_rate
  std::vector<int64_t> last_queued_ns_;                // by topic index: published_ns last queued
  std::deque<size_t> order_;  // the topic index of each pending message, oldest first
  std::vector<int64_t> channel_subscription_;  // by topic index: Foxglove subscription id, -1
  std::deque<std::pair<std::shared_ptr<const std::string>, bool>> replies_;  // (buffer, binary)
  bool writing_ = false;
  bool closed_ = false;
  uint64_t sent_ = 0;
  uint64_t drops_ = 0;
};

}  // namespace teleop::server::net
