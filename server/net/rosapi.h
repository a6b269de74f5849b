#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "server/api/controller.h"

namespace teleop::server::net {

/// The rosapi services this server answers, {ROS name, type}, e.g. {"/rosapi/topics",
/// "rosapi/Topics"}: topics, topics_for_type, topics_and_raw_types, topic_type, services,
/// service_type, nodes, get_param, get_param_names, has_param.
const std::vector<std::pair<std::string, std::string>>& RosapiServices();
/// Whether `ros_name` (with its leading '/') is one of RosapiServices().
bool IsRosapiService(std::string_view ros_name);
/// Answers rosapi service `ros_name` with `args` (rosapi's request fields) from the topic and
/// service tables (server/api/services.h); `robot_description` gives the URDF text, the one
/// parameter (get_param's "value" is JSON text, as in rosapi). A missing or mistyped field
/// is a 400; an unknown topic, service or parameter answers as rosapi does.
ServiceResult CallRosapi(std::string_view ros_name, const nlohmann::json& args,
                         const std::function<std::string()>& robot_description);
/// The full text of message type `type` ("sensor_msgs/msg/JointState"): its definition, then
/// each type it uses after a line of '=' and "MSG: pkg/msg/Type" (the ROS 2 rosapi layout);
/// a bh4_teleop JSON type has a comment only. Empty for a type this server does not use.
std::string MessageDefinition(std::string_view type);

/// The text of the file at `path` (the URDF for robot_description), or empty if unreadable.
std::string ReadTextFile(const std::string& path);

}  // namespace teleop::server::net
