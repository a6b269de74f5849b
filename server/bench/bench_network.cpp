#include "server/bench/bench_network.h"

#include <algorithm>
#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "common/data_paths.h"
#include "common/steady_clock.h"
#include "server/bench/bench.h"
#include "server/net/http_server.h"

namespace teleop::server::bench {

namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

/// Answers nothing: the benchmark measures the network side only.
class NullController : public Controller {
 public:
  ServiceResult Call(const std::string& name, const nlohmann::json&) override {
    return ServiceResult::Error(404, "unknown_service", "no service '" + name + "'");
  }
  std::string RobotUrdfPath() const override { return common::DefaultUrdfPath(); }
};

/// An observer reading asynchronously; records publish -> receive latency of joint states.
struct Observer {
  explicit Observer(asio::io_context& io) : ws(io) {}
  void ReadLoop() {
    ws.async_read(buffer, [this](beast::error_code ec, size_t) {
      if (ec) return;
      const int64_t now = common::SteadyNowNs();
      const std::string_view text(static_cast<const char*>(buffer.data().data()), buffer.size());
      constexpr std::string_view kKey = "\"publish_ns\":";
      const size_t at = text.find(kKey);
      if (at != std::string_view::npos && recording->load()) {
        const int64_t published = std::strtoll(text.data() + at + kKey.size(), nullptr, 10);
        latencies_ms.push_back(static_cast<double>(now - published) * 1e-6);
      }
      buffer.consume(buffer.size());
      ReadLoop();
    });
  }
  websocket::stream<tcp::socket> ws;
  beast::flat_buffer buffer;
  std::vector<double> latencies_ms;
  const std::atomic<bool>* recording = nullptr;
};

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t index = std::min(values.size() - 1,
                                static_cast<size_t>(fraction * static_cast<double>(values.size())));
  return values[index];
}

void Connect(websocket::stream<tcp::socket>& ws, unsigned short port, int receive_buffer = 0) {
  ws.next_layer().open(tcp::v4());
  if (receive_buffer > 0)
    ws.next_layer().set_option(asio::socket_base::receive_buffer_size(receive_buffer));
  ws.next_layer().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  ws.handshake("127.0.0.1:" + std::to_string(port), "/ws");
  // What a page observer subscribes to (a client receives only what it subscribed to).
  for (const char* topic : {"/hand/joint_states", "/vision/markers", "/status", "/scene", "/stats"})
    ws.write(asio::buffer(std::string(R"({"op":"subscribe","topic":")") + topic + "\"}"));
}

/// The server's own probe (ServerOptions::on_written): for each joint state, the time from
/// the hub to its write out onto a client's socket, while `on`.
class WriteProbe {
 public:
  void Record(const std::string& topic, int64_t published_ns) {
    if (!on.load(std::memory_order_relaxed) || topic != "/hand/joint_states") return;
    const int64_t latency = common::SteadyNowNs() - published_ns;
    std::lock_guard lock(mutex_);
    written_.Add(latency);
  }
  LatencyHistogram Take() {
    std::lock_guard lock(mutex_);
    return std::exchange(written_, {});
  }
  std::atomic<bool> on{false};

 private:
  std::mutex mutex_;
  LatencyHistogram written_;
};

/// One run: `observers` readers (+ a never-reading client if `slow`), 60 Hz for
/// `seconds`; the readers run in this process or (`child`) in a client process.
nlohmann::json RunOnce(int observers, bool slow, double seconds, bool child, bool direct_send) {
  NullController controller;
  WriteProbe probe;  // outlives the server, which calls it
  auto hub = std::make_shared<net::Hub>();
  net::ServerOptions options;
  options.port = 0;
  options.token = "bench";
  options.ws_direct_send = direct_send;
  options.on_written = [&probe](const std::string& topic, int64_t published_ns) {
    probe.Record(topic, published_ns);
  };
  net::HttpServer server(options, controller, hub);
  server.Start();

  asio::io_context io;
  std::atomic<bool> recording{false};
  std::vector<std::unique_ptr<Observer>> clients;
  std::unique_ptr<BenchClientProcess> process;
  if (child) {
    process = std::make_unique<BenchClientProcess>(server.port(), observers);
  } else {
    for (int i = 0; i < observers; ++i) {
      clients.push_back(std::make_unique<Observer>(io));
      clients.back()->recording = &recording;
      Connect(clients.back()->ws, server.port());
    }
  }
  asio::io_context slow_io;
  websocket::stream<tcp::socket> slow_ws(slow_io);
  if (slow) {
    Connect(slow_ws, server.port(), 4096);
    slow_ws.write(asio::buffer(std::string(R"({"op":"subscribe","topic":"/camera/left"})")));
  }
  const size_t expected = static_cast<size_t>(observers + (slow ? 1 : 0));
  for (int i = 0; i < 1000 && hub->ClientCount() < expected; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  for (auto& client : clients) client->ReadLoop();
  std::thread reader([&io] { io.run(); });

  // A synthetic publisher at 60 Hz: joint states, status, scene; a 40 KB "JPEG" at 10 Hz.
  const std::string jpeg(40 * 1024, '\x55');
  const int frames = static_cast<int>(seconds * 60.0);
  const int warmup = 20;
  size_t max_queue = 0;
  // How late the publisher wakes for each frame: the machine's own scheduling delay under
  // this load, which no write path can beat (a floor under the p99 figures).
  LatencyHistogram wake_late;
  auto next = Clock::now();
  for (int frame = 0; frame < warmup + frames; ++frame) {
    recording = frame >= warmup;
    probe.on = frame >= warmup;
    const int64_t stamp = common::SteadyNowNs();
    nlohmann::json joints = BenchJointStates(frame);
    if (frame < warmup) joints.erase("publish_ns");
    {
      const net::Hub::FrameBatch batch(*hub);  // as app::TeleopSystem publishes a frame
      hub->Publish("/hand/joint_states", joints, stamp);
      hub->Publish("/status", {{"frame", frame}, {"estop", false}}, stamp);
      hub->Publish("/scene", {{"button", {{"pressed", false}}}}, stamp);
    }
    if (frame % 6 == 0) hub->PublishImage("left", jpeg, stamp);
    if (frame % 30 == 0) max_queue = std::max(max_queue, hub->Stats()["max_queue"].get<size_t>());
    next += std::chrono::microseconds(16667);
    std::this_thread::sleep_until(next);
    if (frame >= warmup)
      wake_late.Add(
          std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - next).count());
  }
  probe.on = false;
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  recording = false;
  hub->Publish("/scene", {{"bench_end", true}}, common::SteadyNowNs());
  nlohmann::json remote;
  if (process) remote = process->Finish();
  const nlohmann::json stats = hub->Stats();
  uint64_t slow_drops = 0;
  for (const auto& one : stats["per_client"]) {
    for (const auto& topic : one["subscribed"]) {
      if (topic == "/camera/left") slow_drops = one["drops"].get<uint64_t>();
    }
  }
  io.stop();
  reader.join();
  server.Stop();

  const LatencyHistogram written = probe.Take();
  nlohmann::json out = {{"frames", frames},
                        {"slow_drops", slow_drops},
                        {"max_queue", max_queue},
                        {"total_drops", stats["drops"]},
                        {"write_p50", written.QuantileMs(0.5)},
                        {"write_p99", written.QuantileMs(0.99)},
                        {"wake_late_p50", wake_late.QuantileMs(0.5)},
                        {"wake_late_p99", wake_late.QuantileMs(0.99)}};
  if (process) {
    out["p50"] = remote.value("p50_ms", 0.0);
    out["p99"] = remote.value("p99_ms", 0.0);
    out["arrival_p50"] = remote.value("arrival_p50_ms", 0.0);
    out["arrival_p99"] = remote.value("arrival_p99_ms", 0.0);
    out["min_received"] = remote.value("min_received", 0);
    return out;
  }
  std::vector<double> all;
  size_t received_min = SIZE_MAX;
  for (const auto& client : clients) {
    all.insert(all.end(), client->latencies_ms.begin(), client->latencies_ms.end());
    received_min = std::min(received_min, client->latencies_ms.size());
  }
  out["p50"] = Percentile(all, 0.50);
  out["p99"] = Percentile(all, 0.99);
  out["min_received"] = received_min;
  return out;
}

}  // namespace

nlohmann::json BenchNetwork() { return BenchNetwork(net::ServerOptions{}.ws_direct_send); }

nlohmann::json BenchNetwork(bool ws_direct_send) {
  nlohmann::json out;
  out["ws_write_path"] = ws_direct_send ? "direct" : "beast";
  for (const int observers : {1, 100, 200}) {
    const bool slow = observers == 200;
    const std::string suffix = "_observers_" + std::to_string(observers);
    for (const bool child : {true, false}) {
      std::cerr << "bench: network, " << observers << " observers"
                << (slow ? " + 1 never-reading client" : "") << " at 60 Hz, clients in "
                << (child ? "a separate process" : "this process") << "...\n";
      const std::string where = child ? "" : "_clients_in_process";
      try {
        const nlohmann::json run = RunOnce(observers, slow, 10.0, child, ws_direct_send);
        out["ws_latency_ms_p50" + suffix + where] = run["p50"];
        out["ws_latency_ms_p99" + suffix + where] = run["p99"];
        if (child) {
          out["ws_arrival_latency_ms_p50" + suffix] = run["arrival_p50"];
          out["ws_arrival_latency_ms_p99" + suffix] = run["arrival_p99"];
        }
        out["ws_write_latency_ms_p50" + suffix + where] = run["write_p50"];
        out["ws_write_latency_ms_p99" + suffix + where] = run["write_p99"];
        out["ws_min_received_frames" + suffix + where] = run["min_received"];
        out["ws_publisher_wake_late_ms_p50" + suffix + where] = run["wake_late_p50"];
        out["ws_publisher_wake_late_ms_p99" + suffix + where] = run["wake_late_p99"];
        out["ws_published_frames" + suffix + where] = run["frames"];
        if (slow) {
          out["ws_never_reading_client_drops" + suffix + where] = run["slow_drops"];
          out["ws_max_client_queue" + suffix + where] = run["max_queue"];
        }
      } catch (const std::exception& e) {
        std::cerr << "bench: network with " << observers << " observers failed: " << e.what()
                  << "\n";
        out["ws_latency_ms_p50" + suffix + where] = nullptr;
        out["ws_latency_ms_p99" + suffix + where] = nullptr;
      }
    }
  }
  std::cerr << "bench: network, the loopback floor: 100 plain sockets at 60 Hz...\n";
  try {
    const nlohmann::json floor = RunLoopbackFloor(100, 600, 1500);
    out["loopback_floor_first_send_ms_p50_sockets_100"] = floor["first_p50"];
    out["loopback_floor_last_send_ms_p50_sockets_100"] = floor["last_p50"];
    out["loopback_floor_last_send_ms_p99_sockets_100"] = floor["last_p99"];
  } catch (const std::exception& e) {
    std::cerr << "bench: the loopback floor failed: " << e.what() << "\n";
  }
  return out;
}

}  // namespace teleop::server::bench
