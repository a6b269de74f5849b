#include "server/app/robot_output_bridge.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace teleop::server::app {
namespace {

using nlohmann::json;
constexpr uint32_t kCommandChannel = 1;        // the client channel id we advertise (Foxglove)
constexpr uint32_t kMeasuredSubscription = 1;  // our subscription id of the measured topic
constexpr uint8_t kClientMessageData = 0x01;   // Foxglove client binary opcode
constexpr uint8_t kServerMessageData = 0x01;   // Foxglove server binary opcode

int64_t EpochNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

uint32_t ReadU32(const std::string& bytes, size_t at) {
  uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
  return v;
}

double Lookup(const std::map<std::string, double>& values, const std::string& joint,
              double fallback) {
  const auto it = values.find(joint);
  return it == values.end() ? fallback : it->second;
}

}  // namespace

json DriverMessage(const JointCommand& command, const RobotOutputConfig& config, uint64_t sequence,
                   int64_t stamp_ns) {
  const std::vector<std::string>& joints = config.joints.empty() ? command.name : config.joints;
  const bool has_velocity = command.velocity.size() == command.name.size();
  std::vector<double> position, velocity;
  for (const std::string& joint : joints) {
    const auto it = std::find(command.name.begin(), command.name.end(), joint);
    if (it == command.name.end())
      throw std::invalid_argument("robot output: joint '" + joint + "' is not in the command");
    const size_t i = static_cast<size_t>(it - command.name.begin());
    const double scale = Lookup(config.scale, joint, 1.0);
    position.push_back(Lookup(config.offset, joint, 0.0) + scale * command.position[i]);
    if (has_velocity) velocity.push_back(scale * command.velocity[i]);
  }
  if (!IsJointStateType(config.type)) {
    const json dim = {{"label", "seq=" + std::to_string(sequence)},
                      {"size", joints.size()},
                      {"stride", joints.size()}};
    return {{"layout", {{"dim", json::array({dim})}, {"data_offset", 0}}}, {"data", position}};
  }
  return {{"header",
           {{"stamp", {{"sec", stamp_ns / 1000000000}, {"nanosec", stamp_ns % 1000000000}}},
            {"frame_id", ""}}},
          {"name", joints},
          {"position", position},
          {"velocity", velocity},
          {"effort", json::array()}};
}

BridgeRobotOutput::BridgeRobotOutput(BridgeProtocol protocol, const std::string& url,
                                     std::string topic, RobotOutputConfig config,
                                     const WsLinkFactory& factory)
    : protocol_(protocol), url_(url), topic_(std::move(topic)), config_(std::move(config)) {
  if (!factory) throw std::invalid_argument("--robot " + Describe() + ": no WebSocket client here");
  const std::string subprotocol =
      protocol_ == BridgeProtocol::kFoxglove ? "foxglove.websocket.v1" : "";
  link_ = factory(url_, subprotocol,
                  {[this] { OnOpen(); },
                   [this](const std::string& payload, bool binary) { OnMessage(payload, binary); },
                   [this](const std::string& reason) {
                     advertised_ = false;
                     SetError("connection lost: " + reason);
                   }});
  link_->Start();
  sender_ = std::thread([this] { SendLoop(); });
}

BridgeRobotOutput::~BridgeRobotOutput() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  sender_.join();
  link_.reset();  // joins the link's thread before the handlers' target goes
}

std::string BridgeRobotOutput::Describe() const {
  return std::string(protocol_ == BridgeProtocol::kFoxglove ? "foxglove:" : "rosbridge:") + url_ +
         topic_;
}

void BridgeRobotOutput::Send(const JointCommand& command) {
  std::lock_guard lock(mutex_);
  held_ = command;
}

void BridgeRobotOutput::SetError(std::string error) {
  std::lock_guard lock(mutex_);
  last_error_ = std::move(error);
}

void BridgeRobotOutput::OnOpen() {
  advertised_ = false;
  if (protocol_ == BridgeProtocol::kFoxglove) return;  // advertises once serverInfo came
  link_->SendText(
      json(
          {{"op", "advertise"}, {"id", "bh4-advertise"}, {"topic", topic_}, {"type", config_.type}})
          .dump());
  if (!config_.measured_topic.empty()) {
    // The measured type in the spelling of the configured one (ROS 2 "/msg/" or ROS 1).
    const bool ros2 = config_.type.find("/msg/") != std::string::npos;
    link_->SendText(json({{"op", "subscribe"},
                          {"id", "bh4-measured"},
                          {"topic", config_.measured_topic},
                          {"type", ros2 ? "sensor_msgs/msg/JointState" : "sensor_msgs/JointState"}})
                        .dump());
  }
  advertised_ = true;
}

void BridgeRobotOutput::OnMessage(const std::string& payload, bool binary) {
  try {
    OnMessageUnchecked(payload, binary);
  } catch (const json::exception& e) {  // a field of an unexpected type
    SetError(std::string("bridge message not understood: ") + e.what());
  }
}

void BridgeRobotOutput::OnMessageUnchecked(const std::string& payload, bool binary) {
  if (binary) {
    // Foxglove message data: opcode, subscription id (u32 LE), stamp (u64 LE), payload.
    if (protocol_ != BridgeProtocol::kFoxglove || payload.size() < 13 ||
        static_cast<uint8_t>(payload[0]) != kServerMessageData ||
        ReadU32(payload, 1) != kMeasuredSubscription)
      return;
    const json message = json::parse(payload.substr(13), nullptr, false);
    if (!message.is_discarded()) OnMeasured(message);
    return;
  }
  const json message = json::parse(payload, nullptr, false);
  if (!message.is_object()) return;
  const std::string op = message.value("op", "");
  if (protocol_ == BridgeProtocol::kFoxglove) return OnFoxgloveText(message);
  if (op == "publish" && message.value("topic", "") == config_.measured_topic &&
      message.contains("msg"))
    OnMeasured(message["msg"]);
  if (op == "status" && message.value("level", "") == "error")
    SetError("rosbridge: " + message.value("msg", std::string("error")));
}

void BridgeRobotOutput::OnFoxgloveText(const json& message) {
  const std::string op = message.value("op", "");
  if (op == "serverInfo") {
    const json capabilities = message.value("capabilities", json::array());
    if (std::find(capabilities.begin(), capabilities.end(), "clientPublish") == capabilities.end())
      return SetError("foxglove: the server does not offer clientPublish");
    const json encodings = message.value("supportedEncodings", json::array());
    if (!encodings.empty() &&
        std::find(encodings.begin(), encodings.end(), "json") == encodings.end())
      return SetError("foxglove: the server does not accept json client messages");
    const json channel = {{"id", kCommandChannel},
                          {"topic", topic_},
                          {"encoding", "json"},
                          {"schemaName", config_.type}};
    link_->SendText(json({{"op", "advertise"}, {"channels", json::array({channel})}}).dump());
    advertised_ = true;
  } else if (op == "advertise" && !config_.measured_topic.empty()) {
    for (const json& channel : message.value("channels", json::array())) {
      if (channel.value("topic", "") != config_.measured_topic) continue;
      if (channel.value("encoding", "") != "json") {
        SetError("foxglove: " + config_.measured_topic + " is " + channel.value("encoding", "?") +
                 ", only json is read");
        continue;
      }
      const json subscription = {{"id", kMeasuredSubscription}, {"channelId", channel["id"]}};
      link_->SendText(
          json({{"op", "subscribe"}, {"subscriptions", json::array({subscription})}}).dump());
    }
  } else if (op == "status" && message.value("level", 0) >= 2) {
    SetError("foxglove: " + message.value("message", std::string("error")));
  }
}

void BridgeRobotOutput::OnMeasured(const json& joint_state) {
  if (!joint_state.is_object() || !joint_state.contains("name") ||
      !joint_state.contains("position"))
    return;
  int64_t stamp_ns = 0;
  if (joint_state.contains("header")) {
    const json stamp = joint_state["header"].value("stamp", json::object());
    stamp_ns = stamp.value("sec", int64_t{0}) * 1000000000 +
               stamp.value("nanosec", stamp.value("nsec", int64_t{0}));
  }
  std::lock_guard lock(mutex_);
  measured_ = {
      {"name", joint_state["name"]}, {"position", joint_state["position"]}, {"stamp_ns", stamp_ns}};
}

void BridgeRobotOutput::SendLoop() {
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / config_.rate_hz));
  auto next = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_);
  while (true) {
    next += period;
    const auto now = std::chrono::steady_clock::now();
    if (next < now) next = now;  // late (a loaded machine): go on from now, never in a burst
    if (wake_.wait_until(lock, next, [this] { return stop_; })) return;
    if (!held_) continue;
    const JointCommand command = *held_;
    lock.unlock();
    PublishOne(command);
    lock.lock();
  }
}

void BridgeRobotOutput::PublishOne(const JointCommand& command) {
  if (!link_->connected() || !advertised_) {
    ++errors_;
    return;
  }
  json message;
  {
    std::lock_guard lock(mutex_);
    last_stamp_ns_ = std::max(last_stamp_ns_ + 1, EpochNowNs());  // rising even if the clock steps
    try {
      message = DriverMessage(command, config_, ++sequence_, last_stamp_ns_);
    } catch (const std::invalid_argument& e) {
      last_error_ = e.what();
      ++errors_;
      return;
    }
    commanded_ = {
        {"name", config_.joints.empty() ? command.name : config_.joints},
        {"position", IsJointStateType(config_.type) ? message["position"] : message["data"]}};
  }
  if (protocol_ == BridgeProtocol::kFoxglove) {
    std::string frame(5, '\0');
    frame[0] = static_cast<char>(kClientMessageData);
    for (int i = 0; i < 4; ++i)
      frame[1 + i] = static_cast<char>((kCommandChannel >> (8 * i)) & 0xff);
    link_->SendBinary(frame + message.dump());
  } else {
    link_->SendText(json({{"op", "publish"}, {"topic", topic_}, {"msg", message}}).dump());
  }
  ++sent_;
}

json BridgeRobotOutput::Json() const {
  std::lock_guard lock(mutex_);
  return {{"spec", Describe()},
          {"type", config_.type},
          {"rate_hz", config_.rate_hz},
          {"connected", link_->connected()},
          {"advertised", advertised_.load()},
          {"sent", sent_.load()},
          {"errors", errors_.load()},
          {"sequence", sequence_},
          {"last_error", last_error_},
          {"link", link_->Stats()},
          {"commanded", commanded_.is_null() ? json(nullptr) : commanded_},
          {"measured", measured_.is_null() ? json(nullptr) : measured_}};
}

}  // namespace teleop::server::app
