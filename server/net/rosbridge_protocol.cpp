#include "server/net/rosbridge_protocol.h"

#include <algorithm>
#include <utility>

#include "server/api/services.h"
#include "server/net/hub.h"
#include "server/net/rest_routes.h"
#include "server/net/rosapi.h"
#include "server/net/ws_framing.h"

namespace teleop::server::net {

namespace {

using nlohmann::json;

constexpr int kMaxFragmentDepth = 2;  // a fragment's payload may not itself be fragmented twice

std::string ReasonOf(const ServiceResult& result) {
  const json& error = result.body.contains("error") ? result.body["error"] : json();
  if (error.is_object() && error.contains("message") && error["message"].is_string())
    return error["message"];
  return "service failed with status " + std::to_string(result.status);
}

/// A message type in its ROS 2 spelling ("sensor_msgs/msg/JointState"); "sensor_msgs/JointState"
/// is the same type.
bool SameType(const std::string& asked, const std::string& type) {
  if (asked == type) return true;
  const size_t slash = type.find("/msg/");
  return slash != std::string::npos && asked == type.substr(0, slash) + type.substr(slash + 4);
}

}  // namespace

std::string RosName(std::string_view name) {
  while (name.starts_with('/')) name.remove_prefix(1);
  return "/" + std::string(name);
}

json ServiceResponse(const json& id, const std::string& service, const ServiceResult& result,
                     bool trigger) {
  const bool ok = result.status < 300;
  json response = {
      {"op", "service_response"}, {"service", service}, {"status", result.status}, {"result", ok}};
  if (!id.is_null()) response["id"] = id;
  if (ok) {
    json values = result.body;
    if (trigger && values.is_object()) {
      // std_srvs/Trigger: a refused init still answers 200, with started false and a reason.
      const bool success = !(values.contains("started") && values["started"] == false);
      values["success"] = success;
      const bool reason = values.contains("reason") && values["reason"].is_string();
      values["message"] = reason ? values["reason"].get<std::string>() : values.dump();
    }
    response["values"] = std::move(values);
  } else {
    response["values"] = ReasonOf(result);
    if (result.body.contains("error")) response["error"] = result.body["error"];
  }
  return response;
}

RosbridgeProtocol::RosbridgeProtocol(Access::Grant grant,
                                     std::function<std::string()> robot_description,
                                     size_t message_limit)
    : grant_(grant),
      robot_description_(std::move(robot_description)),
      message_limit_(message_limit) {}

json RosbridgeProtocol::StatusError(const json& id, const std::string& code,
                                    const std::string& message) const {
  if (level_ < 1) return nullptr;
  json status = {{"op", "status"},
                 {"level", "error"},
                 {"msg", message},
                 {"error", {{"code", code}, {"message", message}}}};
  if (!id.is_null()) status["id"] = id;
  return status;
}

void RosbridgeProtocol::Fail(RosbridgePeer& peer, const json& id, const std::string& code,
                             const std::string& message) {
  peer.CountBadMessage();
  json status = StatusError(id, code, message);
  if (!status.is_null()) peer.Send(status);
}

void RosbridgeProtocol::Handle(const std::string& text, bool was_text, RosbridgePeer& peer) {
  if (!was_text)
    return Fail(peer, nullptr, "binary_not_supported", "client messages are JSON text frames");
  if (!IsValidUtf8(text)) return Fail(peer, nullptr, "bad_utf8", "text message is not valid UTF-8");
  if (JsonNestingDepth(text) > kMaxJsonDepth) {
    return Fail(peer, nullptr, "too_deep",
                "message nests deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  }
  const json request = json::parse(text, nullptr, false);
  if (request.is_discarded())
    return Fail(peer, nullptr, "bad_json", "message is not valid JSON (UTF-8)");
  Dispatch(request, peer, 0);
}

void RosbridgeProtocol::Dispatch(const json& request, RosbridgePeer& peer, int depth) {
  const json id = request.is_object() && request.contains("id") ? request["id"] : json();
  if (!request.is_object() || !request.contains("op") || !request["op"].is_string())
    return Fail(peer, id, "bad_request", "message must be an object with a string 'op'");
  const std::string op = request["op"];
  if (op == "auth") return Auth(request, id, peer);
  if (grant_ == Access::Grant::kNone && op != "set_level") {
    return Fail(peer, id, "unauthenticated",
                "authenticate first: this server needs a token; send {\"op\":\"auth\"} with "
                "rosauth's MAC of it (mac, client, dest, rand, t, level, end)");
  }
  if (op == "subscribe") return Subscribe(request, id, peer);
  if (op == "unsubscribe") return Unsubscribe(request, id, peer);
  if (op == "call_service") return Call(request, id, peer);
  if (op == "fragment") return Fragment(request, id, peer, depth);
  if (op == "advertise" || op == "publish" || op == "unadvertise") {
    const std::string topic =
        request.contains("topic") && request["topic"].is_string() ? request["topic"] : "";
    return Fail(peer, id, "read_only_topic",
                "'" + op + "' refused: no topic of this server takes input from clients" +
                    (topic.empty() ? "" : " ('" + topic + "')"));
  }
  if (op == "set_level") {
    static const std::map<std::string, int> kLevels = {
        {"none", 0}, {"error", 1}, {"warning", 2}, {"info", 3}};
    const auto level = request.contains("level") && request["level"].is_string()
                           ? kLevels.find(request["level"].get<std::string>())
                           : kLevels.end();
    if (level == kLevels.end())
      return Fail(peer, id, "bad_request", "'set_level' needs 'level': none, error, warning, info");
    level_ = level->second;
    return;
  }
  if (op == "advertise_service" || op == "unadvertise_service" || op == "service_response")
    return Fail(peer, id, "unsupported", "'" + op + "' refused: clients cannot provide services");
  Fail(peer, id, "unknown_op",
       "unknown op '" + op + "' (subscribe, unsubscribe, call_service, fragment, set_level, auth)");
}

void RosbridgeProtocol::Auth(const json& request, const json& id, RosbridgePeer& peer) {
  Access::RosAuth auth;
  const auto text = [&request](const char* key, std::string& out) {
    if (!request.contains(key) || !request[key].is_string()) return false;
    out = request[key].get<std::string>();
    return true;
  };
  // t and end: seconds, as a number or as ROS time {"secs"|"sec", "nsecs"|"nanosec"}.
  const auto seconds = [&request](const char* key, int64_t& out) {
    if (!request.contains(key)) return false;
    json value = request[key];
    if (value.is_object())
      value = value.contains("secs") ? value["secs"] : value.value("sec", json());
    if (!value.is_number() || value.get<double>() < 0 || value.get<double>() > 1e12) return false;
    out = static_cast<int64_t>(value.get<double>());
    return true;
  };
  if (!text("mac", auth.mac) || !text("client", auth.client) || !text("dest", auth.dest) ||
      !text("rand", auth.rand) || !text("level", auth.level) || !seconds("t", auth.t_s) ||
      !seconds("end", auth.end_s)) {
    return Fail(peer, id, "bad_request",
                "'auth' needs strings mac, client, dest, rand, level and times t, end (s)");
  }
  const Access::Check check = peer.Authenticate(auth);
  if (check.status != 200 || check.grant == Access::Grant::kNone) {
    return Fail(peer, id, check.status == 429 ? "rate_limited" : "unauthorized", check.message);
  }
  // A credential never lowers what the connection already has.
  if (grant_ != Access::Grant::kOperator) grant_ = check.grant;
  if (level_ >= 3) {
    const char* role = grant_ == Access::Grant::kOperator ? "operator" : "observer";
    json status = {{"op", "status"},
                   {"level", "info"},
                   {"msg", std::string("authenticated: ") + role},
                   {"role", role}};
    if (!id.is_null()) status["id"] = id;
    peer.Send(status);
  }
}

void RosbridgeProtocol::Apply(size_t topic, RosbridgePeer& peer) {
  const auto it = subscriptions_.find(topic);
  if (it == subscriptions_.end() || it->second.empty()) {
    subscriptions_.erase(topic);
    return peer.SetSubscription(topic, false, 0, 1);
  }
  // The topic serves every subscriber: the shortest throttle and the longest queue.
  int64_t throttle_ns = it->second.begin()->second.throttle_ns;
  size_t queue_length = 1;
  for (const auto& [sid, one] : it->second) {
    throttle_ns = std::min(throttle_ns, one.throttle_ns);
    queue_length = std::max(queue_length, one.queue_length);
  }
  peer.SetSubscription(topic, true, throttle_ns, queue_length);
}

void RosbridgeProtocol::Subscribe(const json& request, const json& id, RosbridgePeer& peer) {
  if (!request.contains("topic") || !request["topic"].is_string())
    return Fail(peer, id, "bad_request", "'subscribe' needs a string 'topic'");
  const std::string topic = RosName(request["topic"].get<std::string>());
  const int index = Hub::TopicIndex(topic);
  if (index < 0) return Fail(peer, id, "unknown_topic", "no topic '" + topic + "'");
  const TopicSpec& spec = server::Topics()[static_cast<size_t>(index)];
  if (request.contains("type") && !request["type"].is_null()) {
    if (!request["type"].is_string())
      return Fail(peer, id, "bad_request", "'type' must be a string");
    const std::string type = request["type"];
    if (!type.empty() && !SameType(type, spec.type)) {
      return Fail(peer, id, "type_mismatch",
                  "topic '" + topic + "' is of type " + spec.type + ", not " + type);
    }
  }
  for (const char* key : {"throttle_rate", "queue_length", "fragment_size"}) {
    if (request.contains(key) && !request[key].is_null() &&
        !(request[key].is_number_integer() && request[key].get<int64_t>() >= 0)) {
      return Fail(peer, id, "bad_request", std::string("'") + key + "' must be an integer >= 0");
    }
  }
  if (request.contains("compression") && !request["compression"].is_null()) {
    const json& compression = request["compression"];
    if (!compression.is_string() || (compression != "none" && compression != "")) {
      return Fail(peer, id, "unsupported_compression",
                  "only compression 'none' is offered (messages are JSON text)");
    }
  }
  const int64_t throttle_ms =
      request.contains("throttle_rate") && request["throttle_rate"].is_number_integer()
          ? request["throttle_rate"].get<int64_t>()
          : 0;
  // rosbridge keys a subscription by its id: two with different ids are two subscribers.
  const std::string sid = id.is_string() ? id.get<std::string>() : id.is_null() ? "" : id.dump();
  const int64_t queue_length =
      request.contains("queue_length") && request["queue_length"].is_number_integer()
          ? request["queue_length"].get<int64_t>()
          : 1;
  subscriptions_[static_cast<size_t>(index)][sid] = {
      throttle_ms * 1000000, static_cast<size_t>(std::clamp<int64_t>(
                                 queue_length, 1, static_cast<int64_t>(kMaxQueueLength)))};
  Apply(static_cast<size_t>(index), peer);
  json ack = {{"op", "subscribed"}, {"topic", topic}};
  if (!id.is_null()) ack["id"] = id;
  peer.Send(ack);
}

void RosbridgeProtocol::Unsubscribe(const json& request, const json& id, RosbridgePeer& peer) {
  if (!request.contains("topic") || !request["topic"].is_string())
    return Fail(peer, id, "bad_request", "'unsubscribe' needs a string 'topic'");
  const std::string topic = RosName(request["topic"].get<std::string>());
  const int index = Hub::TopicIndex(topic);
  if (index < 0) return Fail(peer, id, "unknown_topic", "no topic '" + topic + "'");
  auto& ids = subscriptions_[static_cast<size_t>(index)];
  const std::string sid = id.is_string() ? id.get<std::string>() : id.is_null() ? "" : id.dump();
  // An id that subscribed ends that subscription; any other (or none) ends them all.
  if (!id.is_null() && ids.contains(sid)) {
    ids.erase(sid);
  } else {
    ids.clear();
  }
  Apply(static_cast<size_t>(index), peer);
  json ack = {{"op", "unsubscribed"}, {"topic", topic}};
  if (!id.is_null()) ack["id"] = id;
  peer.Send(ack);
}

void RosbridgeProtocol::Call(const json& request, const json& id, RosbridgePeer& peer) {
  if (!request.contains("service") || !request["service"].is_string())
    return Fail(peer, id, "bad_request", "'call_service' needs a string 'service'");
  json args = request.contains("args") ? request["args"] : json::object();
  // roslib and rosbridge send a request without fields as [] (or null).
  if (args.is_null() || (args.is_array() && args.empty())) args = json::object();
  if (!args.is_object())
    return Fail(peer, id, "bad_request", "'args' must be an object (or an empty list)");
  const std::string service = request["service"];
  const std::string ros_name = RosName(service);
  if (IsRosapiService(ros_name)) {
    return peer.Send(
        ServiceResponse(id, service, CallRosapi(ros_name, args, robot_description_), false));
  }
  // The table's names ("estop"), its ROS names ("/estop", "/bh4/state/get") and those
  // without their leading '/' ("bh4/state/get", as roslib sends a relative name).
  const ServiceSpec* spec = FindService(service);
  if (spec == nullptr) spec = FindServiceByRosName(ros_name);
  if (spec == nullptr) {
    return peer.Send(ServiceResponse(
        id, service, ServiceResult::Error(404, "unknown_service", "no service '" + service + "'"),
        false));
  }
  const bool trigger = spec->ros_type == "std_srvs/Trigger";
  if (spec->role == Role::kOperator && grant_ != Access::Grant::kOperator) {
    return peer.Send(ServiceResponse(
        id, service,
        ServiceResult::Error(403, "forbidden", "service '" + service + "' needs the operator role"),
        trigger));
  }
  // The control lease and the audit log are the peer's (net::CallService).
  peer.CallService(spec->name, args, [&peer, id, service, trigger](const ServiceResult& result) {
    peer.Send(ServiceResponse(id, service, result, trigger));
  });
}

void RosbridgeProtocol::Fragment(const json& request, const json& id, RosbridgePeer& peer,
                                 int depth) {
  const auto integer = [&request](const char* key) {
    return request.contains(key) && request[key].is_number_integer() && request[key] >= 0;
  };
  if (!id.is_string() || !request.contains("data") || !request["data"].is_string() ||
      !integer("num") || !integer("total") || request["total"] == 0 ||
      request["num"] >= request["total"]) {
    return Fail(peer, id, "bad_fragment",
                "'fragment' needs a string 'id', a string 'data' and integers 0 <= num < total");
  }
  if (depth >= kMaxFragmentDepth)
    return Fail(peer, id, "bad_fragment", "a fragmented message may not hold fragments");
  const std::string key = id;
  const size_t total = request["total"], num = request["num"];
  if (!fragments_.contains(key) && fragments_.size() >= kMaxFragmentedMessages) {
    return Fail(peer, id, "too_many_fragments",
                "at most " + std::to_string(kMaxFragmentedMessages) +
                    " fragmented messages may be in progress at once");
  }
  Assembly& assembly = fragments_[key];
  if (assembly.total != 0 && assembly.total != total) {
    fragments_.erase(key);
    return Fail(peer, id, "bad_fragment", "fragments of '" + key + "' disagree on 'total'");
  }
  assembly.total = total;
  const std::string& data = request["data"].get_ref<const std::string&>();
  std::string& part = assembly.parts[num];
  assembly.bytes += data.size() - part.size();
  part = data;
  if (assembly.bytes > message_limit_) {
    fragments_.erase(key);
    return Fail(peer, id, "too_large",
                "fragmented message larger than " + std::to_string(message_limit_) + " bytes");
  }
  if (assembly.parts.size() < assembly.total) return;
  std::string whole;
  whole.reserve(assembly.bytes);
  for (const auto& [n, piece] : assembly.parts) whole += piece;
  fragments_.erase(key);
  if (JsonNestingDepth(whole) > kMaxJsonDepth)
    return Fail(peer, id, "too_deep", "reassembled message nests too deep");
  const json inner = json::parse(whole, nullptr, false);
  if (inner.is_discarded())
    return Fail(peer, id, "bad_json", "reassembled fragments of '" + key + "' are not JSON");
  Dispatch(inner, peer, depth + 1);
}

}  // namespace teleop::server::net
