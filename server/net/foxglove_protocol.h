#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "server/api/controller.h"

namespace teleop::server::net {

/// What a WebSocket session does for the Foxglove protocol (implemented by
/// WebsocketSession; a fake in tests). Every method returns quickly.
class FoxglovePeer {
 public:
  virtual ~FoxglovePeer() = default;
  /// Queues one JSON (text) message to the client.
  virtual void Send(const nlohmann::json& message) = 0;
  /// Queues one binary message to the client.
  virtual void SendBinary(std::string bytes) = 0;
  /// Topic `topic` (index into Hub::Topics()) goes to the client as message data framed
  /// with `subscription` (FoxgloveProtocol::MessageFrame), or no longer (nullopt).
  virtual void SetChannelSubscription(size_t topic, std::optional<uint32_t> subscription) = 0;
  /// Runs table service `name` (the role already checked) off the socket thread, then
  /// calls `done` with its result, on any thread; the peer lives until `done` has run.
  virtual void CallService(const std::string& name, const nlohmann::json& args,
                           std::function<void(const ServiceResult&)> done) = 0;
  /// Counts one client message refused with an error.
  virtual void CountBadMessage() = 0;
};

/// What a fetchAsset request gets: the file's bytes, or why not.
struct AssetReply {
  bool ok = false;
  std::string bytes_or_error;  ///< the asset's bytes (ok) or the error message
};

/// The server side of the Foxglove WebSocket protocol (foxglove/ws-protocol docs/spec.md,
/// subprotocol "foxglove.websocket.v1"), one per session that negotiated it. Greet() sends
/// serverInfo (capabilities: services, parameters), one channel per JSON topic of the topic
/// table (encoding "json", the ROS 2 type as schemaName, its JSON schema) and every table
/// service (the ROS name, request and response as JSON). The client's subscribe/unsubscribe
/// turn topics on and off; its binary service call requests run through the peer (operator
/// services need the operator token, else serviceCallFailure); getParameters answers
/// /robot_description (the URDF); with `fetch_asset` set (capability "assets"), fetchAsset
/// answers the URDF's mesh URIs (package://, relative) so the 3D panel draws the meshes. Errors are
/// status messages (level 2) and the connection stays up. Not thread-safe: one reader calls it.
class FoxgloveProtocol {
 public:
  static constexpr std::string_view kSubprotocol = "foxglove.websocket.v1";
  /// Binary opcodes of the specification.
  static constexpr uint8_t kMessageData = 0x01;          ///< server -> client
  static constexpr uint8_t kServiceCallResponse = 0x03;  ///< server -> client
  static constexpr uint8_t kServiceCallRequest = 0x02;   ///< client -> server
  static constexpr uint8_t kFetchAssetResponse = 0x04;   ///< server -> client

  /// `control`: the client holds the operator token. `robot_description` gives the URDF
  /// text; `fetch_asset` (may be empty: no "assets" capability) looks up one asset URI.
  FoxgloveProtocol(bool control, std::function<std::string()> robot_description,
                   std::function<AssetReply(const std::string& uri)> fetch_asset = {});

  /// The channel id of topic index `topic` (topic + 1), and back (nullopt: no such channel).
  static uint32_t ChannelId(size_t topic) { return static_cast<uint32_t>(topic) + 1; }
  static std::optional<size_t> TopicOfChannel(uint64_t channel);
  /// Message data: opcode 0x01, `subscription` (u32 LE), `stamp_ns` (u64 LE), `payload`.
  static std::string MessageFrame(uint32_t subscription, int64_t stamp_ns,
                                  std::string_view payload);
  /// Fetch asset response: opcode 0x04, `request_id` (u32 LE), status (u8: 0 ok, 1 error),
  /// error length (u32 LE) and text, then the asset's bytes when ok.
  static std::string FetchAssetFrame(uint32_t request_id, const AssetReply& reply);

  /// Sends serverInfo, advertise and advertiseServices.
  void Greet(FoxglovePeer& peer) const;
  /// Handles one complete client message (`was_text`: a text frame).
  void Handle(const std::string& data, bool was_text, FoxglovePeer& peer);

 private:
  void Subscribe(const nlohmann::json& request, FoxglovePeer& peer);
  void Unsubscribe(const nlohmann::json& request, FoxglovePeer& peer);
  void GetParameters(const nlohmann::json& request, FoxglovePeer& peer) const;
  void CallService(std::string_view data, FoxglovePeer& peer);
  void FetchAsset(const nlohmann::json& request, FoxglovePeer& peer) const;
  void Fail(FoxglovePeer& peer, const std::string& message) const;

  const bool control_;
  std::function<std::string()> robot_description_;
  std::function<AssetReply(const std::string& uri)> fetch_asset_;
  std::map<uint32_t, size_t> subscriptions_;  // subscription id -> topic index
};

}  // namespace teleop::server::net
