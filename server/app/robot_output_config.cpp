#include "server/app/robot_output_config.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace teleop::server::app {
namespace {

using nlohmann::json;

const std::string kWhere = "robot_output";

[[noreturn]] void Fail(const std::string& key, const std::string& what) {
  throw std::invalid_argument("config: " + kWhere + (key.empty() ? "" : "." + key) + " " + what);
}

double FiniteNumber(const json& j, const std::string& key) {
  if (!j.is_number() || !std::isfinite(j.get<double>())) Fail(key, "must be a finite number");
  return j.get<double>();
}

std::map<std::string, double> PerJoint(const json& j, const std::string& key, bool nonzero) {
  if (!j.is_object()) Fail(key, "must be an object: joint name -> number");
  std::map<std::string, double> values;
  for (const auto& [joint, value] : j.items()) {
    values[joint] = FiniteNumber(value, key + "." + joint);
    if (nonzero && values[joint] == 0) Fail(key + "." + joint, "must not be 0");
  }
  return values;
}

}  // namespace

bool IsJointStateType(const std::string& type) {
  return type == "sensor_msgs/msg/JointState" || type == "sensor_msgs/JointState";
}

RobotOutputConfig ApplyRobotOutputJson(const RobotOutputConfig& base, const nlohmann::json& j) {
  if (!j.is_object()) Fail("", "must be an object");
  const std::set<std::string> allowed = {"type",  "joints",  "offset",
                                         "scale", "rate_hz", "measured_topic"};
  for (const auto& [key, value] : j.items())
    if (!allowed.count(key))
      throw std::invalid_argument("config: unknown key '" + kWhere + "." + key + "'");
  RobotOutputConfig c = base;
  if (j.contains("type")) {
    const json& type = j["type"];
    const std::set<std::string> types = {"sensor_msgs/msg/JointState", "sensor_msgs/JointState",
                                         "std_msgs/msg/Float64MultiArray",
                                         "std_msgs/Float64MultiArray"};
    if (!type.is_string() || !types.count(type.get<std::string>()))
      Fail("type", "must be sensor_msgs/msg/JointState or std_msgs/msg/Float64MultiArray");
    c.type = type.get<std::string>();
  }
  if (j.contains("joints")) {
    const json& joints = j["joints"];
    if (!joints.is_array()) Fail("joints", "must be an array of joint names");
    c.joints.clear();
    for (size_t i = 0; i < joints.size(); ++i) {
      const std::string key = "joints[" + std::to_string(i) + "]";
      if (!joints[i].is_string() || joints[i].get<std::string>().empty())
        Fail(key, "must be a non-empty string");
      if (std::count(c.joints.begin(), c.joints.end(), joints[i].get<std::string>()))
        Fail(key, "'" + joints[i].get<std::string>() + "' is listed twice");
      c.joints.push_back(joints[i].get<std::string>());
    }
  }
  if (j.contains("offset")) c.offset = PerJoint(j["offset"], "offset", false);
  if (j.contains("scale")) c.scale = PerJoint(j["scale"], "scale", true);
  if (j.contains("rate_hz")) {
    c.rate_hz = FiniteNumber(j["rate_hz"], "rate_hz");
    if (!(c.rate_hz >= 1 && c.rate_hz <= 1000)) Fail("rate_hz", "must be 1..1000");
  }
  if (j.contains("measured_topic")) {
    const json& topic = j["measured_topic"];
    if (topic.is_null()) {
      c.measured_topic.clear();
    } else {
      if (!topic.is_string() || topic.get<std::string>().empty())
        Fail("measured_topic", "must be a topic name or null");
      c.measured_topic = topic.get<std::string>();
    }
  }
  return c;
}

nlohmann::json RobotOutputConfigJson(const RobotOutputConfig& c) {
  return {{"type", c.type},
          {"joints", c.joints},
          {"offset", c.offset.empty() ? json::object() : json(c.offset)},
          {"scale", c.scale.empty() ? json::object() : json(c.scale)},
          {"rate_hz", c.rate_hz},
          {"measured_topic", c.measured_topic.empty() ? json(nullptr) : json(c.measured_topic)}};
}

void CheckRobotOutputJoints(const RobotOutputConfig& c, const urdf::HandModel& model) {
  const auto known = [&](const std::string& name) {
    const int index = model.JointIndex(name);
    return index >= 0 && model.joints()[index].independent_index >= 0;
  };
  for (size_t i = 0; i < c.joints.size(); ++i)
    if (!known(c.joints[i]))
      Fail("joints[" + std::to_string(i) + "]",
           "'" + c.joints[i] + "' is not an independent joint of the hand model");
  for (const auto* values : {&c.offset, &c.scale}) {
    for (const auto& [joint, value] : *values) {
      const std::string key = (values == &c.offset ? "offset." : "scale.") + joint;
      if (!known(joint)) Fail(key, "names no independent joint of the hand model");
      if (!c.joints.empty() && !std::count(c.joints.begin(), c.joints.end(), joint))
        Fail(key, "names a joint that robot_output.joints does not send");
    }
  }
}

}  // namespace teleop::server::app
