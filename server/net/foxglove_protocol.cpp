#include "server/net/foxglove_protocol.h"

#include <utility>

#include "server/api/services.h"
#include "server/net/rosbridge_protocol.h"

namespace teleop::server::net {

namespace {

using json = nlohmann::json;

void PutU32(std::string& out, uint32_t value) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((value >> (8 * i)) & 0xFF);
}

void PutU64(std::string& out, uint64_t value) {
  for (int i = 0; i < 8; ++i) out += static_cast<char>((value >> (8 * i)) & 0xFF);
}

// Reads a u32 LE at `offset` of `data` and advances it; false if `data` is too short.
bool GetU32(std::string_view data, size_t& offset, uint32_t& value) {
  if (data.size() < offset + 4) return false;
  value = 0;
  for (int i = 0; i < 4; ++i)
    value |= static_cast<uint32_t>(static_cast<unsigned char>(data[offset + i])) << (8 * i);
  offset += 4;
  return true;
}

// The topic's JSON schema as Foxglove reads it: a CompressedImage's data is base64 text.
std::string ChannelSchema(const TopicSpec& spec) {
  json schema = spec.schema;
  if (spec.type.ends_with("CompressedImage") && schema.contains("properties") &&
      schema["properties"].contains("data")) {
    schema["properties"]["data"]["contentEncoding"] = "base64";
  }
  return schema.dump();
}

json ServiceSchema(const std::string& name) {
  return {{"encoding", "json"},
          {"schemaName", name},
          {"schemaEncoding", "jsonschema"},
          {"schema", R"({"type":"object"})"}};
}

// The services in the table's order; a service's id is its index + 1.
const ServiceSpec* ServiceById(uint32_t id) {
  const auto& services = Services();
  return id >= 1 && id <= services.size() ? &services[id - 1] : nullptr;
}

std::string ServiceName(const ServiceSpec& spec) {
  return spec.ros_alias.empty() ? spec.ros_name : spec.ros_alias;
}

bool IsRobotDescription(const std::string& name) {
  return name == "/robot_description" || name == "robot_description" ||
         name.ends_with(".robot_description");
}

}  // namespace

FoxgloveProtocol::FoxgloveProtocol(bool control, std::function<std::string()> robot_description,
                                   std::function<AssetReply(const std::string& uri)> fetch_asset)
    : control_(control),
      robot_description_(std::move(robot_description)),
      fetch_asset_(std::move(fetch_asset)) {}

std::optional<size_t> FoxgloveProtocol::TopicOfChannel(uint64_t channel) {
  const auto& topics = Topics();
  if (channel < 1 || channel > topics.size() || topics[channel - 1].binary) return std::nullopt;
  return static_cast<size_t>(channel - 1);
}

std::string FoxgloveProtocol::MessageFrame(uint32_t subscription, int64_t stamp_ns,
                                           std::string_view payload) {
  std::string frame;
  frame.reserve(13 + payload.size());
  frame += static_cast<char>(kMessageData);
  PutU32(frame, subscription);
  PutU64(frame, static_cast<uint64_t>(stamp_ns));
  frame += payload;
  return frame;
}

std::string FoxgloveProtocol::FetchAssetFrame(uint32_t request_id, const AssetReply& reply) {
  const std::string& error = reply.ok ? std::string() : reply.bytes_or_error;
  std::string frame;
  frame.reserve(10 + reply.bytes_or_error.size());
  frame += static_cast<char>(kFetchAssetResponse);
  PutU32(frame, request_id);
  frame += static_cast<char>(reply.ok ? 0 : 1);
  PutU32(frame, static_cast<uint32_t>(error.size()));
  frame += error;
  if (reply.ok) frame += reply.bytes_or_error;
  return frame;
}

void FoxgloveProtocol::Greet(FoxglovePeer& peer) const {
  json capabilities = {"services", "parameters"};
  if (fetch_asset_) capabilities.push_back("assets");
  peer.Send({{"op", "serverInfo"},
             {"name", "bh4-teleop"},
             {"capabilities", std::move(capabilities)},
             {"supportedEncodings", {"json"}},
             {"metadata", {{"role", control_ ? "operator" : "observer"}}}});
  json channels = json::array();
  const auto& topics = Topics();
  for (size_t i = 0; i < topics.size(); ++i) {
    if (topics[i].binary) continue;  // the page's own JPEG frames; cameras are CompressedImage
    channels.push_back({{"id", ChannelId(i)},
                        {"topic", topics[i].name},
                        {"encoding", "json"},
                        {"schemaName", topics[i].type},
                        {"schema", ChannelSchema(topics[i])},
                        {"schemaEncoding", "jsonschema"}});
  }
  peer.Send({{"op", "advertise"}, {"channels", std::move(channels)}});
  json services = json::array();
  const auto& table = Services();
  for (size_t i = 0; i < table.size(); ++i) {
    const std::string type = table[i].ros_type;
    services.push_back({{"id", i + 1},
                        {"name", ServiceName(table[i])},
                        {"type", type},
                        {"request", ServiceSchema(type + "_Request")},
                        {"response", ServiceSchema(type + "_Response")},
                        {"requestSchema", R"({"type":"object"})"},
                        {"responseSchema", R"({"type":"object"})"}});
  }
  peer.Send({{"op", "advertiseServices"}, {"services", std::move(services)}});
}

void FoxgloveProtocol::Fail(FoxglovePeer& peer, const std::string& message) const {
  peer.CountBadMessage();
  peer.Send({{"op", "status"}, {"level", 2}, {"message", message}});
}

void FoxgloveProtocol::Handle(const std::string& data, bool was_text, FoxglovePeer& peer) {
  if (!was_text) {
    if (!data.empty() && static_cast<uint8_t>(data[0]) == kServiceCallRequest)
      return CallService(data, peer);
    return Fail(peer,
                "binary message refused: only service call requests (opcode 0x02) are "
                "accepted (no client publishing)");
  }
  const json request = json::parse(data, nullptr, false);
  if (request.is_discarded() || !request.is_object() || !request.contains("op") ||
      !request["op"].is_string()) {
    return Fail(peer, "message must be a JSON object with a string 'op'");
  }
  const std::string op = request["op"];
  if (op == "subscribe") return Subscribe(request, peer);
  if (op == "unsubscribe") return Unsubscribe(request, peer);
  if (op == "getParameters") return GetParameters(request, peer);
  if (op == "fetchAsset") return FetchAsset(request, peer);
  if (op == "setParameters") return Fail(peer, "parameters are read-only on this server");
  if (op == "advertise" || op == "unadvertise")
    return Fail(peer, "'" + op + "' refused: no topic of this server takes input from clients");
  Fail(peer,
       "op '" + op +
           "' is not offered (subscribe, unsubscribe, getParameters, fetchAsset, service calls)");
}

void FoxgloveProtocol::Subscribe(const json& request, FoxglovePeer& peer) {
  if (!request.contains("subscriptions") || !request["subscriptions"].is_array())
    return Fail(peer, "'subscribe' needs 'subscriptions': [{id, channelId}]");
  for (const json& one : request["subscriptions"]) {
    if (!one.is_object() || !one.contains("id") || !one["id"].is_number_unsigned() ||
        one["id"] > UINT32_MAX || !one.contains("channelId") ||
        !one["channelId"].is_number_unsigned()) {
      Fail(peer, "a subscription needs an unsigned 'id' (u32) and 'channelId'");
      continue;
    }
    const uint32_t id = one["id"];
    const auto topic = TopicOfChannel(one["channelId"].get<uint64_t>());
    if (!topic) {
      Fail(peer, "no channel " + one["channelId"].dump());
      continue;
    }
    if (subscriptions_.count(id)) {
      Fail(peer, "subscription id " + std::to_string(id) + " is already in use");
      continue;
    }
    // One subscription per channel: a second one replaces the first.
    std::erase_if(subscriptions_, [&](const auto& entry) { return entry.second == *topic; });
    subscriptions_[id] = *topic;
    peer.SetChannelSubscription(*topic, id);
  }
}

void FoxgloveProtocol::Unsubscribe(const json& request, FoxglovePeer& peer) {
  if (!request.contains("subscriptionIds") || !request["subscriptionIds"].is_array())
    return Fail(peer, "'unsubscribe' needs 'subscriptionIds': [id]");
  for (const json& id : request["subscriptionIds"]) {
    const auto it = id.is_number_unsigned() && id <= UINT32_MAX
                        ? subscriptions_.find(id.get<uint32_t>())
                        : subscriptions_.end();
    if (it == subscriptions_.end()) {
      Fail(peer, "no subscription " + id.dump());
      continue;
    }
    peer.SetChannelSubscription(it->second, std::nullopt);
    subscriptions_.erase(it);
  }
}

void FoxgloveProtocol::FetchAsset(const json& request, FoxglovePeer& peer) const {
  if (!request.contains("requestId") || !request["requestId"].is_number_unsigned() ||
      request["requestId"] > UINT32_MAX || !request.contains("uri") ||
      !request["uri"].is_string()) {
    return Fail(peer, "'fetchAsset' needs an unsigned 'requestId' (u32) and a string 'uri'");
  }
  const std::string uri = request["uri"];
  const AssetReply reply =
      fetch_asset_
          ? fetch_asset_(uri)
          : AssetReply{false, "this server does not offer assets (no 'assets' capability)"};
  peer.SendBinary(FetchAssetFrame(request["requestId"].get<uint32_t>(), reply));
}

void FoxgloveProtocol::GetParameters(const json& request, FoxglovePeer& peer) const {
  std::vector<std::string> names;
  if (request.contains("parameterNames") && request["parameterNames"].is_array()) {
    for (const json& name : request["parameterNames"])
      if (name.is_string()) names.push_back(name);
  }
  if (names.empty()) names.push_back("/robot_description");  // none named: all of them
  json parameters = json::array();
  for (const std::string& name : names) {
    if (!IsRobotDescription(name) || !robot_description_) continue;
    parameters.push_back({{"name", name}, {"value", robot_description_()}});
  }
  json reply = {{"op", "parameterValues"}, {"parameters", std::move(parameters)}};
  if (request.contains("id") && request["id"].is_string()) reply["id"] = request["id"];
  peer.Send(reply);
}

void FoxgloveProtocol::CallService(std::string_view data, FoxglovePeer& peer) {
  size_t offset = 1;
  uint32_t service_id = 0, call_id = 0, encoding_length = 0;
  if (!GetU32(data, offset, service_id) || !GetU32(data, offset, call_id) ||
      !GetU32(data, offset, encoding_length) || data.size() < offset + encoding_length) {
    return Fail(peer, "service call request too short");
  }
  const std::string encoding(data.substr(offset, encoding_length));
  const std::string_view payload = data.substr(offset + encoding_length);
  const auto failure = [&peer, service_id, call_id](const std::string& message) {
    peer.CountBadMessage();
    peer.Send({{"op", "serviceCallFailure"},
               {"serviceId", service_id},
               {"callId", call_id},
               {"message", message}});
  };
  const ServiceSpec* spec = ServiceById(service_id);
  if (spec == nullptr) return failure("no service " + std::to_string(service_id));
  if (encoding != "json") return failure("encoding '" + encoding + "' refused: json only");
  json args = payload.empty() ? json::object() : json::parse(payload, nullptr, false);
  if (args.is_array() && args.empty()) args = json::object();
  if (args.is_discarded() || !args.is_object()) return failure("the request must be a JSON object");
  if (spec->role == Role::kOperator && !control_) {
    return failure("service '" + ServiceName(*spec) +
                   "' needs the operator role (connect with the operator token)");
  }
  const bool trigger = spec->ros_type == "std_srvs/Trigger";
  const std::string name = ServiceName(*spec);
  peer.CallService(
      spec->name, args, [&peer, service_id, call_id, name, trigger](const ServiceResult& result) {
        const json response = ServiceResponse(nullptr, name, result, trigger);
        if (!response.value("result", false)) {
          const json& values = response["values"];
          peer.Send({{"op", "serviceCallFailure"},
                     {"serviceId", service_id},
                     {"callId", call_id},
                     {"message", values.is_string() ? values.get<std::string>() : values.dump()}});
          return;
        }
        std::string frame(1, static_cast<char>(kServiceCallResponse));
        PutU32(frame, service_id);
        PutU32(frame, call_id);
        PutU32(frame, 4);
        frame += "json";
        frame += response["values"].dump(-1, ' ', false, json::error_handler_t::replace);
        peer.SendBinary(std::move(frame));
      });
}

}  // namespace teleop::server::net
