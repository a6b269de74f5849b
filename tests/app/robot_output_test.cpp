#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <string>

#include <nlohmann/json.hpp>

#include "server/app/robot_output.h"

namespace teleop::server::app {
namespace {

/// A UDP socket bound on 127.0.0.1 at an ephemeral port.
class Receiver {
 public:
  Receiver() {
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~Receiver() { close(fd_); }
  int port() const { return port_; }
  /// One datagram, or "" after 2 s.
  std::string Receive() {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, 2000) != 1) return "";
    char buffer[65536];
    const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
    return n > 0 ? std::string(buffer, static_cast<size_t>(n)) : "";
  }

 private:
  int fd_ = -1;
  int port_ = 0;
};

TEST(RobotOutputUdp, SendsJointStateJsonWithTheCaptureStamp) {
  Receiver rx;
  auto out = OpenRobotOutput("udp:127.0.0.1:" + std::to_string(rx.port()));
  JointCommand c;
  c.stamp_ns = 12'345'678'901;
  c.name = {"index_abduction", "index_proximal"};
  c.position = {0.1, -0.05};
  c.velocity = {1.0, 0.0};
  out->Send(c);
  const auto j = nlohmann::json::parse(rx.Receive());
  EXPECT_EQ(j["header"]["stamp"]["sec"], 12);
  EXPECT_EQ(j["header"]["stamp"]["nanosec"], 345678901);
  EXPECT_EQ(j["name"][1], "index_proximal");
  EXPECT_DOUBLE_EQ(j["position"][0].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(j["velocity"][0].get<double>(), 1.0);
  EXPECT_EQ(out->sent(), 1u);
  EXPECT_EQ(out->errors(), 0u);
  EXPECT_EQ(out->Describe(), "udp:127.0.0.1:" + std::to_string(rx.port()));
}

TEST(RobotOutputUdp, ManyCommandsArriveInOrder) {
  Receiver rx;
  UdpJsonRobotOutput out("127.0.0.1", rx.port());
  for (int i = 0; i < 20; ++i) {
    JointCommand c;
    c.stamp_ns = i;
    c.name = {"j"};
    c.position = {static_cast<double>(i)};
    out.Send(c);
  }
  for (int i = 0; i < 20; ++i) {
    const auto j = nlohmann::json::parse(rx.Receive());
    EXPECT_EQ(j["header"]["stamp"]["nanosec"], i);
  }
  EXPECT_EQ(out.sent(), 20u);
}

TEST(RobotOutputUdp, OversizedDatagramIsCountedNotThrown) {
  Receiver rx;
  UdpJsonRobotOutput out("127.0.0.1", rx.port());
  JointCommand c;
  c.name.assign(20000, "a_long_joint_name_to_exceed_the_udp_limit");
  c.position.assign(20000, 0.0);
  EXPECT_NO_THROW(out.Send(c));
  EXPECT_EQ(out.errors(), 1u);
  EXPECT_EQ(out.sent(), 0u);
}

TEST(RobotOutputSpec, BadSpecsAreRefused) {
  EXPECT_THROW(OpenRobotOutput("tcp:127.0.0.1:9"), std::invalid_argument);
  EXPECT_THROW(OpenRobotOutput("udp:127.0.0.1"), std::invalid_argument);
  EXPECT_THROW(OpenRobotOutput("udp:127.0.0.1:99999"), std::invalid_argument);
  EXPECT_THROW(OpenRobotOutput("udp:127.0.0.1:12x"), std::invalid_argument);
  EXPECT_EQ(OpenRobotOutput("udp:[::1]:9000")->Describe(), "udp:[::1]:9000");
}

}  // namespace
}  // namespace teleop::server::app
