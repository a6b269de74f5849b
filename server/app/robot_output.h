#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/api/ws_link.h"
#include "server/app/robot_output_config.h"

namespace teleop::server::app {

/// One joint command for the robot: independent joints, capture stamp.
struct JointCommand {
  int64_t stamp_ns = 0;
  std::vector<std::string> name;
  std::vector<double> position;  ///< rad (or m)
  std::vector<double> velocity;  ///< rad/s; empty if unknown
};

/// Where joint commands go (a real BH4, a simulator). Send never blocks for long and
/// never throws once constructed; failures are counted.
class RobotOutput {
 public:
  virtual ~RobotOutput() = default;
  /// Sends one command.
  virtual void Send(const JointCommand& command) = 0;
  /// Commands sent successfully.
  virtual uint64_t sent() const = 0;
  /// Commands that failed to send.
  virtual uint64_t errors() const = 0;
  /// E.g. "udp:127.0.0.1:9000".
  virtual std::string Describe() const = 0;
  /// Its state for /stats and /status: at least {"spec","sent","errors"}.
  virtual nlohmann::json Json() const {
    return {{"spec", Describe()}, {"sent", sent()}, {"errors", errors()}};
  }
};

/// Sends each command as one UDP datagram of JSON in sensor_msgs/JointState shape:
/// {"header":{"stamp":{"sec","nanosec"},"frame_id":""},"name":[...],"position":[...],
/// "velocity":[...]}. POSIX socket, non-blocking.
class UdpJsonRobotOutput : public RobotOutput {
 public:
  /// Resolves `host` (numeric IPv4/IPv6 or name) and opens the socket. Throws
  /// std::runtime_error naming host:port on failure.
  UdpJsonRobotOutput(const std::string& host, int port);
  ~UdpJsonRobotOutput() override;
  UdpJsonRobotOutput(const UdpJsonRobotOutput&) = delete;
  UdpJsonRobotOutput& operator=(const UdpJsonRobotOutput&) = delete;

  void Send(const JointCommand& command) override;
  uint64_t sent() const override { return sent_; }
  uint64_t errors() const override { return errors_; }
  std::string Describe() const override;

 private:
  int fd_ = -1;
  std::string host_;
  int port_ = 0;
  std::vector<unsigned char> address_;  ///< sockaddr storage of the destination
  unsigned address_length_ = 0;
  uint64_t sent_ = 0, errors_ = 0;
};

/// The JSON text of a command (sensor_msgs/JointState shape).
std::string JointCommandJson(const JointCommand& command);

/// Opens a robot output from its spec: "udp:HOST:PORT" (IPv6 as udp:[::1]:PORT),
/// "foxglove:ws://HOST:PORT/TOPIC" or "rosbridge:ws://HOST:PORT/TOPIC" (BridgeRobotOutput,
/// with `config` and a link from `factory`). Throws std::invalid_argument on a bad spec,
/// std::runtime_error if it cannot be opened.
std::unique_ptr<RobotOutput> OpenRobotOutput(const std::string& spec,
                                             const RobotOutputConfig& config = {},
                                             const WsLinkFactory& factory = {});

}  // namespace teleop::server::app
