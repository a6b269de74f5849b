#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>

#include "common/steady_clock.h"
#include "server/bench/bench_network.h"

namespace teleop::server::bench {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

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
  const int64_t stamp = common::SteadyNowNs();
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

/// One observer of the client process. After Beast's handshake it reads the server's
/// frames itself (unmasked and final, as the server writes them), one read per readiness:
/// the instrument's own cost stays small beside the server's on a shared machine.
struct RawObserver {
  int fd = -1;
  std::string in;  // bytes read, not yet a whole frame
  uint64_t received = 0, gaps = 0, errors = 0;
  int64_t last_seq = -1;
  bool done = false;
};

/// The two latencies the reader keeps for every joint state: from "publish_ns" to the
/// read that returned it, and to the kernel's receive stamp of that read (SO_TIMESTAMPNS:
/// when the bytes reached this socket, however late this process got to read them).
struct Latencies {
  LatencyHistogram read, arrival;
};

/// When one read happened and when its last bytes arrived (steady ns; 0 if no stamp).
struct ReadTimes {
  int64_t now = 0, arrived = 0;
};

/// Handles one whole frame of `client` received at `times`; pings are answered.
void OnFrame(RawObserver& client, unsigned opcode, std::string_view payload, ReadTimes times,
             Latencies& latencies) {
  if (opcode == 0x9) {  // ping -> pong, masked (a client's frames are), with a zero key
    std::string pong = {static_cast<char>(0x8a), static_cast<char>(0x80 | payload.size())};
    pong.append(4, '\0');
    pong.append(payload);
    if (::write(client.fd, pong.data(), pong.size()) != static_cast<ssize_t>(pong.size()))
      ++client.errors;
    return;
  }
  if (opcode == 0x8) {  // close
    client.done = true;
    return;
  }
  if (payload.find(R"("topic":"/hand/joint_states")") != std::string_view::npos) {
    const int64_t published = NumberAfter(payload, "\"publish_ns\":");
    const int64_t seq = NumberAfter(payload, "\"seq\":");
    if (published <= 0) return;
    latencies.read.Add(times.now - published);
    if (times.arrived > 0) latencies.arrival.Add(times.arrived - published);
    ++client.received;
    if (client.last_seq >= 0 && seq > client.last_seq + 1)
      client.gaps += static_cast<uint64_t>(seq - client.last_seq - 1);
    client.last_seq = seq;
  } else if (payload.find("\"bench_end\"") != std::string_view::npos) {
    client.done = true;
  }
}

/// Handles every whole frame in `client.in` and keeps the rest.
void OnBytes(RawObserver& client, ReadTimes times, Latencies& latencies) {
  size_t at = 0;
  while (client.in.size() - at >= 2) {
    const auto* head = reinterpret_cast<const unsigned char*>(client.in.data() + at);
    const size_t available = client.in.size() - at;
    uint64_t length = head[1] & 0x7f;
    size_t header = 2;
    if (length >= 126) {
      header = length == 126 ? 4 : 10;
      if (available < header) break;
      length = 0;
      for (size_t b = 2; b < header; ++b) length = (length << 8) | head[b];
    }
    if (available - header < length) break;
    OnFrame(client, head[0] & 0x0f, std::string_view(client.in.data() + at + header, length), times,
            latencies);
    at += header + length;
  }
  client.in.erase(0, at);
}

/// Reads what `fd` has into `chunk` with the kernel's receive stamp of the last bytes read;
/// `times` gets both clocks in steady ns. Returns what read() would.
ssize_t ReadStamped(int fd, std::vector<char>& chunk, ReadTimes& times) {
  iovec part{chunk.data(), chunk.size()};
  alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(timespec))> control{};
  msghdr message{};
  message.msg_iov = &part;
  message.msg_iovlen = 1;
  message.msg_control = control.data();
  message.msg_controllen = control.size();
  const ssize_t got = ::recvmsg(fd, &message, 0);
  times.now = common::SteadyNowNs();
  timespec wall{};
  ::clock_gettime(CLOCK_REALTIME, &wall);
  times.arrived = 0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&message); got > 0 && c != nullptr;
       c = CMSG_NXTHDR(&message, c)) {
    if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_TIMESTAMPNS) continue;
    timespec stamp{};
    std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
    // The stamp is wall-clock time: moved onto the steady clock by the two clocks' offset.
    const int64_t wall_ns = static_cast<int64_t>(wall.tv_sec) * 1000000000 + wall.tv_nsec;
    const int64_t stamp_ns = static_cast<int64_t>(stamp.tv_sec) * 1000000000 + stamp.tv_nsec;
    times.arrived = times.now - (wall_ns - stamp_ns);
  }
  return got;
}

}  // namespace

int RunBenchClients(unsigned short port, int observers) {
  asio::io_context io;
  std::vector<websocket::stream<tcp::socket>> streams;
  std::vector<RawObserver> clients(static_cast<size_t>(observers));
  const int poll = ::epoll_create1(EPOLL_CLOEXEC);
  streams.reserve(clients.size());
  for (size_t i = 0; i < clients.size(); ++i) {
    auto& ws = streams.emplace_back(io);
    ws.next_layer().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    ws.next_layer().set_option(tcp::no_delay(true));
    ws.handshake("127.0.0.1:" + std::to_string(port), "/ws");
    for (const char* topic :
         {"/hand/joint_states", "/vision/markers", "/status", "/scene", "/stats"})  // the page's
      ws.write(asio::buffer(std::string(R"({"op":"subscribe","topic":")") + topic + "\"}"));
    ws.next_layer().non_blocking(true);
    clients[i].fd = ws.next_layer().native_handle();
    const int on = 1;
    ::setsockopt(clients[i].fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
    epoll_event event{};
    event.events = EPOLLIN;
    event.data.u64 = i;
    ::epoll_ctl(poll, EPOLL_CTL_ADD, clients[i].fd, &event);
  }
  std::cout << "ready" << std::endl;
  // Until every client saw the end marker (or lost its connection); at most 3 s after
  // the first one did, so a client stuck for good cannot hold up the bench.
  Latencies latencies;
  ReadTimes times;
  std::vector<char> chunk(64 * 1024);
  std::array<epoll_event, 256> events{};
  std::optional<std::chrono::steady_clock::time_point> first_done;
  size_t done = 0;
  while (done < clients.size()) {
    const int ready = ::epoll_wait(poll, events.data(), static_cast<int>(events.size()), 100);
    for (int e = 0; e < ready; ++e) {
      RawObserver& client = clients[events[static_cast<size_t>(e)].data.u64];
      const ssize_t got = ReadStamped(client.fd, chunk, times);
      if (got < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (got > 0) {
        client.in.append(chunk.data(), static_cast<size_t>(got));
        OnBytes(client, times, latencies);
      } else {
        if (got < 0) ++client.errors;
        client.done = true;
      }
      if (client.done) {
        ::epoll_ctl(poll, EPOLL_CTL_DEL, client.fd, nullptr);
        ++done;
      }
    }
    if (done > 0 && !first_done) first_done = std::chrono::steady_clock::now();
    if (first_done && std::chrono::steady_clock::now() - *first_done > std::chrono::seconds(3))
      break;
  }
  ::close(poll);
  uint64_t min_received = UINT64_MAX, gaps = 0, errors = 0;
  for (const auto& client : clients) {
    min_received = std::min(min_received, client.received);
    gaps += client.gaps;
    errors += client.errors;
  }
  std::cout << nlohmann::json{{"p50_ms", latencies.read.QuantileMs(0.5)},
                              {"p99_ms", latencies.read.QuantileMs(0.99)},
                              {"samples", latencies.read.count()},
                              {"arrival_p50_ms", latencies.arrival.QuantileMs(0.5)},
                              {"arrival_p99_ms", latencies.arrival.QuantileMs(0.99)},
                              {"arrival_samples", latencies.arrival.count()},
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

}  // namespace teleop::server::bench
