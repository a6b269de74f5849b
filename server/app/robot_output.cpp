#include "server/app/robot_output.h"

#include <fcntl.h>
#include <netdb.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <unistd.h>

#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "server/app/robot_output_bridge.h"

namespace teleop::server::app {

std::string JointCommandJson(const JointCommand& command) {
  const int64_t sec = command.stamp_ns / 1000000000;
  const int64_t nanosec = command.stamp_ns % 1000000000;
  nlohmann::json j = {
      {"header", {{"stamp", {{"sec", sec}, {"nanosec", nanosec}}}, {"frame_id", ""}}},
      {"name", command.name},
      {"position", command.position},
      {"velocity", command.velocity}};
  return j.dump();
}

UdpJsonRobotOutput::UdpJsonRobotOutput(const std::string& host, int port)
    : host_(host), port_(port) {
  if (port < 1 || port > 65535)
    throw std::runtime_error("robot udp:" + host + ":" + std::to_string(port) + ": bad port");
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const int rc = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
  if (rc != 0 || !found) {
    throw std::runtime_error("robot " + Describe() + ": cannot resolve host: " + gai_strerror(rc));
  }
  fd_ = socket(found->ai_family, SOCK_DGRAM, 0);
  if (fd_ < 0) {
    freeaddrinfo(found);
    throw std::runtime_error("robot " + Describe() +
                             ": cannot open socket: " + std::strerror(errno));
  }
  fcntl(fd_, F_SETFL, fcntl(fd_, F_GETFL, 0) | O_NONBLOCK);
  const auto* bytes = reinterpret_cast<const unsigned char*>(found->ai_addr);
  address_.assign(bytes, bytes + found->ai_addrlen);
  address_length_ = static_cast<unsigned>(found->ai_addrlen);
  freeaddrinfo(found);
}

UdpJsonRobotOutput::~UdpJsonRobotOutput() {
  if (fd_ >= 0) close(fd_);
}

std::string UdpJsonRobotOutput::Describe() const {
  const bool v6 = host_.find(':') != std::string::npos;
  return "udp:" + (v6 ? "[" + host_ + "]" : host_) + ":" + std::to_string(port_);
}

void UdpJsonRobotOutput::Send(const JointCommand& command) {
  const std::string text = JointCommandJson(command);
  const ssize_t n = sendto(fd_, text.data(), text.size(), MSG_DONTWAIT,
                           reinterpret_cast<const sockaddr*>(address_.data()), address_length_);
  if (n == static_cast<ssize_t>(text.size())) {
    ++sent_;
  } else {
    ++errors_;
  }
}

namespace {

/// "foxglove:ws://HOST:PORT/TOPIC" after its scheme: the bridge URL and the topic.
std::unique_ptr<RobotOutput> OpenBridge(const std::string& spec, BridgeProtocol protocol,
                                        const std::string& rest, const RobotOutputConfig& config,
                                        const WsLinkFactory& factory) {
  const std::string scheme = spec.substr(0, spec.size() - rest.size());
  const std::string usage = "--robot '" + spec + "': expected " + scheme + "ws://HOST:PORT/TOPIC";
  if (rest.rfind("ws://", 0) != 0) throw std::invalid_argument(usage);
  const size_t slash = rest.find('/', 5);
  if (slash == std::string::npos || slash + 1 >= rest.size() || slash == 5)
    throw std::invalid_argument(usage);
  if (!factory)
    throw std::invalid_argument("--robot '" + spec + "': this command has no WebSocket client");
  try {
    return std::make_unique<BridgeRobotOutput>(protocol, rest.substr(0, slash), rest.substr(slash),
                                               config, factory);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("--robot " + std::string(e.what()));
  }
}

}  // namespace

std::unique_ptr<RobotOutput> OpenRobotOutput(const std::string& spec,
                                             const RobotOutputConfig& config,
                                             const WsLinkFactory& factory) {
  for (const auto& [scheme, protocol] :
       {std::pair{std::string("foxglove:"), BridgeProtocol::kFoxglove},
        std::pair{std::string("rosbridge:"), BridgeProtocol::kRosbridge}}) {
    if (spec.rfind(scheme, 0) == 0)
      return OpenBridge(spec, protocol, spec.substr(scheme.size()), config, factory);
  }
  const std::string prefix = "udp:";
  if (spec.rfind(prefix, 0) != 0) {
    throw std::invalid_argument("--robot '" + spec +
                                "': expected udp:HOST:PORT, foxglove:ws://HOST:PORT/TOPIC or "
                                "rosbridge:ws://HOST:PORT/TOPIC");
  }
  const std::string rest = spec.substr(prefix.size());
  std::string host, port_text;
  if (!rest.empty() && rest[0] == '[') {
    const size_t close = rest.find("]:");
    if (close == std::string::npos)
      throw std::invalid_argument("--robot '" + spec + "': expected udp:[IPV6]:PORT");
    host = rest.substr(1, close - 1);
    port_text = rest.substr(close + 2);
  } else {
    const size_t colon = rest.rfind(':');
    if (colon == std::string::npos || colon == 0)
      throw std::invalid_argument("--robot '" + spec + "': expected udp:HOST:PORT");
    host = rest.substr(0, colon);
    port_text = rest.substr(colon + 1);
  }
  int port = 0;
  try {
    size_t used = 0;
    port = std::stoi(port_text, &used);
    if (used != port_text.size()) throw std::invalid_argument("trailing");
  } catch (const std::exception&) {
    throw std::invalid_argument("--robot '" + spec + "': port must be a number 1..65535");
  }
  if (port < 1 || port > 65535)
    throw std::invalid_argument("--robot '" + spec + "': port must be a number 1..65535");
  return std::make_unique<UdpJsonRobotOutput>(host, port);
}

}  // namespace teleop::server::app
