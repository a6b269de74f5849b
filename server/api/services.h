#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace teleop::server {

/// Who may call a service: observers only read; the operator holds the token.
enum class Role { kObserver, kOperator };

/// The HTTP methods the REST API routes to services.
enum class HttpMethod { kGet, kPut, kPost, kDelete };

/// How a REST body becomes the service's args: none (the service takes none: an empty
/// body gives {}, a body sent anyway must still be a JSON object), a JSON object, or the
/// raw text as {"yaml": TEXT} (a JSON body {"yaml": ...} is taken as it is).
enum class BodyKind { kNone, kJson, kYaml };

/// How a service's args are summarised for an audit log (AuditArgs): every top-level key
/// is named; the values of `keep` are kept (a string over 256 bytes or an object or array
/// is reduced to its size), those of `size` reduced to their size in bytes.
struct AuditRule {
  std::vector<std::string> keep;
  std::vector<std::string> size;
};

/// One service: the same name for REST, WebSocket call_service and the Controller.
///
/// ROS names follow one rule: "/bh4/" + the name with '.' turned into '/'
/// (state.get -> /bh4/state/get); estop and resume also answer to /estop and /resume.
/// ROS types: std_srvs/Trigger for the services that take no arguments and only act
/// (init, estop, resume, record.stop); every other one is bh4_teleop/Json, whose request
/// is the args object and whose response is the result body (JSON objects both).
struct ServiceSpec {
  std::string name;       ///< e.g. "state.get"
  std::string ros_name;   ///< e.g. "/bh4/state/get"
  std::string ros_alias;  ///< a second ROS name ("/estop"), or empty
  std::string ros_type;   ///< "std_srvs/Trigger" or "bh4_teleop/Json"
  HttpMethod method = HttpMethod::kGet;
  /// Under /api/v1/, e.g. "calibration/capture"; a segment "{id}" matches any one segment,
  /// which the call gets as args["id"] (e.g. "grasps/{id}").
  std::string path;
  BodyKind body = BodyKind::kNone;
  nlohmann::json request_schema;   ///< JSON schema of the args (top-level type, keys)
  nlohmann::json response_schema;  ///< JSON schema of a 200 answer's body
  Role role = Role::kObserver;
  /// Whether the caller must hold the control lease: every mutating service but estop,
  /// which any operator connection may call at any time (DESIGN.md §8).
  bool needs_lease = false;
  AuditRule audit;
  std::string summary;  ///< one line for the README's table
  /// Answered by the server itself (the control lease, the audit log, browser sessions),
  /// not by the Controller: the names starting "control.", "audit." or "session.".
  bool network = false;
};

/// Every service, in the README's order.
const std::vector<ServiceSpec>& Services();
/// The service called `name` ("state.get"), or nullptr.
const ServiceSpec* FindService(std::string_view name);
/// The service whose ROS name or alias is `ros_name` ("/bh4/state/get", "/estop"), or nullptr.
const ServiceSpec* FindServiceByRosName(std::string_view ros_name);
/// The service by its name, or by its ROS name when `name` starts with '/'; or nullptr.
const ServiceSpec* ResolveService(std::string_view name);
/// The service routed from `method` on /api/v1/`path`, or nullptr. Literal table paths win
/// over "{id}" templates; `id`, if given, gets the segment a template matched (else empty).
const ServiceSpec* FindServiceByHttp(HttpMethod method, std::string_view path,
                                     std::string* id = nullptr);
/// The services routed from /api/v1/`path` (any method), in table order: those whose table
/// path is `path` itself, else those whose "{id}" template matches it.
std::vector<const ServiceSpec*> ServicesAtPath(std::string_view path);

/// "GET", "PUT", "POST", "DELETE".
std::string_view HttpMethodName(HttpMethod method);
/// "observer", "operator".
std::string_view RoleName(Role role);

/// Why `value` does not match `schema` (top-level "type", "required" keys and the
/// "type" of each listed property), or empty when it does.
std::string SchemaViolation(const nlohmann::json& schema, const nlohmann::json& value);

/// The audit-log summary of a call's `args`: {"keys":[every top-level key, sorted],
/// "values":{kept key: value}, "bytes":{sized key: bytes}} (spec.audit says which);
/// values of other keys never appear. Args that are not an object give {"keys":[]}.
nlohmann::json AuditArgs(const ServiceSpec& spec, const nlohmann::json& args);

/// One topic a WebSocket client may subscribe to (DESIGN.md §7).
struct TopicSpec {
  std::string name;       ///< e.g. "/hand/joint_states"
  std::string type;       ///< message type, e.g. "sensor_msgs/JointState"
  nlohmann::json schema;  ///< JSON schema of msg (of the header line for a binary topic)
  bool binary = false;    ///< binary frames: a JSON header line, '\n', the payload
  bool periodic = false;  ///< published every frame (or second), else only while subscribed
  std::string summary;
};

/// Every topic; a topic's index in it is the hub's topic index.
const std::vector<TopicSpec>& Topics();
/// The topic called `name`, or nullptr.
const TopicSpec* FindTopic(std::string_view name);

}  // namespace teleop::server
