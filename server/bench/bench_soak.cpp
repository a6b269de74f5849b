#include <algorithm>
#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "common/data_paths.h"
#include "common/steady_clock.h"
#include "server/bench/bench_network.h"
#include "server/net/http_server.h"

namespace teleop::server::bench {

namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

constexpr const char* kToken = "soak-operator-token";

/// Answers state.get like a live system would; nothing else.
class SoakController : public Controller {
 public:
  ServiceResult Call(const std::string& name, const nlohmann::json&) override {
    if (name == "state.get") return ServiceResult::Ok({{"estop", false}, {"initialized", true}});
    return ServiceResult::Error(404, "unknown_service", "no service '" + name + "'");
  }
  std::string RobotUrdfPath() const override { return common::DefaultUrdfPath(); }
};

/// The operator: reads everything (joint-state latency) and calls state.get every
/// 100 ms (round trip), on its own thread.
class Operator {
 public:
  explicit Operator(unsigned short port) : ws_(io_), timer_(io_) {
    ws_.next_layer().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    ws_.handshake("127.0.0.1:" + std::to_string(port), std::string("/ws?token=") + kToken);
    ws_.write(asio::buffer(std::string(R"({"op":"subscribe","topic":"/hand/joint_states"})")));
    Read();
    Tick();
    thread_ = std::thread([this] { io_.run(); });
  }
  ~Operator() {
    io_.stop();
    if (thread_.joinable()) thread_.join();
  }
  /// Joint-state latency and service round trip histograms (after the thread stopped).
  nlohmann::json Figures() {
    io_.stop();
    if (thread_.joinable()) thread_.join();
    return {{"operator_latency_ms_p50", latency_.QuantileMs(0.5)},
            {"operator_latency_ms_p99", latency_.QuantileMs(0.99)},
            {"operator_service_rtt_ms_p50", rtt_.QuantileMs(0.5)},
            {"operator_service_rtt_ms_p99", rtt_.QuantileMs(0.99)},
            {"operator_service_calls", rtt_.count()}};
  }
  std::atomic<bool> recording{false};

 private:
  void Read() {
    ws_.async_read(buffer_, [this](beast::error_code ec, size_t) {
      if (ec) return;
      const int64_t now = common::SteadyNowNs();
      const auto message =
          nlohmann::json::parse(beast::buffers_to_string(buffer_.data()), nullptr, false);
      buffer_.consume(buffer_.size());
      if (message.is_object() && recording) {
        if (message.value("topic", "") == "/hand/joint_states" &&
            message["msg"].contains("publish_ns")) {
          latency_.Add(now - message["msg"]["publish_ns"].get<int64_t>());
        } else if (message.value("op", "") == "service_response" && message["id"].is_number()) {
          const auto it = sent_.find(message["id"].get<int64_t>());
          if (it != sent_.end()) rtt_.Add(now - it->second), sent_.erase(it);
        }
      }
      Read();
    });
  }
  void Tick() {
    timer_.expires_after(std::chrono::milliseconds(100));
    timer_.async_wait([this](beast::error_code ec) {
      if (ec) return;
      if (!writing_) {
        writing_ = true;
        const int64_t id = next_id_++;
        sent_[id] = common::SteadyNowNs();
        out_ = nlohmann::json{{"op", "call_service"}, {"service", "state.get"}, {"id", id}}.dump();
        ws_.async_write(asio::buffer(out_),
                        [this](beast::error_code, size_t) { writing_ = false; });
      }
      Tick();
    });
  }

  asio::io_context io_;
  websocket::stream<tcp::socket> ws_;
  asio::steady_timer timer_;
  beast::flat_buffer buffer_;
  std::string out_;
  bool writing_ = false;
  int64_t next_id_ = 1;
  std::map<int64_t, int64_t> sent_;
  LatencyHistogram latency_, rtt_;
  std::thread thread_;
};

/// A client with a tiny receive buffer that subscribes to the camera and never reads.
std::unique_ptr<websocket::stream<tcp::socket>> NeverReader(asio::io_context& io,
                                                            unsigned short port) {
  auto ws = std::make_unique<websocket::stream<tcp::socket>>(io);
  ws->next_layer().open(tcp::v4());
  ws->next_layer().set_option(asio::socket_base::receive_buffer_size(4096));
  ws->next_layer().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  ws->handshake("127.0.0.1:" + std::to_string(port), "/ws");
  ws->write(asio::buffer(std::string(R"({"op":"subscribe","topic":"/camera/left"})")));
  return ws;
}

void PublishFrame(net::Hub& hub, int64_t frame, const std::string& jpeg) {
  const int64_t stamp = common::SteadyNowNs();
  std::optional<net::Hub::FrameBatch> batch(std::in_place,
                                            hub);  // as app::TeleopSystem publishes a frame
  hub.Publish("/hand/joint_states", BenchJointStates(frame), stamp);
  nlohmann::json markers = nlohmann::json::array();
  for (int finger = 0; finger < 5; ++finger) {
    markers.push_back({{"finger", finger},
                       {"centroid", {640.5 + finger, 360.25}},
                       {"edges", 3 + finger},
                       {"outline", std::vector<double>(16, 1.5 * finger)}});
  }
  hub.Publish("/vision/markers", {{"left", markers}, {"right", markers}}, stamp);
  hub.Publish("/status", {{"frame", frame}, {"estop", false}, {"calibrated", true}}, stamp);
  hub.Publish("/scene", {{"button", {{"pressed", frame % 120 < 60}}}}, stamp);
  if (frame % 60 == 0) hub.Publish("/stats", {{"fps", 60}, {"clients", hub.ClientCount()}}, stamp);
  batch.reset();
  if (frame % 6 == 0) hub.PublishImage("left", jpeg, stamp);
}

}  // namespace

nlohmann::json RunSoak(double seconds, int observers) {
  SoakController controller;
  auto hub = std::make_shared<net::Hub>();
  net::ServerOptions options;
  options.port = 0;
  options.token = kToken;
  net::HttpServer server(options, controller, hub);
  server.Start();
  BenchClientProcess process(server.port(), observers);
  Operator op(server.port());
  asio::io_context idle_io;
  auto never_reader = NeverReader(idle_io, server.port());
  int never_readers = 1;

  const std::string jpeg(40 * 1024, '\x55');
  const auto frames = static_cast<int64_t>(seconds * 60.0);
  const int64_t warmup = std::min<int64_t>(600, frames / 10);  // RSS "start" after 10 s (or 10%)
  uint64_t rss_start = 0;
  const auto begin = Clock::now();
  auto next = begin;
  for (int64_t frame = 0; frame < frames; ++frame) {
    PublishFrame(*hub, frame, jpeg);
    if (frame == warmup) {
      rss_start = ResidentBytes();
      op.recording = true;
    }
    if (frame % 60 == 0 && !hub->HasSubscribers("/camera/left")) {  // the server cut it: replace it
      never_reader = NeverReader(idle_io, server.port());
      ++never_readers;
    }
    if (frame % 3600 == 0) {
      std::cerr << "soak: " << frame / 60 << " s, RSS " << ResidentBytes() / 1048576.0
                << " MB, clients " << hub->ClientCount() << ", drops " << hub->Stats()["drops"]
                << "\n";
    }
    next += std::chrono::microseconds(16667);
    std::this_thread::sleep_until(next);
  }
  const uint64_t rss_end = ResidentBytes();
  const nlohmann::json stats = hub->Stats();
  uint64_t fast_drops = 0;
  for (const auto& one : stats["per_client"]) {
    const auto& topics = one["subscribed"];
    if (std::find(topics.begin(), topics.end(), "/camera/left") == topics.end())
      fast_drops += one["drops"].get<uint64_t>();
  }
  hub->Publish("/scene", {{"bench_end", true}}, common::SteadyNowNs());
  const nlohmann::json remote = process.Finish();
  nlohmann::json out = op.Figures();
  server.Stop();
  out.update({{"soak_seconds", seconds},
              {"soak_observers", observers},
              {"published_frames", frames},
              {"wall_seconds", std::chrono::duration<double>(Clock::now() - begin).count()},
              {"server_rss_start_mb", rss_start / 1048576.0},
              {"server_rss_end_mb", rss_end / 1048576.0},
              {"server_rss_growth_percent",
               100.0 * (static_cast<double>(rss_end) - static_cast<double>(rss_start)) /
                   static_cast<double>(std::max<uint64_t>(rss_start, 1))},
              {"fast_client_drops_total", fast_drops},
              {"observer_gaps_total", remote.value("gaps", 0)},
              {"observer_min_received", remote.value("min_received", 0)},
              {"observer_latency_ms_p50", remote.value("p50_ms", 0.0)},
              {"observer_latency_ms_p99", remote.value("p99_ms", 0.0)},
              {"observer_errors", remote.value("errors", 0)},
              {"never_reading_clients", never_readers},
              {"write_timeouts", stats["write_timeouts"]}});
  return out;
}

}  // namespace teleop::server::bench
