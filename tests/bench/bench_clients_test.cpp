// The network bench's client process (`bench --ws-clients`) against the real server on
// loopback: its own frame reader parses every frame length, counts every joint state and
// answers the server's keep-alive pings (else the server would close it at the idle
// timeout and frames would be missing).
#include <gtest/gtest.h>

#include <chrono>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include "server/bench/bench_network.h"
#include "server/net/hub.h"
#include "tests/support/http_client_test.h"

namespace teleop::server::bench {
namespace {

using testing::FakeServed;
using testing::WithToken;

TEST(BenchClients, ReaderCountsEveryFrameOfEveryLengthAndAnswersPings) {
  net::ServerOptions options = WithToken("0123456789abcdef0123456789abcdef");
  options.ws_idle_timeout = std::chrono::milliseconds(200);  // pings every 100 ms
  FakeServed served(options);
  std::stringstream out;
  std::streambuf* const saved = std::cout.rdbuf(out.rdbuf());
  std::thread clients([&] { RunBenchClients(served.port(), 3); });
  EXPECT_TRUE(served.WaitClients(3));
  // The last of each client's subscriptions (the bench's clients subscribe as the page does).
  EXPECT_TRUE(served.WaitSubscribed("/stats", 3));
  // Beside each joint state a /scene message with a 16-bit or a 64-bit length field.
  const auto medium = std::make_shared<const std::string>(300, 'm');
  const auto large = std::make_shared<const std::string>(70000, 'l');
  constexpr int kFrames = 60;  // 0.6 s: three idle timeouts
  for (int i = 0; i < kFrames; ++i) {
    {
      const net::Hub::FrameBatch batch(served.hub());
      served.hub().Publish("/hand/joint_states", BenchJointStates(i), i);
      served.hub().PublishBuffer("/scene", i % 2 == 0 ? medium : large, false);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // idle timeouts must pass
  }
  served.hub().Publish("/scene", {{"bench_end", true}}, 0);
  clients.join();
  std::cout.rdbuf(saved);

  std::string line, last;
  while (std::getline(out, line)) {
    if (!line.empty()) last = line;
  }
  const auto result = nlohmann::json::parse(last, nullptr, false);
  ASSERT_TRUE(result.is_object()) << out.str();
  EXPECT_EQ(result["samples"], 3 * kFrames);
  EXPECT_EQ(result["min_received"], kFrames);
  EXPECT_EQ(result["gaps"], 0);
  EXPECT_EQ(result["errors"], 0);
  EXPECT_GT(result["p99_ms"].get<double>(), 0.0);
  // Every read carried the kernel's receive stamp; bytes arrive before they are read.
  EXPECT_EQ(result["arrival_samples"], 3 * kFrames);
  EXPECT_GT(result["arrival_p50_ms"].get<double>(), 0.0);
  EXPECT_LE(result["arrival_p50_ms"].get<double>(), result["p50_ms"].get<double>());
  EXPECT_LE(result["arrival_p99_ms"].get<double>(), result["p99_ms"].get<double>());
  EXPECT_TRUE(served.WaitClients(0));  // they left when they were done
}

// The floor run's figures are real sends: positive and ordered (first <= last, p50 <= p99).
TEST(BenchClients, LoopbackFloorTimesRealSends) {
  const nlohmann::json floor = RunLoopbackFloor(4, 10, 1500);
  const double first = floor["first_p50"], last = floor["last_p50"];
  EXPECT_GT(first, 0.0);
  EXPECT_LE(first, last);
  EXPECT_LE(last, floor["last_p99"].get<double>());
}

}  // namespace
}  // namespace teleop::server::bench
