// WsClient against a small Beast WebSocket server in the test: handshake with a subprotocol,
// frames both ways, reconnect after the server drops it, refusals.
#include "server/net/ws_client.h"

#include <gtest/gtest.h>

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/wait.h"

namespace teleop::server::net {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = boost::asio::ip::tcp;
using testing::WaitFor;

/// Accepts WebSocket connections one at a time on 127.0.0.1 (ephemeral port), greets each with
/// "welcome", records what arrives, and closes a connection after `close_after` messages.
class TestServer {
 public:
  TestServer(bool accept_subprotocol, int close_after)
      : accept_subprotocol_(accept_subprotocol), close_after_(close_after) {
    thread_ = std::thread([this] { Run(); });
  }
  ~TestServer() {
    stop_ = true;
    beast::error_code ignored;
    tcp::socket poke(io_);
    poke.connect({boost::asio::ip::address_v4::loopback(), port()}, ignored);  // ends accept()
    thread_.join();
  }
  unsigned short port() const { return acceptor_.local_endpoint().port(); }
  std::string Url() const { return "ws://127.0.0.1:" + std::to_string(port()) + "/robot"; }
  std::vector<std::pair<std::string, bool>> received() {
    std::lock_guard lock(mutex_);
    return received_;
  }
  std::string offered() {
    std::lock_guard lock(mutex_);
    return offered_;
  }
  std::string target() {
    std::lock_guard lock(mutex_);
    return target_;
  }
  int connections() const { return connections_.load(); }

 private:
  void Run() {
    while (!stop_) {
      beast::error_code ec;
      tcp::socket socket(io_);
      acceptor_.accept(socket, ec);
      if (ec || stop_) return;
      Serve(std::move(socket));
    }
  }
  void Serve(tcp::socket socket) {
    beast::error_code ec;
    beast::flat_buffer buffer;
    http::request<http::string_body> request;
    http::read(socket, buffer, request, ec);
    if (ec) return;
    const std::string offered(request[http::field::sec_websocket_protocol]);
    {
      std::lock_guard lock(mutex_);
      offered_ = offered;
      target_ = std::string(request.target());
    }
    websocket::stream<tcp::socket> ws(std::move(socket));
    ws.set_option(websocket::stream_base::decorator([&](websocket::response_type& response) {
      if (accept_subprotocol_ && !offered.empty())
        response.set(http::field::sec_websocket_protocol, offered);
    }));
    ws.accept(request, ec);
    if (ec) return;
    ++connections_;
    ws.text(true);
    ws.write(boost::asio::buffer(std::string("welcome")), ec);
    int count = 0;
    while (!ec && !stop_) {
      beast::flat_buffer message;
      ws.read(message, ec);
      if (ec) return;
      {
        std::lock_guard lock(mutex_);
        received_.emplace_back(beast::buffers_to_string(message.data()), ws.got_binary());
      }
      if (++count == close_after_) {
        ws.close(websocket::close_code::going_away, ec);
        return;
      }
    }
  }

  boost::asio::io_context io_;
  tcp::acceptor acceptor_{io_, {boost::asio::ip::address_v4::loopback(), 0}};
  const bool accept_subprotocol_;
  const int close_after_;
  std::atomic<bool> stop_{false};
  std::atomic<int> connections_{0};
  std::mutex mutex_;
  std::vector<std::pair<std::string, bool>> received_;
  std::string offered_, target_;
  std::thread thread_;
};

/// What a client's handlers saw.
struct Seen {
  std::atomic<int> opens{0}, closes{0};
  std::mutex mutex;
  std::vector<std::string> messages;
  WsLink::Handlers Handlers(WsLink** link) {
    return {[this, link] {
              ++opens;
              (*link)->SendText("hello " + std::to_string(opens.load()));
              (*link)->SendBinary(std::string("\x02\x00\x01", 3));
            },
            [this](const std::string& payload, bool) {
              std::lock_guard lock(mutex);
              messages.push_back(payload);
            },
            [this](const std::string&) { ++closes; }};
  }
};

const WsClientOptions kFast{std::chrono::milliseconds(20), std::chrono::milliseconds(100),
                            std::chrono::milliseconds(2000), 64};

TEST(WsUrl, ParsesHostPortAndPath) {
  const WsUrl a = ParseWsUrl("ws://127.0.0.1:8765/allegro/commands");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, "8765");
  EXPECT_EQ(a.target, "/allegro/commands");
  const WsUrl b = ParseWsUrl("ws://[::1]:9090");
  EXPECT_EQ(b.host, "::1");
  EXPECT_EQ(b.port, "9090");
  EXPECT_EQ(b.target, "/");
  EXPECT_EQ(ParseWsUrl("ws://robot").port, "80");
}

TEST(WsUrl, RefusesWhatItCannotConnectTo) {
  for (const char* bad :
       {"http://127.0.0.1:80/", "wss://127.0.0.1:443/", "ws://:9090/", "ws://host:0/",
        "ws://host:65536/", "ws://host:9x/", "ws://[::1/", "127.0.0.1:9090"}) {
    EXPECT_THROW(ParseWsUrl(bad), std::invalid_argument) << bad;
  }
}

TEST(WsClient, OffersTheSubprotocolAndCarriesFramesBothWays) {
  TestServer server(true, 0);
  Seen seen;
  WsLink* link = nullptr;
  WsClient client(server.Url(), "foxglove.websocket.v1", seen.Handlers(&link), kFast);
  link = &client;
  client.Start();
  ASSERT_TRUE(WaitFor([&] { return server.received().size() == 2; }));
  EXPECT_EQ(server.offered(), "foxglove.websocket.v1");
  EXPECT_EQ(server.target(), "/robot");
  const auto received = server.received();
  EXPECT_EQ(received[0], std::make_pair(std::string("hello 1"), false));
  EXPECT_EQ(received[1], std::make_pair(std::string("\x02\x00\x01", 3), true));
  ASSERT_TRUE(WaitFor([&] {
    std::lock_guard lock(seen.mutex);
    return seen.messages.size() == 1;
  }));
  EXPECT_EQ(seen.messages[0], "welcome");
  EXPECT_TRUE(client.connected());
  const auto stats = client.Stats();
  EXPECT_EQ(stats["connects"], 1);
  EXPECT_EQ(stats["sent"], 2);
  EXPECT_EQ(stats["url"], server.Url());
}

TEST(WsClient, ReconnectsAfterTheServerDropsTheConnection) {
  TestServer server(true, 2);  // closes each connection after the open handler's two frames
  Seen seen;
  WsLink* link = nullptr;
  WsClient client(server.Url(), "", seen.Handlers(&link), kFast);
  link = &client;
  client.Start();
  ASSERT_TRUE(WaitFor([&] { return server.received().size() >= 4; }));
  EXPECT_EQ(server.received()[2].first, "hello 2");  // the second connection's open handler
  EXPECT_GE(seen.closes.load(), 1);
  EXPECT_GE(client.Stats()["connects"].get<int>(), 2);
}

TEST(WsClient, AServerThatRefusesTheSubprotocolIsNeverConnected) {
  TestServer server(false, 0);
  Seen seen;
  WsLink* link = nullptr;
  WsClient client(server.Url(), "foxglove.websocket.v1", seen.Handlers(&link), kFast);
  link = &client;
  client.Start();
  ASSERT_TRUE(WaitFor([&] { return server.connections() >= 2; }));  // it retries
  EXPECT_EQ(seen.opens.load(), 0);
  EXPECT_NE(client.Stats()["last_error"].get<std::string>().find("subprotocol"), std::string::npos);
}

TEST(WsClient, FramesSentWhileDisconnectedAreDroppedAndCounted) {
  // Nothing listens on this port once the acceptor is gone.
  unsigned short port = 0;
  {
    boost::asio::io_context io;
    tcp::acceptor acceptor(io, {boost::asio::ip::address_v4::loopback(), 0});
    port = acceptor.local_endpoint().port();
  }
  WsClient client("ws://127.0.0.1:" + std::to_string(port) + "/", "", {}, kFast);
  client.Start();
  client.SendText("lost");
  ASSERT_TRUE(WaitFor([&] { return client.Stats()["dropped"] == 1; }));
  EXPECT_FALSE(client.connected());
  EXPECT_TRUE(WaitFor([&] { return !client.Stats()["last_error"].get<std::string>().empty(); }));
}

}  // namespace
}  // namespace teleop::server::net
