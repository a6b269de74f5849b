// Both WebSocket write paths (ServerOptions::ws_direct_send: the session's own frames in one
// gather write per batch, or Beast's async_write of each message): frame headers at every
// length boundary, Beast's control frames (pong, keep-alive ping) never interleaved with a
// message, a quiet observer kept alive by pings, and the on_written hook. Real server on
// an ephemeral loopback port, real Beast clients.
#include "server/net/ws_framing.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "server/net/http_server.h"
#include "server/net/websocket_session.h"
#include "tests/support/http_client_test.h"

namespace teleop::server::net {
namespace {

using testing::FakeServed;
using testing::WithToken;
using testing::WsClient;

std::vector<unsigned char> Header(bool binary, uint64_t length) {
  std::array<unsigned char, kMaxFrameHeader> out{};
  const size_t size = EncodeFrameHeader(binary, length, out.data());
  return {out.begin(), out.begin() + static_cast<long>(size)};
}

TEST(WsFraming, HeadersAtEachLengthBoundary) {
  using Bytes = std::vector<unsigned char>;
  EXPECT_EQ(Header(false, 0), (Bytes{0x81, 0}));
  EXPECT_EQ(Header(true, 125), (Bytes{0x82, 125}));
  EXPECT_EQ(Header(false, 126), (Bytes{0x81, 126, 0, 126}));
  EXPECT_EQ(Header(false, 65535), (Bytes{0x81, 126, 0xFF, 0xFF}));
  EXPECT_EQ(Header(true, 65536), (Bytes{0x82, 127, 0, 0, 0, 0, 0, 1, 0, 0}));
  EXPECT_EQ(Header(false, 0x0102030405060708ull), (Bytes{0x81, 127, 1, 2, 3, 4, 5, 6, 7, 8}));
}

// The parameter: ServerOptions::ws_direct_send.
class WsFramingServer : public ::testing::TestWithParam<bool> {
 protected:
  ServerOptions Options() const {
    ServerOptions options = WithToken("0123456789abcdef0123456789abcdef");
    options.ws_direct_send = GetParam();
    return options;
  }
  void Start(std::chrono::milliseconds idle_timeout = std::chrono::seconds(300)) {
    ServerOptions options = Options();
    options.ws_idle_timeout = idle_timeout;
    Start(options);
  }
  void Start(const ServerOptions& options) {
    served_ = std::make_unique<FakeServed>(options);
    hub_ = &served_->hub();
  }
  bool WaitClients(size_t count) { return served_->WaitClients(count); }
  unsigned short port() const { return served_->port(); }

  std::unique_ptr<FakeServed> served_;
  Hub* hub_ = nullptr;
};

TEST_P(WsFramingServer, EveryPayloadLengthArrivesIntact) {
  Start();
  WsClient client(port(), "/ws");
  ASSERT_TRUE(client.ReadOp("hello"));
  ASSERT_TRUE(client.Subscribe({"/scene", "/status", "/stats"}));
  ASSERT_TRUE(WaitClients(1));
  for (const size_t length : {size_t{0}, size_t{1}, size_t{125}, size_t{126}, size_t{65535},
                              size_t{65536}, size_t{3} << 20}) {
    std::string payload(length, 'a');
    for (size_t i = 0; i < length; ++i) payload[i] = static_cast<char>('a' + i % 26);
    const bool binary = length % 2 == 1;
    hub_->PublishBuffer("/scene", std::make_shared<const std::string>(payload), binary);
    bool got_binary = !binary;
    const auto received = client.Read(std::chrono::seconds(5), &got_binary);
    ASSERT_TRUE(received) << length;
    EXPECT_EQ(received->size(), length);
    EXPECT_TRUE(*received == payload) << length;
    EXPECT_EQ(got_binary, binary) << length;
  }
}

TEST_P(WsFramingServer, ABatchHoldsItsFrameUntilTheOutermostEnds) {
  Start();
  WsClient client(port(), "/ws");
  ASSERT_TRUE(client.ReadOp("hello"));
  ASSERT_TRUE(client.Subscribe({"/scene", "/status", "/stats"}));
  ASSERT_TRUE(WaitClients(1));
  // The session's own count (of messages taken for a write: the hub's counts them
  // written, which may lag behind the client's read).
  const auto sent = [this] { return hub_->Stats()["per_client"][0]["sent"].get<uint64_t>(); };
  const uint64_t sent_before = sent();
  {
    const Hub::FrameBatch frame(*hub_);
    hub_->Publish("/status", {{"n", 1}}, 1);
    {
      const Hub::FrameBatch inner(*hub_);  // nested: its messages go out with the outer's
      hub_->Publish("/scene", {{"n", 2}}, 2);
      hub_->Publish("/status", {{"n", 3}}, 3);  // replaces the unsent /status 1
    }
    hub_->Publish("/stats", {{"n", 4}}, 4);
    EXPECT_EQ(sent(), sent_before);  // nothing went out yet
    EXPECT_EQ(hub_->Stats()["drops"], 0);
  }
  EXPECT_EQ(hub_->Stats()["drops"], 1);
  // Queued in publish order (the replacement keeps its topic's first place).
  std::vector<int> order;
  for (int i = 0; i < 3; ++i) {
    const auto message =
        client.ReadUntil([](const nlohmann::json& m) { return m.contains("msg"); });
    ASSERT_TRUE(message);
    order.push_back((*message)["msg"]["n"]);
  }
  EXPECT_EQ(order, (std::vector<int>{3, 2, 4}));
  EXPECT_EQ(sent(), sent_before + 3);
}

TEST_P(WsFramingServer, PongsNeverInterleaveWithBatches) {
  Start();
  WsClient client(port(), "/ws", "", 4096);  // a small window: every batch goes out in pieces
  ASSERT_TRUE(client.ReadOp("hello"));
  ASSERT_TRUE(client.Subscribe({"/scene", "/status", "/stats"}));
  ASSERT_TRUE(WaitClients(1));
  // Three topics, one of them 1 MiB, every 2 ms, while the client pings between reads: a
  // pong written between two pieces of a batch would break the client's frame parser.
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    const auto big = std::make_shared<const std::string>(1 << 20, 'j');
    for (int64_t i = 0; !stop; ++i) {
      {
        const Hub::FrameBatch batch(*hub_);
        hub_->Publish("/status", {{"frame", i}}, i);
        hub_->PublishBuffer("/scene", big, false);
        hub_->Publish("/stats", {{"n", i}}, i);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));  // the load: a frame every 2 ms
    }
  });
  int messages = 0;
  for (int ping = 0; ping < 40 && client.open(); ++ping) {
    client.Ping();
    for (int i = 0; i < 5 && client.Read(std::chrono::seconds(5)); ++i) ++messages;
  }
  stop = true;
  publisher.join();
  EXPECT_TRUE(client.open());
  EXPECT_EQ(messages, 200);
  EXPECT_GE(client.pongs(), 35);  // the last few pongs may still be on the way
  EXPECT_EQ(hub_->ClientCount(), 1u);
}

TEST_P(WsFramingServer, QuietObserverIsKeptAliveAndADeadPeerIsClosed) {
  Start(std::chrono::milliseconds(200));
  WsClient quiet(port(), "/ws");  // reads (so answers pings) but never sends
  ASSERT_TRUE(quiet.ReadOp("hello"));
  ASSERT_TRUE(quiet.Subscribe({"/scene", "/status", "/stats"}));
  WsClient dead(port(), "/ws");  // never reads again: its pings go unanswered
  ASSERT_TRUE(dead.ReadOp("hello"));
  ASSERT_TRUE(dead.Subscribe({"/scene", "/status", "/stats"}));
  ASSERT_TRUE(WaitClients(2));
  // 1.5 s = 7.5 idle timeouts of messages every 50 ms.
  int received = 0;
  for (int i = 0; i < 30; ++i) {
    hub_->Publish("/status", {{"frame", i}}, i);
    if (quiet.ReadUntil([](const nlohmann::json& m) { return m.value("topic", "") == "/status"; },
                        std::chrono::seconds(2)))
      ++received;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // time passing is the test
  }
  EXPECT_EQ(received, 30);
  EXPECT_TRUE(quiet.open());
  EXPECT_TRUE(WaitClients(1));  // the dead peer was closed by the idle timeout
  // and its connection is closed, not only out of the hub: reading it ends with the
  // connection after what was sent before, not at a read timeout (nothing, such as a
  // second descriptor of the socket, keeps it open).
  while (dead.Read(std::chrono::seconds(5))) {
  }
  EXPECT_FALSE(dead.timed_out());
}

TEST_P(WsFramingServer, OnWrittenReportsEveryPublishedMessageOutOnTheSocket) {
  std::mutex mutex;
  std::vector<std::pair<std::string, int64_t>> written;
  ServerOptions options = Options();
  options.on_written = [&](const std::string& topic, int64_t published_ns) {
    std::lock_guard lock(mutex);
    written.emplace_back(topic, published_ns);
  };
  Start(options);
  WsClient client(port(), "/ws");
  ASSERT_TRUE(client.ReadOp("hello"));  // a reply: not a published message, not reported
  ASSERT_TRUE(client.Subscribe({"/scene", "/status", "/stats"}));
  ASSERT_TRUE(WaitClients(1));
  hub_->PublishBuffer("/scene", std::make_shared<const std::string>("{}"), false, 1234);
  hub_->PublishBuffer("/status", std::make_shared<const std::string>("{}"), false, 5678);
  ASSERT_TRUE(client.Read());
  ASSERT_TRUE(client.Read());
  const auto count = [&] {
    std::lock_guard lock(mutex);
    return written.size();
  };
  EXPECT_TRUE(testing::WaitFor([&] { return count() >= 2; }));
  std::lock_guard lock(mutex);
  EXPECT_EQ(written,
            (std::vector<std::pair<std::string, int64_t>>{{"/scene", 1234}, {"/status", 5678}}));
}

TEST_P(WsFramingServer, AClientThatStopsReadingIsClosedAtTheWriteTimeout) {
  ServerOptions options = Options();
  options.write_timeout = std::chrono::milliseconds(400);
  Start(options);
  WsClient stuck(port(), "/ws", "", 4096);  // a small window, and it never reads
  ASSERT_EQ(stuck.handshake_status, 101);
  stuck.SendJson({{"op", "subscribe"}, {"topic", "/scene"}});
  ASSERT_TRUE(WaitClients(1));
  ASSERT_TRUE(testing::WaitFor([&] { return hub_->HasSubscribers("/scene"); }));
  const auto big = std::make_shared<const std::string>(256 * 1024, 'j');
  // Publishes until the server gave up on the client (its socket is full after the first).
  EXPECT_TRUE(testing::WaitFor(
      [&] {
        hub_->PublishBuffer("/scene", big, false);
        return hub_->Stats()["write_timeouts"].get<int>() >= 1;
      },
      std::chrono::seconds(10)));
  EXPECT_TRUE(WaitClients(0));
}

INSTANTIATE_TEST_SUITE_P(WritePaths, WsFramingServer, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& info) {
                           return std::string(info.param ? "Direct" : "Beast");
                         });

}  // namespace
}  // namespace teleop::server::net
