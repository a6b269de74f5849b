#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace teleop::server {

/// Where the application publishes (DESIGN.md §7 topics). Implemented by the network
/// side; every method returns quickly and never blocks the caller on a client.
class Publisher {
 public:
  /// One message of a frame: its topic (e.g. "/hand/joint_states") and body.
  struct Message {
    std::string topic;
    nlohmann::json msg;
  };

  virtual ~Publisher() = default;
  /// Publishes `msg` on `topic`; stamp_ns is the capture stamp.
  virtual void Publish(const std::string& topic, const nlohmann::json& msg, int64_t stamp_ns) = 0;
  /// Publishes one frame's messages together, in order: each client gets those it
  /// subscribes to in one write.
  virtual void PublishFrame(const std::vector<Message>& messages, int64_t stamp_ns) = 0;
  /// Publishes a binary frame (JPEG of camera `camera`, "left" or "right") to subscribers.
  virtual void PublishImage(const std::string& camera, const std::string& jpeg,
                            int64_t stamp_ns) = 0;
  /// Whether any client subscribes to `topic` (e.g. to skip encoding camera images).
  virtual bool HasSubscribers(const std::string& topic) const = 0;
  /// The network side's figures for /stats: clients, published, sent, drops, per client.
  virtual nlohmann::json NetworkStats() const = 0;
};

}  // namespace teleop::server
