#include "server/api/services.h"

#include <algorithm>
#include <initializer_list>
#include <optional>
#include <utility>

namespace teleop::server {

namespace {

using nlohmann::json;

/// {"type":"object","properties":{key:{"type":type}...},"required":[...]}.
json Object(std::initializer_list<std::pair<const char*, const char*>> properties = {},
            std::initializer_list<const char*> required = {}) {
  json schema = {{"type", "object"}};
  for (const auto& [key, type] : properties) schema["properties"][key] = {{"type", type}};
  if (required.size() > 0) schema["required"] = required;
  return schema;
}

/// A schema whose required keys all have the given types.
json Required(std::initializer_list<std::pair<const char*, const char*>> properties) {
  json schema = Object(properties);
  schema["required"] = json::array();
  for (const auto& [key, type] : properties) schema["required"].push_back(key);
  return schema;
}

json Described(json schema, const char* description) {
  schema["description"] = description;
  return schema;
}

std::string RosName(const std::string& name) {
  std::string ros = "/bh4/" + name;
  std::replace(ros.begin(), ros.end(), '.', '/');
  return ros;
}

struct Entry {
  const char* name;
  HttpMethod method;
  const char* path;
  BodyKind body;
  Role role;
  bool needs_lease;
  bool trigger;  ///< std_srvs/Trigger rather than bh4_teleop/Json
  json request;
  json response;
  AuditRule audit;
  const char* summary;
};

std::vector<ServiceSpec> BuildServices() {
  using M = HttpMethod;
  using B = BodyKind;
  const Role obs = Role::kObserver, op = Role::kOperator;
  const json control = Required({{"held", "boolean"}, {"you", "boolean"}});
  const json recorder =
      Required({{"recording", "boolean"}, {"dir", "string"}, {"frames", "integer"}});
  const json source = Required({{"source", "string"}, {"describe", "string"}, {"fps", "number"}});
  const json calibration = Required(
      {{"calibrated", "boolean"}, {"origin", "string"}, {"path", "string"}, {"capture", "object"}});
  const json saved = Required({{"saved", "string"}});
  const json path_arg = Object({{"path", "string"}});
  const json grasp = Required({{"id", "string"},
                               {"name", "string"},
                               {"hand", "object"},
                               {"joint_state", "object"},
                               {"object", "object"},
                               {"quality", "object"}});
  const std::vector<Entry> entries = {
      {"state.get",
       M::kGet,
       "state",
       B::kNone,
       obs,
       false,
       false,
       Object(),
       Required({{"source", "string"},
                 {"frames", "integer"},
                 {"stamp_ns", "integer"},
                 {"calibrated", "boolean"},
                 {"status", "object"},
                 {"joint_state", "object"},
                 {"record", "object"}}),
       {},
       "system state: source, frames, calibration, /status, joint state, recording"},
      {"stats.get",
       M::kGet,
       "stats",
       B::kNone,
       obs,
       false,
       false,
       Object(),
       Required({{"fps", "number"}, {"frames", "integer"}, {"timings_us", "object"}}),
       {},
       "fps, per-stage latency (the last frame's, and `histograms` since the start), errors; "
       "over REST also `network` (clients, drops)"},
      {"config.get",
       M::kGet,
       "config",
       B::kNone,
       obs,
       false,
       false,
       Object(),
       Object(),
       {},
       "the configuration in force, defaults included"},
      {"config.put",
       M::kPut,
       "config",
       B::kJson,
       op,
       true,
       false,
       Described(Object(), "any part of the configuration"),
       Object(),
       {},
       "change the configuration (partial update); answers the new one"},
      {"config.save",
       M::kPost,
       "config/save",
       B::kJson,
       op,
       true,
       false,
       path_arg,
       saved,
       {{"path"}, {}},
       "write the configuration (atomically) to `--config` or `path` (a `.json` file)"},
      {"mapping.get",
       M::kGet,
       "mapping",
       B::kNone,
       obs,
       false,
       false,
       Object(),
       Object(),
       {},
       "`k` per finger, palm rotation `R_RH`"},
      {"mapping.put",
       M::kPut,
       "mapping",
       B::kJson,
       op,
       true,
       false,
       Described(Object({{"fingers", "object"}}),
                 "`{\"fingers\":{NAME:{\"k\"}},\"R_RH\":ROTATION}`, any subset"),
       Object(),
       {},
       "change `k` per finger or `R_RH` while running"},
      {"calibration.get",
       M::kGet,
       "calibration",
       B::kNone,
       obs,
       false,
       false,
       Object(),
       calibration,
       {},
       "the calibration in use (its FileStorage YAML) and the capture progress"},
      {"calibration.put",
       M::kPut,
       "calibration",
       B::kYaml,
       op,
       true,
       false,
       Described(Required({{"yaml", "string"}}), "the FileStorage YAML as the body"),
       calibration,
       {{}, {"yaml"}},
       "upload a FileStorage YAML calibration (the raw body)"},
      {"calibration.capture",
       M::kPost,
       "calibration/capture",
       B::kJson,
       op,
       true,
       false,
       Object(),
       Required({{"added", "boolean"},
                 {"reason", "string"},
                 {"pairs", "integer"},
                 {"coverage", "object"}}),
       {},
       "calibration wizard: add the current pair if the board is seen"},
      {"calibration.solve",
       M::kPost,
       "calibration/solve",
       B::kJson,
       op,
       true,
       false,
       Object(),
       Required({{"rms", "number"},
                 {"epipolar_error", "number"},
                 {"baseline_m", "number"},
                 {"pairs_used", "integer"},
                 {"report", "object"}}),
       {},
       "calibration wizard: solve from the captured pairs and use the result"},
      {"calibration.save",
       M::kPost,
       "calibration/save",
       B::kJson,
       op,
       true,
       false,
       path_arg,
       saved,
       {{"path"}, {}},
       "write the calibration in use to `--calibration` or `path`"},
      {"init",
       M::kPost,
       "init",
       B::kJson,
       op,
       true,
       true,
       Object(),
       Required({{"started", "boolean"}}),
       {},
       "start initialization (the answer says why if it is refused)"},
      {"estop",
       M::kPost,
       "estop",
       B::kJson,
       op,
       false,
       true,
       Object(),
       Required({{"estop", "boolean"}}),
       {},
       "emergency stop: output frozen until resume; any operator, any time"},
      {"resume",
       M::kPost,
       "resume",
       B::kJson,
       op,
       true,
       true,
       Object(),
       Required({{"estop", "boolean"}}),
       {},
       "leave the e-stop (re-anchored, nothing jumps)"},
      {"clutch",
       M::kPost,
       "clutch",
       B::kJson,
       op,
       true,
       false,
       Required({{"engaged", "boolean"}}),
       Required({{"engaged", "boolean"}}),
       {{"engaged"}, {}},
       "engaged: the mapping pauses; released: it resumes from the new pose"},
      {"record.start",
       M::kPost,
       "record/start",
       B::kJson,
       op,
       true,
       false,
       Object({{"dir", "string"}, {"mcap", "boolean"}}, {"dir"}),
       recorder,
       {{"dir", "mcap"}, {}},
       "record in the `images:DIR` layout plus `frames.jsonl`, `replay.jsonl` (the mapper's "
       "inputs) and `stereo.yml` (the calibration in use), so `track --source images:DIR` alone "
       "replays a recording started mid-run to the same joint states; `\"mcap\": true` also "
       "writes `DIR/recording.mcap` (every topic, cameras as foxglove.CompressedImage) for "
       "Foxglove"},
      {"record.stop",
       M::kPost,
       "record/stop",
       B::kJson,
       op,
       true,
       true,
       Object(),
       recorder,
       {},
       "stop recording"},
      {"source.get",
       M::kGet,
       "source",
       B::kNone,
       obs,
       false,
       false,
       Object(),
       source,
       {},
       "the frame source and its rate"},
      {"source.put",
       M::kPut,
       "source",
       B::kJson,
       op,
       true,
       false,
       Required({{"source", "string"}}),
       source,
       {{"source"}, {}},
       "change the source or scenario, e.g. `{\"source\":\"synthetic:pinch\"}`"},
      {"grasps.list",
       M::kGet,
       "grasps",
       B::kNone,
       obs,
       false,
       false,
       Object(),
       Required({{"dir", "string"}, {"grasps", "array"}}),
       {},
       "the saved grasps, newest first: `id`, `name`, `stamp`, object, quality"},
      {"grasps.save",
       M::kPost,
       "grasps",
       B::kJson,
       op,
       true,
       false,
       Required({{"name", "string"}}),
       grasp,
       {{"name"}, {}},
       "save the hand's grasp of the scene object now (file format below); answers the grasp"},
      {"grasps.get",
       M::kGet,
       "grasps/{id}",
       B::kNone,
       obs,
       false,
       false,
       Required({{"id", "string"}}),
       grasp,
       {},
       "one saved grasp"},
      {"grasps.delete",
       M::kDelete,
       "grasps/{id}",
       B::kJson,
       op,
       true,
       false,
       Required({{"id", "string"}}),
       Required({{"deleted", "string"}}),
       {{"id"}, {}},
       "delete a saved grasp"},
      {"grasps.trajectory",
       M::kGet,
       "grasps/{id}/trajectory",
       B::kNone,
       obs,
       false,
       false,
       Required({{"id", "string"}}),
       Required({{"header", "object"}, {"joint_names", "array"}, {"points", "array"}}),
       {},
       "the grasp as a `trajectory_msgs/JointTrajectory` from the current pose: pre-grasp "
       "(opened 2 cm along the contact normals), then the grasp"},
      {"grasps.execute",
       M::kPost,
       "grasps/{id}/execute",
       B::kJson,
       op,
       true,
       false,
       Required({{"id", "string"}}),
       Required({{"playing", "boolean"}, {"duration_s", "number"}, {"trajectory", "object"}}),
       {{"id"}, {}},
       "play that trajectory on the robot (same limits and e-stop; the operator's hand is "
       "ignored until it ends, then re-anchored)"},
      {"grasps.cancel",
       M::kPost,
       "grasps/cancel",
       B::kJson,
       op,
       true,
       false,
       Object(),
       Required({{"playing", "boolean"}, {"cancelled", "boolean"}}),
       {},
       "stop a playing grasp where it is (re-anchored, nothing jumps)"},
      {"control.get",
       M::kGet,
       "control",
       B::kNone,
       obs,
       false,
       false,
       Object(),
       control,
       {},
       "who holds control (the lease), whether you do, a pending takeover request"},
      {"control.acquire",
       M::kPost,
       "control/acquire",
       B::kJson,
       op,
       false,
       false,
       Object(),
       control,
       {},
       "take control if no one holds it; a REST caller gets a `lease` id to send as "
       "`X-Control-Lease` (then every call is its heartbeat)"},
      {"control.heartbeat",
       M::kPost,
       "control/heartbeat",
       B::kJson,
       op,
       false,
       false,
       Object(),
       control,
       {},
       "keep control: without a heartbeat (or a call) the lease lapses after `--lease-timeout`"},
      {"control.release",
       M::kPost,
       "control/release",
       B::kJson,
       op,
       false,
       false,
       Object(),
       control,
       {},
       "give control up (to the operator who asked to take over, if one did)"},
      {"control.takeover",
       M::kPost,
       "control/takeover",
       B::kJson,
       op,
       false,
       false,
       Object(),
       control,
       {},
       "ask for control: granted at once if free or lapsed, else the holder is asked"},
      {"control.grant",
       M::kPost,
       "control/grant",
       B::kJson,
       op,
       false,
       false,
       Object(),
       control,
       {},
       "the holder hands control to the operator who asked for it"},
      {"audit.get",
       M::kGet,
       "audit",
       B::kNone,
       op,
       false,
       false,
       Object(),
       Required({{"entries", "array"}}),
       {},
       "the newest audit-log entries (`?limit=N`, default 100, at most 1000)"},
      {"session.login",
       M::kPost,
       "session/login",
       B::kJson,
       obs,
       false,
       false,
       Required({{"token", "string"}}),
       Required({{"role", "string"}}),
       {},
       "exchange a token for an `HttpOnly`, `SameSite=Strict` session cookie (the page does "
       "this once, then drops the token from its address bar)"},
      {"session.logout",
       M::kPost,
       "session/logout",
       B::kJson,
       obs,
       false,
       false,
       Object(),
       Required({{"ended", "boolean"}}),
       {},
       "end the browser session of the cookie sent"},
  };
  std::vector<ServiceSpec> services;
  for (const Entry& e : entries) {
    ServiceSpec spec;
    spec.name = e.name;
    spec.ros_name = RosName(e.name);
    if (spec.name == "estop" || spec.name == "resume") spec.ros_alias = "/" + spec.name;
    spec.ros_type = e.trigger ? "std_srvs/Trigger" : "bh4_teleop/Json";
    spec.method = e.method;
    spec.path = e.path;
    spec.body = e.body;
    spec.request_schema = e.request;
    spec.response_schema = e.response;
    spec.role = e.role;
    spec.needs_lease = e.needs_lease;
    spec.audit = e.audit;
    spec.summary = e.summary;
    spec.network = spec.name.starts_with("control.") || spec.name.starts_with("audit.") ||
                   spec.name.starts_with("session.");
    services.push_back(std::move(spec));
  }
  return services;
}

std::vector<TopicSpec> BuildTopics() {
  const json camera_info = Required({{"header", "object"},
                                     {"height", "integer"},
                                     {"width", "integer"},
                                     {"distortion_model", "string"},
                                     {"d", "array"},
                                     {"k", "array"},
                                     {"r", "array"},
                                     {"p", "array"},
                                     {"binning_x", "integer"},
                                     {"binning_y", "integer"},
                                     {"roi", "object"}});
  return {
      {"/hand/joint_states", "sensor_msgs/msg/JointState",
       Required({{"header", "object"}, {"name", "array"}, {"position", "array"}}), false, true,
       "the commanded joint positions and velocities, URDF joint names, epoch stamps"},
      {"/vision/markers", "bh4_teleop/msg/Markers",
       Required({{"left", "array"}, {"right", "array"}, {"matched", "array"}}), false, true,
       "detected marker outlines per image and the matched fingertips"},
      {"/status", "bh4_teleop/msg/Status",
       Required({{"calibrated", "boolean"},
                 {"initialized", "boolean"},
                 {"estop", "boolean"},
                 {"fingers", "array"}}),
       false, true, "calibrated, initialized, e-stop, clutch, per-finger state"},
      {"/scene", "bh4_teleop/msg/Scene", Required({{"button", "object"}, {"pinch", "object"}}),
       false, true, "the virtual scene: button, pinch"},
      {"/stats", "bh4_teleop/msg/Stats", Required({{"fps", "number"}, {"frames", "integer"}}),
       false, true, "fps, latencies, network figures, once a second"},
      {"/camera/left", "bh4_teleop/msg/JpegFrame",
       Required({{"topic", "string"},
                 {"camera", "string"},
                 {"stamp_ns", "integer"},
                 {"format", "string"}}),
       true, false, "left camera JPEG (binary frame)"},
      {"/camera/right", "bh4_teleop/msg/JpegFrame",
       Required({{"topic", "string"},
                 {"camera", "string"},
                 {"stamp_ns", "integer"},
                 {"format", "string"}}),
       true, false, "right camera JPEG (binary frame)"},
      {"/tf", "tf2_msgs/msg/TFMessage", Required({{"transforms", "array"}}), false, false,
       "every link's pose from the URDF root (for a ROS viewer), only while subscribed"},
      {"/hand/fingertips", "visualization_msgs/msg/MarkerArray", Required({{"markers", "array"}}),
       false, false, "commanded tips and mapped targets as spheres, only while subscribed"},
      {"/camera/left/image_raw/compressed", "sensor_msgs/msg/CompressedImage",
       Required({{"header", "object"}, {"format", "string"}, {"data", "string"}}), false, false,
       "left camera JPEG, base64 in JSON (ROS convention), only while subscribed"},
      {"/camera/right/image_raw/compressed", "sensor_msgs/msg/CompressedImage",
       Required({{"header", "object"}, {"format", "string"}, {"data", "string"}}), false, false,
       "right camera JPEG, base64 in JSON (ROS convention), only while subscribed"},
      {"/camera/left/camera_info", "sensor_msgs/msg/CameraInfo", camera_info, false, false,
       "left camera intrinsics, distortion, rectification and projection from the calibration, "
       "for the image_raw/compressed images (scaled to their size), only while subscribed"},
      {"/camera/right/camera_info", "sensor_msgs/msg/CameraInfo", camera_info, false, false,
       "right camera intrinsics, distortion, rectification and projection (P with the "
       "baseline) from the calibration, for the image_raw/compressed images, only while "
       "subscribed"},
      {"/calibration/board", "bh4_teleop/msg/BoardDetection",
       Required({{"left", "object"}, {"right", "object"}, {"board", "array"}}), false, false,
       "live chessboard detection, only while subscribed"},
  };
}

/// The segment of `path` that the "{id}" segment of `pattern` matches, if `pattern` has one
/// and every other segment is equal.
std::optional<std::string> MatchTemplate(std::string_view pattern, std::string_view path) {
  constexpr std::string_view kId = "{id}";
  const size_t at = pattern.find(kId);
  if (at == std::string_view::npos) return std::nullopt;
  const std::string_view before = pattern.substr(0, at), after = pattern.substr(at + kId.size());
  if (path.size() <= before.size() + after.size() || !path.starts_with(before) ||
      !path.ends_with(after))
    return std::nullopt;
  const std::string_view id =
      path.substr(before.size(), path.size() - before.size() - after.size());
  if (id.find('/') != std::string_view::npos) return std::nullopt;
  return std::string(id);
}

bool HasType(const json& value, const std::string& type) {
  if (type == "object") return value.is_object();
  if (type == "array") return value.is_array();
  if (type == "string") return value.is_string();
  if (type == "boolean") return value.is_boolean();
  if (type == "integer") return value.is_number_integer();
  if (type == "number") return value.is_number();
  if (type == "null") return value.is_null();
  return false;
}

}  // namespace

const std::vector<ServiceSpec>& Services() {
  static const std::vector<ServiceSpec> kServices = BuildServices();
  return kServices;
}

const ServiceSpec* FindService(std::string_view name) {
  for (const auto& spec : Services())
    if (spec.name == name) return &spec;
  return nullptr;
}

const ServiceSpec* FindServiceByRosName(std::string_view ros_name) {
  for (const auto& spec : Services())
    if (spec.ros_name == ros_name || (!spec.ros_alias.empty() && spec.ros_alias == ros_name))
      return &spec;
  return nullptr;
}

const ServiceSpec* ResolveService(std::string_view name) {
  return name.starts_with('/') ? FindServiceByRosName(name) : FindService(name);
}

const ServiceSpec* FindServiceByHttp(HttpMethod method, std::string_view path, std::string* id) {
  if (id) id->clear();
  for (const auto& spec : Services())
    if (spec.method == method && spec.path == path) return &spec;
  for (const auto& spec : Services()) {
    if (spec.method != method) continue;
    if (auto matched = MatchTemplate(spec.path, path)) {
      if (id) *id = std::move(*matched);
      return &spec;
    }
  }
  return nullptr;
}

std::vector<const ServiceSpec*> ServicesAtPath(std::string_view path) {
  std::vector<const ServiceSpec*> found;
  for (const auto& spec : Services())
    if (spec.path == path) found.push_back(&spec);
  if (!found.empty()) return found;
  for (const auto& spec : Services())
    if (MatchTemplate(spec.path, path)) found.push_back(&spec);
  return found;
}

std::string_view HttpMethodName(HttpMethod method) {
  switch (method) {
    case HttpMethod::kGet:
      return "GET";
    case HttpMethod::kPut:
      return "PUT";
    case HttpMethod::kPost:
      return "POST";
    case HttpMethod::kDelete:
      return "DELETE";
  }
  return "";
}

std::string_view RoleName(Role role) { return role == Role::kOperator ? "operator" : "observer"; }

std::string SchemaViolation(const json& schema, const json& value) {
  const std::string type = schema.value("type", "");
  if (!type.empty() && !HasType(value, type)) return "must be of type " + type;
  if (!value.is_object()) return "";
  const json required = schema.value("required", json::array());
  for (const auto& key : required) {
    if (!value.contains(key.get<std::string>())) return "needs '" + key.get<std::string>() + "'";
  }
  const json properties = schema.value("properties", json::object());
  for (const auto& [key, property] : properties.items()) {
    const std::string want = property.value("type", "");
    if (value.contains(key) && !want.empty() && !HasType(value[key], want))
      return "'" + key + "' must be of type " + want;
  }
  return "";
}

json AuditArgs(const ServiceSpec& spec, const json& args) {
  json summary = {{"keys", json::array()}};
  if (!args.is_object()) return summary;
  for (const auto& item : args.items()) {
    const std::string& key = item.key();
    const json& value = item.value();
    summary["keys"].push_back(key);  // items() of an nlohmann object run in key order
    const auto listed = [&key](const std::vector<std::string>& keys) {
      return std::find(keys.begin(), keys.end(), key) != keys.end();
    };
    // Never a strict dump: args may hold invalid UTF-8 (the audit log must not throw on it).
    const auto dumped_size = [](const json& v) {
      return v.dump(-1, ' ', false, json::error_handler_t::replace).size();
    };
    const bool small = value.is_primitive() && (!value.is_string() || dumped_size(value) <= 256);
    if (listed(spec.audit.keep) && small) {
      summary["values"][key] = value;
    } else if (listed(spec.audit.keep) || listed(spec.audit.size)) {
      summary["bytes"][key] =
          value.is_string() ? value.get_ref<const std::string&>().size() : dumped_size(value);
    }
  }
  return summary;
}

const std::vector<TopicSpec>& Topics() {
  static const std::vector<TopicSpec> kTopics = BuildTopics();
  return kTopics;
}

const TopicSpec* FindTopic(std::string_view name) {
  for (const auto& topic : Topics())
    if (topic.name == name) return &topic;
  return nullptr;
}

}  // namespace teleop::server
