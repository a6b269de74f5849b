// The service and topic tables (DESIGN.md §7): every service's name, route, role, lease,
// schemas, audit rule and summary, and every topic. services.cpp looks them up.
#include "server/api/service_table.h"

#include <algorithm>
#include <initializer_list>
#include <utility>

namespace teleop::server {

namespace {

using nlohmann::json;
using M = HttpMethod;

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

/// One row of the table: Read and Call make the two common kinds, the modifiers the rest.
struct Entry {
  ServiceSpec spec;
  bool trigger = false;  ///< std_srvs/Trigger rather than bh4_teleop/Json

  /// Takes no arguments and only acts (a std_srvs/Trigger over ROS).
  Entry Trigger() && {
    trigger = true;
    return std::move(*this);
  }
  /// Callable without holding the control lease.
  Entry WithoutLease() && {
    spec.needs_lease = false;
    return std::move(*this);
  }
  Entry For(Role role) && {
    spec.role = role;
    return std::move(*this);
  }
  Entry Takes(json request) && {
    spec.request_schema = std::move(request);
    return std::move(*this);
  }
  Entry Body(BodyKind body) && {
    spec.body = body;
    return std::move(*this);
  }
};

/// An observer's GET: no body, no lease.
Entry Read(const char* name, const char* path, json response, const char* summary) {
  Entry e;
  e.spec.name = name;
  e.spec.method = M::kGet;
  e.spec.path = path;
  e.spec.body = BodyKind::kNone;
  e.spec.request_schema = Object();
  e.spec.response_schema = std::move(response);
  e.spec.role = Role::kObserver;
  e.spec.summary = summary;
  return e;
}

/// An operator's call with a JSON body, under the control lease.
Entry Call(const char* name, HttpMethod method, const char* path, json request, json response,
           AuditRule audit, const char* summary) {
  Entry e = Read(name, path, std::move(response), summary);
  e.spec.method = method;
  e.spec.body = BodyKind::kJson;
  e.spec.request_schema = std::move(request);
  e.spec.role = Role::kOperator;
  e.spec.needs_lease = true;
  e.spec.audit = std::move(audit);
  return e;
}

std::string RosName(const std::string& name) {
  std::string ros = "/bh4/" + name;
  std::replace(ros.begin(), ros.end(), '.', '/');
  return ros;
}

/// The ROS names and type and the network flag, which follow from the name.
ServiceSpec Finish(Entry e) {
  ServiceSpec spec = std::move(e.spec);
  spec.ros_name = RosName(spec.name);
  if (spec.name == "estop" || spec.name == "resume") spec.ros_alias = "/" + spec.name;
  spec.ros_type = e.trigger ? "std_srvs/Trigger" : "bh4_teleop/Json";
  spec.network = spec.name.starts_with("control.") || spec.name.starts_with("audit.") ||
                 spec.name.starts_with("session.");
  return spec;
}

}  // namespace

std::vector<ServiceSpec> BuildServices() {
  const Role obs = Role::kObserver, op = Role::kOperator;
  const json none = Object();
  const json control = Required({{"held", "boolean"}, {"you", "boolean"}});
  const json recorder =
      Required({{"recording", "boolean"}, {"dir", "string"}, {"frames", "integer"}});
  const json source = Required({{"source", "string"}, {"describe", "string"}, {"fps", "number"}});
  const json calibration = Required(
      {{"calibrated", "boolean"}, {"origin", "string"}, {"path", "string"}, {"capture", "object"}});
  const json saved = Required({{"saved", "string"}});
  const json path_arg = Object({{"path", "string"}});
  const json id_arg = Required({{"id", "string"}});
  const json grasp = Required({{"id", "string"},
                               {"name", "string"},
                               {"hand", "object"},
                               {"joint_state", "object"},
                               {"object", "object"},
                               {"quality", "object"}});
  std::vector<Entry> entries;
  // The system: state, configuration, mapping.
  entries.push_back(
      Read("state.get", "state",
           Required({{"source", "string"},
                     {"frames", "integer"},
                     {"stamp_ns", "integer"},
                     {"calibrated", "boolean"},
                     {"status", "object"},
                     {"joint_state", "object"},
                     {"record", "object"}}),
           "system state: source, frames, calibration, /status, joint state, recording"));
  entries.push_back(
      Read("stats.get", "stats",
           Required({{"fps", "number"}, {"frames", "integer"}, {"timings_us", "object"}}),
           "fps, per-stage latency (the last frame's, and `histograms` since the start), "
           "errors; over REST also `network` (clients, drops)"));
  entries.push_back(
      Read("config.get", "config", Object(), "the configuration in force, defaults included"));
  entries.push_back(Call("config.put", M::kPut, "config",
                         Described(Object(), "any part of the configuration"), Object(), {},
                         "change the configuration (partial update); answers the new one"));
  entries.push_back(
      Call("config.save", M::kPost, "config/save", path_arg, saved, {{"path"}, {}},
           "write the configuration (atomically) to `--config` or `path` (a `.json` file)"));
  entries.push_back(
      Read("mapping.get", "mapping", Object(), "`k` per finger, palm rotation `R_RH`"));
  entries.push_back(Call("mapping.put", M::kPut, "mapping",
                         Described(Object({{"fingers", "object"}}),
                                   "`{\"fingers\":{NAME:{\"k\"}},\"R_RH\":ROTATION}`, any subset"),
                         Object(), {}, "change `k` per finger or `R_RH` while running"));
  // Calibration.
  entries.push_back(Read("calibration.get", "calibration", calibration,
                         "the calibration in use (its FileStorage YAML) and the capture progress"));
  entries.push_back(
      Call("calibration.put", M::kPut, "calibration",
           Described(Required({{"yaml", "string"}}), "the FileStorage YAML as the body"),
           calibration, {{}, {"yaml"}}, "upload a FileStorage YAML calibration (the raw body)")
          .Body(BodyKind::kYaml));
  entries.push_back(Call("calibration.capture", M::kPost, "calibration/capture", none,
                         Required({{"added", "boolean"},
                                   {"reason", "string"},
                                   {"pairs", "integer"},
                                   {"coverage", "object"}}),
                         {}, "calibration wizard: add the current pair if the board is seen"));
  entries.push_back(Call("calibration.solve", M::kPost, "calibration/solve", none,
                         Required({{"rms", "number"},
                                   {"epipolar_error", "number"},
                                   {"baseline_m", "number"},
                                   {"pairs_used", "integer"},
                                   {"report", "object"}}),
                         {},
                         "calibration wizard: solve from the captured pairs and use the result"));
  entries.push_back(Call("calibration.save", M::kPost, "calibration/save", path_arg, saved,
                         {{"path"}, {}},
                         "write the calibration in use to `--calibration` or `path`"));
  // Teleoperation: initialization, e-stop, clutch, recording, source.
  entries.push_back(Call("init", M::kPost, "init", none, Required({{"started", "boolean"}}), {},
                         "start initialization (the answer says why if it is refused)")
                        .Trigger());
  entries.push_back(Call("estop", M::kPost, "estop", none, Required({{"estop", "boolean"}}), {},
                         "emergency stop: output frozen until resume; any operator, any time")
                        .Trigger()
                        .WithoutLease());
  entries.push_back(Call("resume", M::kPost, "resume", none, Required({{"estop", "boolean"}}), {},
                         "leave the e-stop (re-anchored, nothing jumps)")
                        .Trigger());
  entries.push_back(Call("clutch", M::kPost, "clutch", Required({{"engaged", "boolean"}}),
                         Required({{"engaged", "boolean"}}), {{"engaged"}, {}},
                         "engaged: the mapping pauses; released: it resumes from the new pose"));
  entries.push_back(Call(
      "record.start", M::kPost, "record/start",
      Object({{"dir", "string"}, {"mcap", "boolean"}}, {"dir"}), recorder, {{"dir", "mcap"}, {}},
      "record in the `images:DIR` layout plus `frames.jsonl`, `replay.jsonl` (the mapper's "
      "inputs) and `stereo.yml` (the calibration in use), so `track --source images:DIR` alone "
      "replays a recording started mid-run to the same joint states; `\"mcap\": true` also "
      "writes `DIR/recording.mcap` (every topic, cameras as foxglove.CompressedImage) for "
      "Foxglove"));
  entries.push_back(
      Call("record.stop", M::kPost, "record/stop", none, recorder, {}, "stop recording").Trigger());
  entries.push_back(Read("source.get", "source", source, "the frame source and its rate"));
  entries.push_back(Call("source.put", M::kPut, "source", Required({{"source", "string"}}), source,
                         {{"source"}, {}},
                         "change the source or scenario, e.g. `{\"source\":\"synthetic:pinch\"}`"));
  // The grasp library.
  entries.push_back(Read("grasps.list", "grasps",
                         Required({{"dir", "string"}, {"grasps", "array"}}),
                         "the saved grasps, newest first: `id`, `name`, `stamp`, object, quality"));
  entries.push_back(
      Call("grasps.save", M::kPost, "grasps", Required({{"name", "string"}}), grasp, {{"name"}, {}},
           "save the hand's grasp of the scene object now (file format below); answers the grasp"));
  entries.push_back(Read("grasps.get", "grasps/{id}", grasp, "one saved grasp").Takes(id_arg));
  entries.push_back(Call("grasps.delete", M::kDelete, "grasps/{id}", id_arg,
                         Required({{"deleted", "string"}}), {{"id"}, {}}, "delete a saved grasp"));
  entries.push_back(
      Read("grasps.trajectory", "grasps/{id}/trajectory",
           Required({{"header", "object"}, {"joint_names", "array"}, {"points", "array"}}),
           "the grasp as a `trajectory_msgs/JointTrajectory` from the current pose: pre-grasp "
           "(opened 2 cm along the contact normals), then the grasp")
          .Takes(id_arg));
  entries.push_back(
      Call("grasps.execute", M::kPost, "grasps/{id}/execute", id_arg,
           Required({{"playing", "boolean"}, {"duration_s", "number"}, {"trajectory", "object"}}),
           {{"id"}, {}},
           "play that trajectory on the robot (same limits and e-stop; the operator's hand is "
           "ignored until it ends, then re-anchored)"));
  entries.push_back(Call("grasps.cancel", M::kPost, "grasps/cancel", none,
                         Required({{"playing", "boolean"}, {"cancelled", "boolean"}}), {},
                         "stop a playing grasp where it is (re-anchored, nothing jumps)"));
  // The network's own services (answered by the server, not the Controller): the control
  // lease, the audit log, browser sessions.
  entries.push_back(
      Read("control.get", "control", control,
           "who holds control (the lease), whether you do, a pending takeover request"));
  entries.push_back(
      Call("control.acquire", M::kPost, "control/acquire", none, control, {},
           "take control if no one holds it; a REST caller gets a `lease` id to send as "
           "`X-Control-Lease` (then every call is its heartbeat)")
          .WithoutLease());
  entries.push_back(
      Call("control.heartbeat", M::kPost, "control/heartbeat", none, control, {},
           "keep control: without a heartbeat (or a call) the lease lapses after `--lease-timeout`")
          .WithoutLease());
  entries.push_back(Call("control.release", M::kPost, "control/release", none, control, {},
                         "give control up (to the operator who asked to take over, if one did)")
                        .WithoutLease());
  entries.push_back(
      Call("control.takeover", M::kPost, "control/takeover", none, control, {},
           "ask for control: granted at once if free or lapsed, else the holder is asked")
          .WithoutLease());
  entries.push_back(Call("control.grant", M::kPost, "control/grant", none, control, {},
                         "the holder hands control to the operator who asked for it")
                        .WithoutLease());
  entries.push_back(Read("audit.get", "audit", Required({{"entries", "array"}}),
                         "the newest audit-log entries (`?limit=N`, default 100, at most 1000)")
                        .For(op));
  entries.push_back(
      Call("session.login", M::kPost, "session/login", Required({{"token", "string"}}),
           Required({{"role", "string"}}), {},
           "exchange a token for an `HttpOnly`, `SameSite=Strict` session cookie (the page does "
           "this once, then drops the token from its address bar)")
          .For(obs)
          .WithoutLease());
  entries.push_back(Call("session.logout", M::kPost, "session/logout", none,
                         Required({{"ended", "boolean"}}), {},
                         "end the browser session of the cookie sent")
                        .For(obs)
                        .WithoutLease());
  std::vector<ServiceSpec> services;
  for (Entry& e : entries) services.push_back(Finish(std::move(e)));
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

}  // namespace teleop::server
