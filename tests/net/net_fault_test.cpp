// Network faults and bad input (issue 7): invalid UTF-8, deep nesting, oversized
// messages, slowloris, clients that never read or vanish mid-write, connection churn.
// Real server on an ephemeral loopback port, real Beast clients; short timeouts come
// from ServerOptions so no test waits long.
#include <gtest/gtest.h>
#include <poll.h>

#include <array>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

#include "server/net/http_server.h"
#include "server/net/rest_routes.h"
#include "server/net/websocket_session.h"
#include "tests/support/http_client_test.h"

namespace teleop::server::net {
namespace {

namespace fs = std::filesystem;
using namespace testing;
using Clock = std::chrono::steady_clock;

constexpr const char* kToken = "00112233445566778899aabbccddeeff";

/// A server with short request and write timeouts and a web folder holding a big file.
class NetFault : public ::testing::Test {
 protected:
  void SetUp() override {
    web_ = fs::temp_directory_path() / ("teleop_net_fault_" + std::to_string(::getpid()));
    fs::remove_all(web_);
    fs::create_directories(web_);
    std::ofstream(web_ / "index.html") << "<html>page</html>";
    std::ofstream(web_ / "big.bin", std::ios::binary) << std::string(kBigFile, 'b');
    ServerOptions options = WithToken(kToken);
    options.web_dir = web_;
    options.request_timeout = std::chrono::milliseconds(600);
    options.write_timeout = std::chrono::milliseconds(400);
    served_ = std::make_unique<FakeServed>(options);
    hub_ = &served_->hub();
    controller_ = &served_->controller();
  }
  void TearDown() override {
    served_.reset();
    fs::remove_all(web_);
  }
  unsigned short port() const { return served_->port(); }
  const Metrics& metrics() const { return served_->server().context()->metrics; }
  bool Healthy() { return Request(port(), http::verb::get, "/healthz").status == 200; }
  /// A raw TCP connection to the server, optionally with a small receive buffer.
  tcp::socket Connect(asio::io_context& io, int receive_buffer = 0) {
    tcp::socket socket(io);
    socket.open(tcp::v4());
    if (receive_buffer > 0)
      socket.set_option(asio::socket_base::receive_buffer_size(receive_buffer));
    socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port()));
    return socket;
  }

  static constexpr size_t kBigFile = 8 * 1024 * 1024;
  fs::path web_;
  std::unique_ptr<FakeServed> served_;
  Hub* hub_ = nullptr;
  FakeController* controller_ = nullptr;
};

/// Closes `socket` with a reset (SO_LINGER 0), as a crashing client would.
void Reset(tcp::socket& socket) {
  beast::error_code ec;
  socket.set_option(asio::socket_base::linger(true, 0), ec);
  socket.close(ec);
}

TEST(WsFrameScanner, RewritesTextOpcodesAcrossSplitHeaders) {
  // Client frames (masked): text "hi" unfragmented; binary start (len 126 -> 16-bit
  // length 300) + ping + continuation; text with 64-bit length 3.
  std::vector<unsigned char> bytes = {0x81, 0x82, 1, 2, 3, 4, 'h', 'i'};
  const std::vector<unsigned char> binary_head = {0x02, 0xFE, 0x01, 0x2C, 9, 9, 9, 9};
  bytes.insert(bytes.end(), binary_head.begin(), binary_head.end());
  bytes.insert(bytes.end(), 300, 0x81);  // payload bytes that look like text headers
  const std::vector<unsigned char> ping = {0x89, 0x80, 1, 1, 1, 1};
  bytes.insert(bytes.end(), ping.begin(), ping.end());
  const std::vector<unsigned char> continuation = {0x80, 0x81, 0, 0, 0, 0, 'x'};
  bytes.insert(bytes.end(), continuation.begin(), continuation.end());
  const std::vector<unsigned char> long_text = {0x81, 0xFF, 0, 0, 0, 0,   0,   0,  0,
                                                3,    5,    5, 5, 5, 'a', 'b', 'c'};
  bytes.insert(bytes.end(), long_text.begin(), long_text.end());
  for (const size_t step : {size_t{1}, size_t{3}, bytes.size()}) {
    std::vector<unsigned char> copy = bytes;
    WsFrameScanner scanner;
    for (size_t at = 0; at < copy.size(); at += step)
      scanner.Scan(copy.data() + at, std::min(step, copy.size() - at));
    EXPECT_EQ(copy[0], 0x82) << step;              // text -> binary, FIN kept
    EXPECT_EQ(copy[8], 0x02) << step;              // binary untouched
    EXPECT_EQ(copy[16], 0x81) << step;             // payload untouched
    EXPECT_EQ(copy[16 + 300], 0x89) << step;       // ping untouched
    EXPECT_EQ(copy[16 + 300 + 6], 0x80) << step;   // continuation untouched
    EXPECT_EQ(copy[16 + 300 + 13], 0x82) << step;  // second text -> binary
    EXPECT_TRUE(scanner.PopWasText()) << step;
    EXPECT_FALSE(scanner.PopWasText()) << step;
    EXPECT_TRUE(scanner.PopWasText()) << step;
  }
}

TEST(NetJson, Utf8AndNestingChecks) {
  EXPECT_TRUE(IsValidUtf8("plain {\"a\":1} \xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80"));
  EXPECT_FALSE(IsValidUtf8("\xFF"));
  EXPECT_FALSE(IsValidUtf8("\xC0\xAF"));          // overlong '/'
  EXPECT_FALSE(IsValidUtf8("\xED\xA0\x80"));      // surrogate
  EXPECT_FALSE(IsValidUtf8("\xF4\x90\x80\x80"));  // > U+10FFFF
  EXPECT_FALSE(IsValidUtf8("\xE2\x82"));          // truncated
  EXPECT_EQ(JsonNestingDepth("{}"), 1u);
  EXPECT_EQ(JsonNestingDepth(R"({"a":[[1],{"b":"[[[["}]})"), 3u);
  EXPECT_EQ(JsonNestingDepth(R"("\"[[[")"), 0u);
  EXPECT_EQ(JsonNestingDepth(std::string(100000, '[')), 100000u);
}

TEST_F(NetFault, InvalidUtf8TextGetsAJsonErrorAndTheConnectionStays) {
  WsClient client(port(), "/ws");
  ASSERT_TRUE(client.ReadOp("hello"));
  const std::vector<std::string> bad = {std::string("\xFF\xFE{}", 4), "{\"op\":\"\xC0\xAF\"}",
                                        "\xED\xA0\x80",
                                        "{\"op\":\"subscribe\",\"topic\":\"\xE2\x82\"}"};
  for (const auto& text : bad) {
    client.Send(text);
    const auto error = client.ReadOp("status");
    ASSERT_TRUE(error) << "connection lost after invalid UTF-8";
    EXPECT_EQ((*error)["error"]["code"], "bad_utf8");
  }
  // Valid UTF-8 still works, also split across fragments in the middle of a character.
  client.Send("{\"op\":\"subscribe\",\"topic\":\"/status\",\"id\":\"\xE2\x82\xAC\"}");
  const auto ack = client.ReadOp("subscribed");
  ASSERT_TRUE(ack);
  EXPECT_EQ((*ack)["id"], "\xE2\x82\xAC");
  EXPECT_TRUE(client.open());
  EXPECT_EQ(hub_->ClientCount(), 1u);
}

TEST_F(NetFault, HugeNestingIsRefusedBeforeParsing) {
  WsClient client(port(), std::string("/ws?token=") + kToken);
  ASSERT_TRUE(client.ReadOp("hello"));
  const std::vector<std::string> deep = {
      std::string(60000, '['),
      R"({"op":"call_service","service":"estop","id":1,"args":{"a":)" + std::string(30000, '[') +
          std::string(30000, ']') + "}}",
      R"({"op":"nope","id":)" + std::string(65, '[') + std::string(65, ']') + "}",
  };
  for (const auto& text : deep) {
    client.Send(text);
    const auto error = client.ReadOp("status");
    ASSERT_TRUE(error) << text.substr(0, 40);
    EXPECT_EQ((*error)["error"]["code"], "too_deep");
  }
  // 60 levels are fine: the id comes back (an unknown op).
  const std::string ok_id = std::string(60, '[') + std::string(60, ']');
  client.Send(R"({"op":"nope","id":)" + ok_id + "}");
  const auto unknown = client.ReadOp("status");
  ASSERT_TRUE(unknown);
  EXPECT_EQ((*unknown)["error"]["code"], "unknown_op");
  EXPECT_FALSE(controller_->estop());
  // REST bodies too.
  const std::map<std::string, std::string> headers = {
      {"Authorization", std::string("Bearer ") + kToken}, {"Content-Type", "application/json"}};
  const auto rest =
      Request(port(), http::verb::put, "/api/v1/config", std::string(100000, '['), headers);
  EXPECT_EQ(rest.status, 400);
  EXPECT_EQ(rest.Json()["error"]["code"], "too_deep");
  EXPECT_TRUE(controller_->Calls().empty());
}

TEST_F(NetFault, OversizedMessagesAreRefusedAndTheConnectionStays) {
  WsClient client(port(), "/ws");
  ASSERT_TRUE(client.ReadOp("hello"));
  client.Send(std::string(1024 * 1024, 'x'));  // one 1 MiB frame
  auto error = client.ReadOp("status");
  ASSERT_TRUE(error);
  EXPECT_EQ((*error)["error"]["code"], "too_large");
  client.Send(std::string(300 * 1024, '\xFF'), true);  // oversized binary
  error = client.ReadOp("status");
  ASSERT_TRUE(error);
  EXPECT_EQ((*error)["error"]["code"], "too_large");
  // Past Beast's own limits too: 70 MiB is discarded as it arrives, not closed with 1009.
  client.Send(std::string(70 * 1024 * 1024, 'y'));
  error = client.ReadOp("status");
  ASSERT_TRUE(error);
  EXPECT_EQ((*error)["error"]["code"], "too_large");
  client.SendJson({{"op", "subscribe"}, {"topic", "/status"}, {"id", 7}});
  EXPECT_TRUE(client.ReadOp("subscribed", 7));
}

TEST_F(NetFault, SlowlorisRequestIsCutAtTheRequestTimeout) {
  asio::io_context io;
  tcp::socket socket = Connect(io);
  const std::string request =
      "GET /index.html HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: aaaaaaaaaaaaaaaaaaaa\r\n\r\n";
  // One byte every 100 ms (the trickle is what is tested, hence the sleep): the whole
  // request would take ~7 s, the deadline is 0.6 s.
  beast::error_code ec;
  size_t sent = 0;
  for (; sent < request.size() && !ec; ++sent) {
    asio::write(socket, asio::buffer(&request[sent], 1), ec);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (socket.available(ec) > 0 || ec) break;  // the server answered or closed
    pollfd one{socket.native_handle(), POLLIN, 0};
    if (::poll(&one, 1, 0) > 0) break;  // readable: EOF (closed) or data
    EXPECT_TRUE(Healthy());             // others are served meanwhile
  }
  EXPECT_LT(sent, request.size()) << "the server waited for the whole trickled request";
  std::array<char, 256> reply{};
  const size_t got = socket.read_some(asio::buffer(reply), ec);
  EXPECT_TRUE(ec == asio::error::eof || ec == asio::error::connection_reset)
      << ec.message() << " " << got;
  EXPECT_TRUE(Healthy());
}

TEST_F(NetFault, NeverReadingWebSocketIsClosedAtTheWriteTimeoutOthersKeepTheirRate) {
  WsClient stuck(port(), "/ws", "", 4096);
  ASSERT_EQ(stuck.handshake_status, 101);
  stuck.SendJson({{"op", "subscribe"}, {"topic", "/camera/left"}});
  WsClient reader(port(), "/ws");
  ASSERT_TRUE(reader.ReadOp("hello"));
  ASSERT_TRUE(reader.Subscribe({"/hand/joint_states"}));
  ASSERT_TRUE(
      WaitFor([&] { return hub_->ClientCount() == 2 && hub_->HasSubscribers("/camera/left"); }));
  std::atomic<bool> run{true};
  std::atomic<int> published{0};
  std::thread publisher([&] {
    const std::string jpeg(256 * 1024, 'j');
    for (int frame = 0; run; ++frame) {
      hub_->Publish("/hand/joint_states", {{"frame", frame}}, frame);
      if (frame % 3 == 0) hub_->PublishImage("left", jpeg, frame);
      published = frame + 1;
      std::this_thread::sleep_for(std::chrono::milliseconds(16));  // the pipeline's ~60 Hz
    }
  });
  // Reads until the stuck client was closed and 120 frames went out (20 s at most, should
  // the write timeout never fire).
  int received = 0;
  const auto give_up = Clock::now() + std::chrono::seconds(20);
  while (reader.open() && Clock::now() < give_up &&
         (published < 120 || hub_->Stats()["write_timeouts"].get<int>() < 1)) {
    if (reader.ReadUntil(
            [](const nlohmann::json& m) { return m.value("topic", "") == "/hand/joint_states"; },
            std::chrono::seconds(3))) {
      ++received;
    }
  }
  run = false;
  publisher.join();
  EXPECT_GE(hub_->Stats()["write_timeouts"].get<int>(), 1);
  EXPECT_TRUE(WaitFor([&] { return hub_->ClientCount() == 1; })) << hub_->ClientCount();
  // The reader was never held up for long: it got most of what was published meanwhile.
  EXPECT_GT(received, published.load() / 2) << published.load();
  EXPECT_TRUE(reader.open());
  const auto metrics_text = Request(port(), http::verb::get, "/metrics").body;
  EXPECT_NE(metrics_text.find("teleop_ws_write_timeouts_total 1"), std::string::npos);
}

TEST_F(NetFault, NeverReadingHttpClientIsClosedAtTheWriteTimeout) {
  asio::io_context io;
  tcp::socket socket = Connect(io, 4096);
  asio::write(socket,
              asio::buffer(std::string("GET /big.bin HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")));
  // Open, then closed at the write timeout (0.4 s) while the client reads nothing.
  ASSERT_TRUE(WaitFor([&] { return metrics().http_connections_open() == 1; }));
  EXPECT_TRUE(WaitFor([&] { return metrics().http_connections_open() == 0; }))
      << metrics().http_connections_open();
  size_t total = 0;
  beast::error_code ec;
  std::vector<char> chunk(64 * 1024);
  while (!ec) total += socket.read_some(asio::buffer(chunk), ec);
  EXPECT_LT(total, kBigFile);  // cut off, not delivered in full to a stalled reader
  EXPECT_TRUE(Healthy());
}

TEST_F(NetFault, ClientsVanishingMidWriteLeaveNothingBehind) {
  WsClient reference(port(), "/ws");
  ASSERT_TRUE(reference.ReadOp("hello"));
  ASSERT_TRUE(reference.Subscribe({"/hand/joint_states"}));
  asio::io_context io;
  std::vector<std::unique_ptr<websocket::stream<tcp::socket>>> leavers;
  for (int i = 0; i < 30; ++i) {
    leavers.push_back(std::make_unique<websocket::stream<tcp::socket>>(Connect(io, 4096)));
    leavers.back()->handshake("127.0.0.1", "/ws");
    leavers.back()->write(
        asio::buffer(std::string(R"({"op":"subscribe","topic":"/camera/left"})")));
  }
  ASSERT_TRUE(WaitFor([&] { return hub_->ClientCount() == 31; }));
  std::vector<tcp::socket> downloads;
  for (int i = 0; i < 10; ++i) {
    downloads.push_back(Connect(io, 4096));
    asio::write(downloads.back(),
                asio::buffer(std::string("GET /big.bin HTTP/1.1\r\nHost: x\r\n\r\n")));
  }
  const std::string jpeg(512 * 1024, 'j');
  for (int frame = 0; frame < 10; ++frame) {
    hub_->PublishImage("left", jpeg, frame);
    hub_->Publish("/hand/joint_states", {{"frame", frame}}, frame);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // frames, not a burst
    if (frame == 5) {
      for (auto& leaver : leavers) Reset(leaver->next_layer());
      for (auto& download : downloads) Reset(download);
    }
  }
  EXPECT_TRUE(WaitFor([&] {
    return hub_->ClientCount() == 1 && metrics().ws_sessions_open() == 1;
  })) << hub_->ClientCount()
      << " " << metrics().ws_sessions_open();
  EXPECT_TRUE(WaitFor([&] { return metrics().http_connections_open() == 0; }));
  hub_->Publish("/hand/joint_states", {{"frame", "last"}}, 99);
  EXPECT_TRUE(reference.ReadUntil([](const nlohmann::json& m) {
    return m.contains("msg") && m["msg"].contains("frame") && m["msg"]["frame"] == "last";
  }));
  EXPECT_TRUE(Healthy());
}

TEST_F(NetFault, AThousandConnectDisconnectCyclesOverHttpAndWebSocket) {
  WsClient reference(port(), "/ws");
  ASSERT_TRUE(reference.ReadOp("hello"));
  ASSERT_TRUE(reference.Subscribe({"/status"}));
  asio::io_context io;
  for (int i = 0; i < 1000; ++i) {
    tcp::socket socket = Connect(io);
    if (i % 3 == 1)
      asio::write(socket, asio::buffer(std::string("GET /index.html HTTP/1.1\r\nHost: x\r\n\r\n")));
    if (i % 3 == 2)
      asio::write(socket, asio::buffer(std::string("GET /index.ht")));  // half a request
    if (i % 2 == 0) Reset(socket);
  }
  for (int i = 0; i < 1000; ++i) {
    websocket::stream<tcp::socket> ws(Connect(io));
    ws.handshake("127.0.0.1", "/ws");
    if (i % 2 == 0) {
      Reset(ws.next_layer());
    } else {
      ws.close(websocket::close_code::normal);
    }
  }
  EXPECT_TRUE(WaitFor([&] { return metrics().http_connections_open() == 0; }))
      << metrics().http_connections_open();
  EXPECT_TRUE(WaitFor([&] {
    return metrics().ws_sessions_open() == 1 && hub_->ClientCount() == 1;
  })) << metrics().ws_sessions_open();
  hub_->Publish("/status", {{"after", "churn"}}, 1);
  EXPECT_TRUE(reference.ReadUntil(
      [](const nlohmann::json& m) { return m.value("topic", "") == "/status"; }));
  EXPECT_TRUE(Healthy());
}

TEST(NetSecurity, DefaultBindIsLoopback) {
  EXPECT_EQ(ServerOptions{}.bind, "127.0.0.1");
  FakeController controller;
  ServerOptions options;
  options.port = 0;
  HttpServer server(options, controller, std::make_shared<Hub>());
  server.Start();
  EXPECT_EQ(server.address(), "127.0.0.1");
}

TEST_F(NetFault, LongRequestLineIs431AndNothingIsCalled) {
  const std::string target = "/api/v1/state?" + std::string(40 * 1024, 'q');
  EXPECT_EQ(RawStatus(port(), "GET " + target + " HTTP/1.1\r\nHost: x\r\n\r\n"), 431);
  std::string many_headers;
  for (int i = 0; i < 2000; ++i) many_headers += "X-H" + std::to_string(i) + ": v\r\n";
  EXPECT_EQ(RawStatus(port(), "GET /api/v1/state HTTP/1.1\r\nHost: x\r\n" + many_headers + "\r\n"),
            431);
  EXPECT_TRUE(controller_->Calls().empty());
  EXPECT_TRUE(Healthy());
}

}  // namespace
}  // namespace teleop::server::net
