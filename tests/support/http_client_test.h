#pragma once

// Test helpers for the server suites: a fake Controller and small synchronous-looking
// Beast HTTP/WebSocket clients (async ops run with a timeout so a test never hangs).

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "server/api/controller.h"
#include "server/net/http_server.h"
#include "server/net/hub.h"
#include "tests/support/wait.h"

namespace teleop::server::testing {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

/// A Controller that records calls and keeps a little state, for the network tests.
class FakeController : public Controller {
 public:
  ServiceResult Call(const std::string& name, const nlohmann::json& args) override {
    std::lock_guard lock(mutex_);
    calls_.push_back(name);
    last_args_[name] = args;
    if (name == "state.get") return ServiceResult::Ok({{"estop", estop_}, {"clutch", clutch_}});
    if (name == "estop") {
      estop_ = true;
      return ServiceResult::Ok({{"estop", true}});
    }
    if (name == "resume") {
      estop_ = false;
      return ServiceResult::Ok({{"estop", false}});
    }
    if (name == "clutch") {
      if (!args.contains("engaged") || !args["engaged"].is_boolean()) {
        return ServiceResult::Error(400, "bad_request", "'engaged' must be a boolean");
      }
      clutch_ = args["engaged"].get<bool>();
      return ServiceResult::Ok({{"engaged", clutch_}});
    }
    static const std::vector<std::string> kOther = {"config.get",
                                                    "config.put",
                                                    "mapping.get",
                                                    "mapping.put",
                                                    "init",
                                                    "calibration.get",
                                                    "calibration.put",
                                                    "calibration.capture",
                                                    "calibration.solve",
                                                    "calibration.save",
                                                    "record.start",
                                                    "record.stop",
                                                    "config.save",
                                                    "source.get",
                                                    "source.put",
                                                    "stats.get"};
    for (const auto& other : kOther) {
      if (name == other) return ServiceResult::Ok({{"service", name}, {"args", args}});
    }
    return ServiceResult::Error(404, "unknown_service", "no service '" + name + "'");
  }
  std::string RobotUrdfPath() const override { return urdf_path; }

  /// Services called so far, in order (stats.get excluded).
  std::vector<std::string> Calls() const {
    std::lock_guard lock(mutex_);
    std::vector<std::string> out;
    for (const auto& call : calls_)
      if (call != "stats.get") out.push_back(call);
    return out;
  }
  bool estop() const {
    std::lock_guard lock(mutex_);
    return estop_;
  }
  nlohmann::json LastArgs(const std::string& name) const {
    std::lock_guard lock(mutex_);
    const auto it = last_args_.find(name);
    return it == last_args_.end() ? nlohmann::json() : it->second;
  }

  std::string urdf_path;

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> calls_;
  std::map<std::string, nlohmann::json> last_args_;
  bool estop_ = false;
  bool clutch_ = false;
};

/// A FakeController behind the real HTTP server on an ephemeral loopback port: the server
/// of the network suites. `options` are the test's, with the port replaced by 0.
class FakeServed {
 public:
  explicit FakeServed(net::ServerOptions options) : hub_(std::make_shared<net::Hub>()) {
    options.port = 0;
    server_ = std::make_unique<net::HttpServer>(options, controller_, hub_);
    server_->Start();
  }
  FakeServed(const FakeServed&) = delete;
  FakeServed& operator=(const FakeServed&) = delete;

  /// Waits (up to 5 s) until exactly `count` WebSocket sessions are in the hub.
  bool WaitClients(size_t count) const {
    return WaitFor([&] { return hub_->ClientCount() == count; });
  }
  /// Waits (up to 5 s) until exactly `count` sessions are subscribed to `topic` (a client's
  /// subscribe is read after the hub counts it: a frame published between is not its).
  bool WaitSubscribed(const std::string& topic, size_t count) const {
    return WaitFor([&] {
      size_t subscribed = 0;
      const nlohmann::json stats = hub_->Stats();
      for (const auto& client : stats["per_client"])
        for (const auto& name : client["subscribed"]) subscribed += name == topic ? 1 : 0;
      return subscribed == count;
    });
  }
  unsigned short port() const { return server_->port(); }
  FakeController& controller() { return controller_; }
  net::Hub& hub() { return *hub_; }
  net::HttpServer& server() { return *server_; }

 private:
  FakeController controller_;
  std::shared_ptr<net::Hub> hub_;
  std::unique_ptr<net::HttpServer> server_;  // declared last: stops first
};

/// ServerOptions with `token` for control (and everything else the defaults).
inline net::ServerOptions WithToken(std::string token) {
  net::ServerOptions options;
  options.token = std::move(token);
  return options;
}

/// One HTTP reply as seen by the test.
struct Reply {
  int status = 0;
  std::string body;
  mutable std::map<std::string, std::string> headers;
  nlohmann::json Json() const { return nlohmann::json::parse(body, nullptr, false); }
};

/// Sends one HTTP/1.1 request to 127.0.0.1:port and reads the reply.
inline Reply Request(unsigned short port, http::verb method, const std::string& target,
                     const std::string& body = "",
                     const std::map<std::string, std::string>& headers = {}) {
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  http::request<http::string_body> request{method, target, 11};
  request.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  for (const auto& [key, value] : headers) request.set(key, value);
  request.body() = body;
  request.prepare_payload();
  beast::error_code ec;
  http::write(stream, request, ec);
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(64 * 1024 * 1024);
  if (method == http::verb::head) parser.skip(true);
  stream.expires_after(std::chrono::seconds(10));
  http::read(stream, buffer, parser, ec);
  Reply reply;
  if (ec) return reply;
  const auto& response = parser.get();
  reply.status = response.result_int();
  reply.body = response.body();
  for (const auto& field : response)
    reply.headers[std::string(field.name_string())] = std::string(field.value());
  return reply;
}

/// Sends raw bytes and returns the status code of the reply (0 if none).
inline int RawStatus(unsigned short port, const std::string& raw) {
  asio::io_context io;
  tcp::socket socket(io);
  socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  beast::error_code ec;
  asio::write(socket, asio::buffer(raw), ec);
  beast::flat_buffer buffer;
  http::response<http::string_body> response;
  http::read(socket, buffer, response, ec);
  return ec ? 0 : response.result_int();
}

/// A WebSocket test client whose reads give up after a timeout.
class WsClient {
 public:
  /// Connects to ws://127.0.0.1:port/target; `origin` is sent if not empty. After
  /// construction `handshake_status` is 101 on success or the HTTP refusal status.
  WsClient(unsigned short port, const std::string& target, const std::string& origin = "",
           int receive_buffer_bytes = 0)
      : ws_(io_) {
    auto& socket = ws_.next_layer();
    socket.open(tcp::v4());
    if (receive_buffer_bytes > 0)
      socket.set_option(asio::socket_base::receive_buffer_size(receive_buffer_bytes));
    socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    ws_.set_option(websocket::stream_base::decorator([origin](websocket::request_type& request) {
      if (!origin.empty()) request.set(http::field::origin, origin);
    }));
    ws_.read_message_max(64 * 1024 * 1024);
    ws_.control_callback([this](websocket::frame_type kind, beast::string_view) {
      if (kind == websocket::frame_type::pong) ++pongs_;
    });
    websocket::response_type response;
    beast::error_code ec;
    ws_.handshake(response, "127.0.0.1:" + std::to_string(port), target, ec);
    handshake_status = response.result_int();
    if (!ec) handshake_status = 101;
  }

  /// Sends a text (or binary) message.
  void Send(const std::string& text, bool binary = false) {
    ws_.binary(binary);
    ws_.write(asio::buffer(text));
  }
  void SendJson(const nlohmann::json& message) { Send(message.dump()); }
  /// Sends a ping; its pong is counted by pongs() while reading.
  void Ping() { ws_.ping({}); }
  /// Pongs received so far.
  int pongs() const { return pongs_; }

  /// Reads one message; nullopt on timeout (then timed_out()) or close. `binary` tells its
  /// kind.
  std::optional<std::string> Read(std::chrono::milliseconds timeout = std::chrono::seconds(5),
                                  bool* binary = nullptr) {
    beast::flat_buffer buffer;
    bool done = false;
    beast::error_code result;
    ws_.async_read(buffer, [&](beast::error_code ec, size_t) {
      done = true;
      result = ec;
    });
    io_.restart();
    io_.run_for(timeout);
    if (!done) {
      ws_.next_layer().cancel();
      io_.restart();
      io_.run();
      open_ = false;
      timed_out_ = true;
      return std::nullopt;
    }
    if (result) {
      open_ = false;
      return std::nullopt;
    }
    if (binary) *binary = ws_.got_binary();
    return beast::buffers_to_string(buffer.data());
  }

  /// Reads messages until one satisfies `want` (JSON text) or the timeout passes.
  template <class Predicate>
  std::optional<nlohmann::json> ReadUntil(
      Predicate want, std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (open_ && std::chrono::steady_clock::now() < end) {
      bool binary = false;
      const auto text = Read(std::chrono::duration_cast<std::chrono::milliseconds>(
                                 end - std::chrono::steady_clock::now()),
                             &binary);
      if (!text) return std::nullopt;
      if (binary) continue;
      auto message = nlohmann::json::parse(*text, nullptr, false);
      if (!message.is_discarded() && want(message)) return message;
    }
    return std::nullopt;
  }

  /// Reads until a message with op == `op` (and, if given, id == `id`).
  std::optional<nlohmann::json> ReadOp(const std::string& op, const nlohmann::json& id = nullptr) {
    return ReadUntil([&](const nlohmann::json& m) {
      return m.value("op", "") == op && (id.is_null() || (m.contains("id") && m["id"] == id));
    });
  }

  /// Subscribes to each of `topics` (rosbridge subscribe) and reads up to each one's
  /// acknowledgement; false if one does not come.
  bool Subscribe(const std::vector<std::string>& topics) {
    for (const auto& topic : topics) {
      const std::string id = "subscribe:" + topic;
      SendJson({{"op", "subscribe"}, {"topic", topic}, {"id", id}});
      if (!ReadOp("subscribed", id)) return false;
    }
    return true;
  }

  bool open() const { return open_; }
  /// Whether a read gave up at its timeout (rather than ending with the connection).
  bool timed_out() const { return timed_out_; }
  int handshake_status = 0;

 private:
  asio::io_context io_;
  websocket::stream<tcp::socket> ws_;
  bool open_ = true;
  bool timed_out_ = false;
  int pongs_ = 0;
};

}  // namespace teleop::server::testing
