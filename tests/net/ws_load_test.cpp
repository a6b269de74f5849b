#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <thread>

#include "server/net/http_server.h"
#include "tests/support/http_client_test.h"

namespace teleop::server::net {
namespace {

using namespace testing;

/// An observer that reads everything asynchronously and counts joint states.
struct CountingClient {
  explicit CountingClient(asio::io_context& io) : ws(io) {}
  void Connect(unsigned short port) {
    ws.next_layer().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    ws.handshake("127.0.0.1:" + std::to_string(port), "/ws");
    ws.write(asio::buffer(std::string(R"({"op":"subscribe","topic":"/hand/joint_states"})")));
    ws.write(asio::buffer(std::string(R"({"op":"subscribe","topic":"/status"})")));
  }
  void ReadLoop() {
    ws.async_read(buffer, [this](beast::error_code ec, size_t) {
      if (ec) return;
      const std::string text = beast::buffers_to_string(buffer.data());
      buffer.consume(buffer.size());
      if (text.find(R"("op":"publish","topic":"/hand/joint_states")") != std::string::npos)
        ++joint_states;
      if (text.find(R"("op":"publish","topic":"/vision/markers")") != std::string::npos) ++markers;
      if (text.find(R"("load_end":true)") != std::string::npos) ++ends;
      ReadLoop();
    });
  }
  websocket::stream<tcp::socket> ws;
  beast::flat_buffer buffer;
  std::atomic<int> joint_states{0};
  std::atomic<int> markers{0};
  std::atomic<int> ends{0};  // the end marker seen
};

TEST(WsLoad, HundredObserversKeepReceivingBesideOneThatNeverReads) {
  FakeServed served(WithToken("t"));
  Hub* const hub = &served.hub();

  // The slow client: tiny receive buffer, never reads, subscribed to the big topic.
  WsClient slow(served.port(), "/ws", "", 4096);
  ASSERT_EQ(slow.handshake_status, 101);
  for (const char* topic : {"/hand/joint_states", "/vision/markers", "/status"})
    slow.SendJson({{"op", "subscribe"}, {"topic", topic}});

  asio::io_context io;
  std::vector<std::unique_ptr<CountingClient>> clients;
  for (int i = 0; i < 100; ++i) {
    clients.push_back(std::make_unique<CountingClient>(io));
    clients.back()->Connect(served.port());
  }
  ASSERT_TRUE(WaitFor([hub] { return hub->ClientCount() == 101; })) << hub->ClientCount();
  // Until the server has read every client's subscriptions (the handshake alone does not
  // wait for it; on a busy machine the first markers went out before it, 9 of 20 runs).
  const auto subscribed_two = [hub] {
    const nlohmann::json stats = hub->Stats();
    int count = 0;
    for (const auto& one : stats["per_client"]) count += one["subscribed"].size() == 2;
    return count;
  };
  ASSERT_TRUE(WaitFor([&] { return subscribed_two() == 100; })) << subscribed_two();
  ASSERT_TRUE(
      WaitFor([&] { return subscribed_two() == 100 && hub->HasSubscribers("/vision/markers"); }));
  for (auto& client : clients) client->ReadLoop();
  std::thread reader([&io] { io.run(); });

  // One second at 60 Hz: small joint states for everyone, 256 KiB markers that only
  // the slow client is subscribed to (so its socket fills quickly).
  const nlohmann::json big = {{"blob", std::string(256 * 1024, 'x')}};
  constexpr int kFrames = 60;
  size_t max_queue = 0;
  auto next = std::chrono::steady_clock::now();
  for (int frame = 0; frame < kFrames; ++frame) {
    hub->Publish("/hand/joint_states", {{"name", {"a"}}, {"position", {frame * 0.01}}}, frame);
    hub->Publish("/vision/markers", big, frame);
    hub->Publish("/status", {{"frame", frame}}, frame);
    max_queue = std::max(max_queue, hub->Stats()["max_queue"].get<size_t>());
    next += std::chrono::microseconds(16667);
    std::this_thread::sleep_until(next);  // the pipeline's 60 Hz
  }
  // Until every reader has all that was published before the end marker (the newest of a
  // topic always goes out).
  hub->Publish("/status", {{"load_end", true}}, kFrames);
  EXPECT_TRUE(WaitFor([&] {
    return std::all_of(clients.begin(), clients.end(),
                       [](const auto& client) { return client->ends.load() == 1; });
  }));
  const auto stats = hub->Stats();
  for (const auto& client : clients) {
    EXPECT_GT(client->joint_states.load(), kFrames / 2);
    EXPECT_EQ(client->markers.load(), 0);
  }
  EXPECT_LE(max_queue, Hub::Topics().size());
  uint64_t slow_drops = 0, others_max_queue = 0;
  for (const auto& one : stats["per_client"]) {
    EXPECT_LE(one["queued"].get<size_t>(), Hub::Topics().size());
    if (one["subscribed"].size() == 3)
      slow_drops = std::max<uint64_t>(slow_drops, one["drops"].get<uint64_t>());
    else
      others_max_queue = std::max<uint64_t>(others_max_queue, one["queued"].get<uint64_t>());
  }
  EXPECT_GT(slow_drops, 0u) << stats.dump().substr(0, 500);
  EXPECT_GE(stats["drops"].get<uint64_t>(), slow_drops);
  const auto metrics = Request(served.port(), http::verb::get, "/metrics");
  EXPECT_NE(
      metrics.body.find("teleop_ws_drops_total " + std::to_string(stats["drops"].get<uint64_t>())),
      std::string::npos);

  for (auto& client : clients) {
    beast::error_code ec;
    client->ws.next_layer().close(ec);
  }
  io.stop();
  reader.join();
}

TEST(WsLoad, ServerStopsWhileThePipelineKeepsPublishing) {
  // The pipeline thread may publish while the server stops and after it is gone; the
  // sessions must not outlive the io_context (this crashed SystemServe's teardown).
  FakeController controller;
  auto hub = std::make_shared<Hub>();
  ServerOptions options;
  options.port = 0;
  options.token = "t";
  auto server = std::make_unique<HttpServer>(options, controller, hub);
  server->Start();
  std::vector<std::unique_ptr<WsClient>> clients;
  for (int i = 0; i < 8; ++i) clients.push_back(std::make_unique<WsClient>(server->port(), "/ws"));
  ASSERT_TRUE(WaitFor([&] { return hub->ClientCount() == 8; })) << hub->ClientCount();
  std::atomic<bool> stop{false};
  std::atomic<int> published{0};
  std::thread publisher([&] {
    const nlohmann::json msg = {{"name", {"a"}}, {"position", {0.1}}};
    while (!stop.load()) {
      hub->Publish("/hand/joint_states", msg, 1);
      hub->Stats();
      published.fetch_add(1);
    }
  });
  while (published.load() < 1000) std::this_thread::yield();
  server->Stop();
  EXPECT_EQ(hub->ClientCount(), 0u);
  server.reset();
  const int after = published.load();
  while (published.load() < after + 1000) std::this_thread::yield();
  stop = true;
  publisher.join();
  clients.clear();
  EXPECT_EQ(hub->ClientCount(), 0u);
}

}  // namespace
}  // namespace teleop::server::net
