#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "urdf/hand_model.h"

namespace teleop::server::app {

/// The "robot_output" section of the --config file: the message a hand driver reads.
/// {"type","joints":[...],"offset":{JOINT:v},"scale":{JOINT:v},"rate_hz","measured_topic"}.
struct RobotOutputConfig {
  /// The ROS message type: sensor_msgs/msg/JointState or std_msgs/msg/Float64MultiArray (the
  /// ROS 1 spellings without "/msg/" too); sent as the Foxglove schema name / rosbridge type.
  std::string type = "sensor_msgs/msg/JointState";
  /// The driver's joint order (URDF names of independent joints); empty: every independent
  /// joint in the URDF's order.
  std::vector<std::string> joints;
  /// Per joint: driver value = offset + scale * URDF position (rad or m); default 0 and 1.
  std::map<std::string, double> offset;
  std::map<std::string, double> scale;
  /// Commands per second, sent whether or not a new frame came (the last command is held).
  double rate_hz = 50.0;
  /// The driver's measured joint states (sensor_msgs/JointState, JSON), empty: none.
  std::string measured_topic;
};

/// Whether `type` is one of the JointState spellings (else it is a Float64MultiArray).
bool IsJointStateType(const std::string& type);

/// Applies the JSON `patch` (the robot_output object) on `base`. Throws
/// std::invalid_argument naming the key, e.g. "config: robot_output.rate_hz must be > 0".
RobotOutputConfig ApplyRobotOutputJson(const RobotOutputConfig& base, const nlohmann::json& patch);
/// The section as JSON (round-trips through ApplyRobotOutputJson).
nlohmann::json RobotOutputConfigJson(const RobotOutputConfig& config);
/// Checks that joints, offset and scale name independent joints of `model`. Throws
/// std::invalid_argument naming the key.
void CheckRobotOutputJoints(const RobotOutputConfig& config, const urdf::HandModel& model);

}  // namespace teleop::server::app
