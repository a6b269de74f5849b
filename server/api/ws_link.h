#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

namespace teleop::server {

/// An outgoing WebSocket connection the application talks through (a robot-side
/// foxglove_bridge or rosbridge server). Implemented by the network side
/// (server/net/ws_client.h): it connects in the background, reconnects with backoff, and
/// never blocks the caller.
class WsLink {
 public:
  /// Called on the link's own thread.
  struct Handlers {
    /// After each successful handshake (first connect and every reconnect).
    std::function<void()> on_open;
    /// One received message: its payload and whether it was a binary frame.
    std::function<void(const std::string& payload, bool binary)> on_message;
    /// The connection was lost or could not be made (`reason` says why); a reconnect follows.
    std::function<void(const std::string& reason)> on_close;
  };

  virtual ~WsLink() = default;
  /// Starts connecting (call once, after the owner is ready for the handlers).
  virtual void Start() = 0;
  /// Queues a text frame; dropped (and counted) while not connected or when the queue is full.
  virtual void SendText(std::string text) = 0;
  /// Queues a binary frame; dropped like SendText.
  virtual void SendBinary(std::string bytes) = 0;
  /// Whether the handshake is done and the connection is up (any thread).
  virtual bool connected() const = 0;
  /// {"url","connected","connects","sent","dropped","last_error"} (any thread).
  virtual nlohmann::json Stats() const = 0;
};

/// Makes a link to `url` (ws://HOST:PORT[/PATH]) offering `subprotocol` ("": none), not yet
/// started. Throws std::invalid_argument on a malformed URL.
using WsLinkFactory = std::function<std::unique_ptr<WsLink>(
    const std::string& url, const std::string& subprotocol, WsLink::Handlers handlers)>;

}  // namespace teleop::server
