#include "server/net/rosapi.h"

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>

#include "server/api/services.h"
#include "server/net/rosbridge_protocol.h"

namespace teleop::server::net {

namespace {

using nlohmann::json;

constexpr const char* kSeparator =
    "================================================================================\n";

/// A message definition in the .msg syntax and the types it uses.
struct Definition {
  const char* text;
  std::vector<const char*> uses;
};

const std::map<std::string, Definition, std::less<>>& Definitions() {
  static const std::map<std::string, Definition, std::less<>> kDefinitions = {
      {"builtin_interfaces/msg/Time", {"int32 sec\nuint32 nanosec\n", {}}},
      {"builtin_interfaces/msg/Duration", {"int32 sec\nuint32 nanosec\n", {}}},
      {"std_msgs/msg/Header",
       {"builtin_interfaces/Time stamp\nstring frame_id\n", {"builtin_interfaces/msg/Time"}}},
      {"std_msgs/msg/ColorRGBA", {"float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n", {}}},
      {"geometry_msgs/msg/Vector3", {"float64 x\nfloat64 y\nfloat64 z\n", {}}},
      {"geometry_msgs/msg/Point", {"float64 x\nfloat64 y\nfloat64 z\n", {}}},
      {"geometry_msgs/msg/Quaternion",
       {"float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n", {}}},
      {"geometry_msgs/msg/Pose",
       {"geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
        {"geometry_msgs/msg/Point", "geometry_msgs/msg/Quaternion"}}},
      {"geometry_msgs/msg/Transform",
       {"geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
        {"geometry_msgs/msg/Vector3", "geometry_msgs/msg/Quaternion"}}},
      {"geometry_msgs/msg/TransformStamped",
       {"std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
        {"std_msgs/msg/Header", "geometry_msgs/msg/Transform"}}},
      {"tf2_msgs/msg/TFMessage",
       {"geometry_msgs/TransformStamped[] transforms\n", {"geometry_msgs/msg/TransformStamped"}}},
      {"sensor_msgs/msg/JointState",
       {"std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
        "float64[] effort\n",
        {"std_msgs/msg/Header"}}},
      {"sensor_msgs/msg/CompressedImage",
       {"std_msgs/Header header\nstring format\nuint8[] data\n", {"std_msgs/msg/Header"}}},
      {"sensor_msgs/msg/RegionOfInterest",
       {"uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n", {}}},
      {"sensor_msgs/msg/CameraInfo",
       {"std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n"
        "float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n"
        "uint32 binning_y\nsensor_msgs/RegionOfInterest roi\n",
        {"std_msgs/msg/Header", "sensor_msgs/msg/RegionOfInterest"}}},
      {"visualization_msgs/msg/Marker",
       {"int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\n"
        "int32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\n"
        "int32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\n"
        "int32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n"
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n"
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n"
        "builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n"
        "std_msgs/ColorRGBA[] colors\nstring text\nstring mesh_resource\n"
        "bool mesh_use_embedded_materials\n",
        {"std_msgs/msg/Header", "geometry_msgs/msg/Pose", "geometry_msgs/msg/Vector3",
         "std_msgs/msg/ColorRGBA", "builtin_interfaces/msg/Duration", "geometry_msgs/msg/Point"}}},
      {"visualization_msgs/msg/MarkerArray",
       {"visualization_msgs/Marker[] markers\n", {"visualization_msgs/msg/Marker"}}},
  };
  return kDefinitions;
}

/// "pkg/msg/Type" -> "pkg/Type", the spelling of a field's type and of a MSG: line.
std::string Short(std::string_view type) {
  std::string out(type);
  const size_t at = out.find("/msg/");
  if (at != std::string::npos) out.erase(at, 4);
  return out;
}

void Collect(const std::string& type, std::vector<std::string>& order) {
  const auto it = Definitions().find(type);
  if (it == Definitions().end()) return;
  for (const char* used : it->second.uses) {
    if (std::find(order.begin(), order.end(), used) != order.end()) continue;
    order.push_back(used);
    Collect(used, order);
  }
}

json TopicNames() {
  json topics = json::array(), types = json::array();
  for (const auto& topic : server::Topics()) {
    topics.push_back(topic.name);
    types.push_back(topic.type);
  }
  return {{"topics", topics}, {"types", types}};
}

json ServiceNames() {
  json names = json::array();
  for (const auto& spec : Services()) {
    names.push_back(spec.ros_name);
    if (!spec.ros_alias.empty()) names.push_back(spec.ros_alias);
  }
  for (const auto& [name, type] : RosapiServices()) names.push_back(name);
  return names;
}

std::string ServiceType(const std::string& ros_name) {
  if (const ServiceSpec* spec = FindServiceByRosName(ros_name)) return spec->ros_type;
  for (const auto& [name, type] : RosapiServices())
    if (name == ros_name) return type;
  return "";
}

/// Whether parameter `name` is the robot description: "robot_description", "/robot_description"
/// or a node's "/robot_state_publisher:robot_description".
bool IsRobotDescription(const std::string& name) {
  const size_t colon = name.rfind(':');
  const std::string base = RosName(colon == std::string::npos ? name : name.substr(colon + 1));
  return base == "/robot_description";
}

std::string StringArg(const json& args, const char* key) {
  return args.contains(key) && args[key].is_string() ? args[key].get<std::string>() : "";
}

}  // namespace

const std::vector<std::pair<std::string, std::string>>& RosapiServices() {
  static const std::vector<std::pair<std::string, std::string>> kServices = {
      {"/rosapi/topics", "rosapi/Topics"},
      {"/rosapi/topics_for_type", "rosapi/TopicsForType"},
      {"/rosapi/topics_and_raw_types", "rosapi/TopicsAndRawTypes"},
      {"/rosapi/topic_type", "rosapi/TopicType"},
      {"/rosapi/services", "rosapi/Services"},
      {"/rosapi/service_type", "rosapi/ServiceType"},
      {"/rosapi/nodes", "rosapi/Nodes"},
      {"/rosapi/get_param", "rosapi/GetParam"},
      {"/rosapi/get_param_names", "rosapi/GetParamNames"},
      {"/rosapi/has_param", "rosapi/HasParam"},
  };
  return kServices;
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (path.empty() || !in) return "";
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

bool IsRosapiService(std::string_view ros_name) {
  for (const auto& [name, type] : RosapiServices())
    if (name == ros_name) return true;
  return false;
}

std::string MessageDefinition(std::string_view type) {
  if (type.starts_with("bh4_teleop/"))
    return "# " + std::string(type) + ": a JSON object (its schema: the bh4-teleop topic table)\n";
  const auto it = Definitions().find(type);
  if (it == Definitions().end()) return "";
  std::string text = it->second.text;
  std::vector<std::string> order;
  Collect(std::string(type), order);
  for (const auto& used : order) {
    text += kSeparator;
    text += "MSG: " + Short(used) + "\n";
    text += Definitions().find(used)->second.text;
  }
  return text;
}

ServiceResult CallRosapi(std::string_view ros_name, const json& args,
                         const std::function<std::string()>& robot_description) {
  const auto need = [&args](const char* key) -> std::string {
    if (!args.contains(key) || !args[key].is_string())
      return std::string("needs a string '") + key + "'";
    return "";
  };
  if (ros_name == "/rosapi/topics") return ServiceResult::Ok(TopicNames());
  if (ros_name == "/rosapi/topics_and_raw_types") {
    json answer = TopicNames();
    answer["typedefs_full_text"] = json::array();
    for (const auto& type : answer["types"])
      answer["typedefs_full_text"].push_back(MessageDefinition(type.get<std::string>()));
    return ServiceResult::Ok(answer);
  }
  if (ros_name == "/rosapi/topics_for_type") {
    if (const std::string why = need("type"); !why.empty())
      return ServiceResult::Error(400, "bad_request", std::string(ros_name) + " " + why);
    const std::string want = args["type"];
    json topics = json::array();
    for (const auto& topic : server::Topics())
      if (topic.type == want || Short(topic.type) == want) topics.push_back(topic.name);
    return ServiceResult::Ok({{"topics", topics}});
  }
  if (ros_name == "/rosapi/topic_type") {
    if (const std::string why = need("topic"); !why.empty())
      return ServiceResult::Error(400, "bad_request", std::string(ros_name) + " " + why);
    const TopicSpec* topic = FindTopic(RosName(args["topic"].get<std::string>()));
    return ServiceResult::Ok({{"type", topic != nullptr ? topic->type : ""}});
  }
  if (ros_name == "/rosapi/services") return ServiceResult::Ok({{"services", ServiceNames()}});
  if (ros_name == "/rosapi/service_type") {
    if (const std::string why = need("service"); !why.empty())
      return ServiceResult::Error(400, "bad_request", std::string(ros_name) + " " + why);
    return ServiceResult::Ok({{"type", ServiceType(RosName(args["service"].get<std::string>()))}});
  }
  if (ros_name == "/rosapi/nodes")
    return ServiceResult::Ok({{"nodes", {"/bh4_teleop", "/rosapi"}}});
  if (ros_name == "/rosapi/get_param_names")
    return ServiceResult::Ok({{"names", {"/robot_description"}}});
  if (ros_name == "/rosapi/has_param") {
    if (const std::string why = need("name"); !why.empty())
      return ServiceResult::Error(400, "bad_request", std::string(ros_name) + " " + why);
    return ServiceResult::Ok({{"exists", IsRobotDescription(args["name"])}});
  }
  if (ros_name == "/rosapi/get_param") {
    if (const std::string why = need("name"); !why.empty())
      return ServiceResult::Error(400, "bad_request", std::string(ros_name) + " " + why);
    const std::string name = args["name"];
    if (IsRobotDescription(name)) {
      const std::string urdf = robot_description ? robot_description() : "";
      if (urdf.empty())
        return ServiceResult::Ok({{"value", ""}, {"successful", false}, {"reason", "no URDF"}});
      return ServiceResult::Ok(
          {{"value", json(urdf).dump()}, {"successful", true}, {"reason", ""}});
    }
    // rosapi answers the given default (JSON text) for a parameter it does not have.
    const std::string fallback = StringArg(args, "default");
    if (!fallback.empty())
      return ServiceResult::Ok({{"value", fallback}, {"successful", true}, {"reason", ""}});
    return ServiceResult::Ok(
        {{"value", ""}, {"successful", false}, {"reason", "no parameter '" + name + "'"}});
  }
  return ServiceResult::Error(404, "unknown_service", "no service '" + std::string(ros_name) + "'");
}

}  // namespace teleop::server::net
