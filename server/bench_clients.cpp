#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>

#include "server/bench_network.h"

namespace teleop::server {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

uint64_t ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  uint64_t size = 0, resident = 0;
  statm >> size >> resident;
  return resident * static_cast<uint64_t>(::sysconf(_SC_PAGESIZE));
}

void LatencyHistogram::Add(int64_t ns) {
  const size_t bin =
      static_cast<size_t>(std::clamp<int64_t>(ns / kBinNs, 0, static_cast<int64_t>(kBins)));
  ++bins_[bin];
  ++count_;
}

void LatencyHistogram::Merge(const LatencyHistogram& other) {
  for (size_t i = 0; i < bins_.size(); ++i) bins_[i] += other.bins_[i];
  count_ += other.count_;
}

double LatencyHistogram::QuantileMs(double fraction) const {
  if (count_ == 0) return 0.0;
  const auto want = static_cast<uint64_t>(fraction * static_cast<double>(count_));
  uint64_t seen = 0;
  for (size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i];
    if (seen > want) return static_cast<double>((static_cast<int64_t>(i) + 1) * kBinNs) * 1e-6;
  }
  return static_cast<double>(static_cast<int64_t>(kBins) * kBinNs) * 1e-6;
}

nlohmann::json BenchJointStates(int64_t seq) {
  const int64_t stamp = SteadyNowNs();
  return {{"header", {{"stamp", {{"sec", stamp / 1000000000}, {"nanosec", stamp % 1000000000}}}}},
          {"name", {"j0", "j1", "j2", "j3", "j4", "j5", "j6", "j7", "j8", "j9", "j10", "j11"}},
          {"position", std::vector<double>(12, 0.001 * static_cast<double>(seq % 1000))},
          {"seq", seq},
          {"publish_ns", stamp}};
}

namespace {

int64_t NumberAfter(std::string_view text, std::string_view key) {
  const size_t at = text.find(key);
  if (at == std::string_view::npos) return -1;
  return std::strtoll(text.data() + at + key.size(), nullptr, 10);
}

/// One observer of the client process.
struct BenchObserver {
  explicit BenchObserver(net::io_context& io) : ws(io) {}
  void ReadLoop() {
    ws.async_read(buffer, [this](beast::error_code ec, size_t) {
      if (ec) {
        done = true;
        if (ec != websocket::error::closed && ec != net::error::eof) ++errors;
        return;
      }
      const int64_t now = SteadyNowNs();
      const std::string_view text(static_cast<const char*>(buffer.data().data()), buffer.size());
      if (text.find(R"("topic":"/hand/joint_states")") != std::string_view::npos) {
        const int64_t published = NumberAfter(text, "\"publish_ns\":");
        const int64_t seq = NumberAfter(text, "\"seq\":");
        if (published > 0) {
          latencies.Add(now - published);
          ++received;
          if (last_seq >= 0 && seq > last_seq + 1)
            gaps += static_cast<uint64_t>(seq - last_seq - 1);
          last_seq = seq;
        }
      } else if (text.find("\"bench_end\"") != std::string_view::npos) {
        done = true;
        return;
      }
      buffer.consume(buffer.size());
      ReadLoop();
    });
  }
  websocket::stream<tcp::socket> ws;
  beast::flat_buffer buffer;
  LatencyHistogram latencies;
  uint64_t received = 0, gaps = 0, errors = 0;
  int64_t last_seq = -1;
  bool done = false;
};

}  // namespace

int RunBenchClients(unsigned short port, int observers) {
  net::io_context io;
  std::vector<std::unique_ptr<BenchObserver>> clients;
  for (int i = 0; i < observers; ++i) {
    clients.push_back(std::make_unique<BenchObserver>(io));
    auto& ws = clients.back()->ws;
    ws.next_layer().connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    ws.next_layer().set_option(tcp::no_delay(true));
    ws.handshake("127.0.0.1:" + std::to_string(port), "/ws");
  }
  for (auto& client : clients) client->ReadLoop();
  std::cout << "ready" << std::endl;
  // Until every client saw the end marker (or lost its connection); at most 3 s after
  // the first one did, so a client stuck for good cannot hold up the bench.
  std::optional<std::chrono::steady_clock::time_point> first_done;
  while (true) {
    io.run_for(std::chrono::milliseconds(100));
    if (io.stopped()) io.restart();
    const auto done =
        std::count_if(clients.begin(), clients.end(), [](const auto& c) { return c->done; });
    if (done == static_cast<long>(clients.size())) break;
    if (done > 0 && !first_done) first_done = std::chrono::steady_clock::now();
    if (first_done && std::chrono::steady_clock::now() - *first_done > std::chrono::seconds(3))
      break;
  }
  LatencyHistogram all;
  uint64_t min_received = UINT64_MAX, gaps = 0, errors = 0;
  for (const auto& client : clients) {
    all.Merge(client->latencies);
    min_received = std::min(min_received, client->received);
    gaps += client->gaps;
    errors += client->errors;
  }
  std::cout << nlohmann::json{{"p50_ms", all.QuantileMs(0.5)},
                              {"p99_ms", all.QuantileMs(0.99)},
                              {"samples", all.count()},
                              {"min_received", min_received},
                              {"gaps", gaps},
                              {"errors", errors}}
                   .dump()
            << std::endl;
  return 0;
}

BenchClientProcess::BenchClientProcess(unsigned short port, int observers) {
  std::array<char, 4096> exe{};
  const ssize_t length = ::readlink("/proc/self/exe", exe.data(), exe.size() - 1);
  if (length <= 0) throw std::runtime_error("bench: cannot find this executable (/proc/self/exe)");
  const std::string command = "'" + std::string(exe.data(), static_cast<size_t>(length)) +
                              "' bench --ws-clients " + std::to_string(observers) + " --port " +
                              std::to_string(port);
  pipe_ = ::popen(command.c_str(), "r");
  if (!pipe_) throw std::runtime_error("bench: cannot start the client process");
  std::array<char, 256> line{};
  if (!std::fgets(line.data(), line.size(), pipe_) ||
      std::string_view(line.data()).rfind("ready", 0) != 0) {
    ::pclose(pipe_);
    pipe_ = nullptr;
    throw std::runtime_error("bench: the client process did not get ready");
  }
}

BenchClientProcess::~BenchClientProcess() {
  if (pipe_) ::pclose(pipe_);
}

nlohmann::json BenchClientProcess::Finish() {
  std::string text;
  std::array<char, 4096> chunk{};
  while (pipe_ && std::fgets(chunk.data(), chunk.size(), pipe_)) text += chunk.data();
  if (pipe_) ::pclose(pipe_);
  pipe_ = nullptr;
  auto result = nlohmann::json::parse(text, nullptr, false);
  if (result.is_discarded()) throw std::runtime_error("bench: the client process gave no result");
  return result;
}

}  // namespace teleop::server
