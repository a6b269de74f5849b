#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "server/api/ws_link.h"
#include "server/app/robot_output.h"
#include "server/app/robot_output_config.h"

namespace teleop::server::app {

/// How a robot-side bridge is spoken to.
enum class BridgeProtocol {
  kFoxglove,   ///< foxglove.websocket.v1 client publishing (clientAdvertise + clientMessageData)
  kRosbridge,  ///< rosbridge v2 (advertise, then publish ops)
};

/// The driver message of `command` (independent joints, URDF names and units) in `config`'s
/// type, joint order and offset/scale. JointState: header.stamp {sec, nanosec} = `stamp_ns`
/// (Unix epoch), frame_id "", name, position, velocity (scaled; empty when the command has
/// none), effort []. Float64MultiArray: data, layout.dim [{"label":"seq=N","size":n,
/// "stride":n}] (N = `sequence`), data_offset 0. Throws std::invalid_argument when a
/// configured joint is not in the command.
nlohmann::json DriverMessage(const JointCommand& command, const RobotOutputConfig& config,
                             uint64_t sequence, int64_t stamp_ns);

/// Sends joint commands to a hand driver through a robot-side foxglove_bridge or rosbridge
/// server: advertises `topic` with the configured type, then publishes the newest command
/// at config.rate_hz from its own thread (the last one held when no new command comes, so a
/// driver's watchdog sees the stream stop only when the server does). Every message has a
/// rising epoch stamp (JointState) or sequence number (Float64MultiArray). With
/// config.measured_topic it subscribes to the driver's measured joint states.
/// The commands it gets are the pipeline's, after its joint limits, holds and e-stop.
class BridgeRobotOutput : public RobotOutput {
 public:
  /// Opens the link to `url` (ws://HOST:PORT) through `factory`; publishing starts once
  /// the bridge accepted the advertisement. Throws std::invalid_argument on a bad URL.
  BridgeRobotOutput(BridgeProtocol protocol, const std::string& url, std::string topic,
                    RobotOutputConfig config, const WsLinkFactory& factory);
  ~BridgeRobotOutput() override;
  BridgeRobotOutput(const BridgeRobotOutput&) = delete;
  BridgeRobotOutput& operator=(const BridgeRobotOutput&) = delete;

  /// Makes `command` the one published from now on (never blocks on the network).
  void Send(const JointCommand& command) override;
  /// Messages handed to the link.
  uint64_t sent() const override { return sent_.load(); }
  /// Due messages not sent: link down, not yet advertised, or a command it cannot compose.
  uint64_t errors() const override { return errors_.load(); }
  std::string Describe() const override;
  /// {"spec","type","rate_hz","connected","advertised","sent","errors","sequence",
  /// "last_error","link":{...},"commanded":{"name","position"}|null,
  /// "measured":{"name","position","stamp_ns"}|null} (driver units, any thread).
  nlohmann::json Json() const override;

 private:
  void OnOpen();
  void OnMessage(const std::string& payload, bool binary);
  void OnMessageUnchecked(const std::string& payload, bool binary);
  void OnFoxgloveText(const nlohmann::json& message);
  void OnMeasured(const nlohmann::json& joint_state);
  void SetError(std::string error);
  void SendLoop();
  void PublishOne(const JointCommand& command);

  const BridgeProtocol protocol_;
  const std::string url_, topic_;
  const RobotOutputConfig config_;

  mutable std::mutex mutex_;  ///< guards what follows up to the atomics
  std::condition_variable wake_;
  bool stop_ = false;
  std::optional<JointCommand> held_;
  nlohmann::json commanded_;  ///< the last message's name/position
  nlohmann::json measured_;
  std::string last_error_;
  uint64_t sequence_ = 0;
  int64_t last_stamp_ns_ = 0;

  std::atomic<bool> advertised_{false};
  std::atomic<uint64_t> sent_{0}, errors_{0};
  std::unique_ptr<WsLink> link_;
  std::thread sender_;
};

}  // namespace teleop::server::app
