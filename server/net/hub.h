#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <shared_mutex>
#include <string>
#include <vector>

#include "server/api/publisher.h"
#include "server/net/published_message.h"

namespace teleop::server::net {

class WebsocketSession;

/// The fan-out of published messages to WebSocket sessions (DESIGN.md §7).
///
/// A message is serialized once into a shared immutable buffer and handed to every
/// subscribed session; each session keeps only the newest buffer per topic, so its
/// queue never holds more than one message per topic (older ones are dropped and
/// counted). Publish never blocks on a client.
///
/// Text frames: {"op":"publish","topic":T,"stamp_ns":S,"msg":{...}}; S is the capture
/// stamp (ns). Camera frames are binary: one line of JSON
/// {"topic":"/camera/left","camera":"left","stamp_ns":S,"format":"jpeg"}, a '\n' byte
/// (0x0A), then the JPEG bytes. They go only to sessions subscribed to
/// /camera/left or /camera/right.
class Hub : public Publisher {
 public:
  /// Topics a client may subscribe to: the names of the topic table (server/api/services.h),
  /// in its order.
  static const std::vector<std::string>& Topics();
  /// Whether `topic` is one of Topics().
  static bool IsTopic(const std::string& topic);
  /// The index of `topic` in Topics(), or -1.
  static int TopicIndex(const std::string& topic);

  /// While one lives on a thread, that thread's publishes to this hub are held; when the
  /// outermost one ends, each session gets all of them at once (one lock, one write: one
  /// system call per client for a frame's messages instead of one per message).
  class FrameBatch {
   public:
    /// Starts holding this thread's publishes to `hub`.
    explicit FrameBatch(Hub& hub);
    /// Hands the held messages to every session (if outermost; else to the outer batch).
    ~FrameBatch();
    FrameBatch(const FrameBatch&) = delete;
    FrameBatch& operator=(const FrameBatch&) = delete;

   private:
    friend class Hub;
    Hub& hub_;
    FrameBatch* const outer_;
    std::vector<PublishedMessage> held_;  // in publish order
  };

  void Publish(const std::string& topic, const nlohmann::json& msg, int64_t stamp_ns) override;
  void PublishFrame(const std::vector<Message>& messages, int64_t stamp_ns) override;
  void PublishImage(const std::string& camera, const std::string& jpeg, int64_t stamp_ns) override;
  /// Fans an already serialized buffer out on `topic` (text unless `binary`);
  /// `published_ns` (steady clock ns, 0: now) is when the message reached the hub.
  void PublishBuffer(const std::string& topic, std::shared_ptr<const std::string> buffer,
                     bool binary, int64_t published_ns = 0);

  /// Registers a session (after its WebSocket handshake).
  void Join(const std::shared_ptr<WebsocketSession>& session);
  /// Removes a session (from its destructor, on any thread).
  void Leave(const WebsocketSession* session);
  /// Forgets every session and waits until no fan-out holds one, so the server can destroy
  /// its io_context while the pipeline thread still publishes (the sessions must die first).
  void DetachAll();
  /// Whether any session is subscribed to `topic` (e.g. to skip JPEG encoding).
  bool HasSubscribers(const std::string& topic) const override;

  /// Network figures for /stats and /metrics: clients, published, sent, drops (total
  /// and per client), max_queue (largest per-client queue right now).
  nlohmann::json Stats() const;
  nlohmann::json NetworkStats() const override { return Stats(); }
  /// Counts one message dropped by a session (its queue replaced an unsent one).
  void CountDrop() { drops_total_.fetch_add(1, std::memory_order_relaxed); }
  /// Counts one WebSocket message written by a session.
  void CountSent() { sent_total_.fetch_add(1, std::memory_order_relaxed); }
  /// Number of sessions joined.
  size_t ClientCount() const;

  /// Closes every session whose write in flight has waited longer than `limit`
  /// (a client that stopped reading); returns how many it closed.
  size_t CloseStalledWriters(std::chrono::nanoseconds limit);
  /// Counts one session closed for a stalled write.
  void CountWriteTimeout() { write_timeouts_total_.fetch_add(1, std::memory_order_relaxed); }

 private:
  // Fans one message out (PublishedMessage's fields; msg_offset 0: not a JSON topic message).
  void Fan(const std::string& topic, std::shared_ptr<const std::string> buffer, bool binary,
           int64_t published_ns, uint32_t msg_offset, int64_t epoch_ns);
  std::vector<std::shared_ptr<WebsocketSession>> Sessions() const;

  struct Joined {
    const WebsocketSession* session;  // identifies the entry without locking `weak`
    std::weak_ptr<WebsocketSession> weak;
  };
  mutable std::mutex mutex_;
  // Under mutex_ no reference to a session may be dropped that could be its last (its
  // destructor calls Leave, which locks mutex_): Leave never locks a weak_ptr, and
  // Sessions() moves every one it locks out to its caller.
  std::vector<Joined> sessions_;
  mutable std::shared_mutex fanout_mutex_;  ///< shared while a fan-out holds sessions
  std::atomic<uint64_t> published_total_{0};
  std::atomic<uint64_t> sent_total_{0};
  std::atomic<uint64_t> drops_total_{0};
  std::atomic<uint64_t> write_timeouts_total_{0};
};

}  // namespace teleop::server::net
