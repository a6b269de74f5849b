#pragma once

#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace teleop::server::bench {

/// Latencies in fixed 5 µs bins up to 500 ms (one overflow bin): cheap to fill from
/// millions of samples.
class LatencyHistogram {
 public:
  LatencyHistogram() : bins_(kBins + 1, 0) {}
  /// Adds one latency in nanoseconds (negative counts as 0).
  void Add(int64_t ns);
  /// The `fraction` quantile in ms (upper edge of its bin); 0 when empty.
  double QuantileMs(double fraction) const;
  /// Number of samples.
  uint64_t count() const { return count_; }

 private:
  static constexpr int64_t kBinNs = 5000;
  static constexpr size_t kBins = 100000;
  std::vector<uint64_t> bins_;
  uint64_t count_ = 0;
};

/// Client mode of the network bench (`bench --ws-clients N --port P`): connects N
/// observers to ws://127.0.0.1:P/ws (Beast's handshake, then the process's own frame
/// reader: one epoll, one read per ready socket, pings answered), prints "ready", reads
/// until each saw the end marker
/// (a /scene message with "bench_end") or lost its connection, then prints one JSON
/// line: p50_ms, p99_ms, samples, arrival_p50_ms, arrival_p99_ms, arrival_samples,
/// min_received, gaps (joint-state frames a client never saw, by "seq"), errors.
/// Latency = the read's time - the message's "publish_ns" (steady clock, shared by the
/// processes of one machine); arrival latency = the kernel's receive stamp of that read
/// (SO_TIMESTAMPNS, of its last bytes: later, never earlier, for the frames before them)
/// - "publish_ns": frame out of the server onto the client's socket, without this
/// process's own delay in getting to the read. Returns the exit code.
int RunBenchClients(unsigned short port, int observers);

/// A `bench --ws-clients` child process of this executable.
class BenchClientProcess {
 public:
  /// Starts it and waits for its "ready"; throws std::runtime_error if it fails.
  BenchClientProcess(unsigned short port, int observers);
  ~BenchClientProcess();
  BenchClientProcess(const BenchClientProcess&) = delete;
  BenchClientProcess& operator=(const BenchClientProcess&) = delete;
  /// Reads its result line (after the end marker was published) and waits for it.
  nlohmann::json Finish();

 private:
  FILE* pipe_ = nullptr;
};

/// A joint-state-like message with the bench's "publish_ns" (steady ns) and "seq".
nlohmann::json BenchJointStates(int64_t seq);

/// `bench --soak SECONDS --observers N`: the server with N observers (in a child
/// process) at 60 Hz plus one client that never reads (replaced whenever the server
/// drops it) and one operator calling a service every 100 ms. Returns the figures:
/// server RSS at start/end and growth, drops and gaps of the fast clients, operator
/// joint-state latency and service round trip p50/p99.
nlohmann::json RunSoak(double seconds, int observers);

/// The floor under the fan-out figures: `sockets` loopback TCP pairs, one thread reading
/// them with epoll, and every 16.7 ms for `frames` frames `bytes` bytes sent to each with
/// a plain non-blocking send(). Returns first_p50/p99 (until the first send returned)
/// and last_p50/p99 (until the last one did), ms.
nlohmann::json RunLoopbackFloor(int sockets, int frames, size_t bytes);

/// `bench --network`: the fan-out figures (ws_latency_ms_p99_observers_100, ...) with the
/// WebSocket writes of ServerOptions::ws_direct_send = `ws_direct_send`, and the loopback
/// floor; "ws_write_path" says which ("direct" or "beast").
nlohmann::json BenchNetwork(bool ws_direct_send);

/// The resident set size of this process in bytes (from /proc/self/statm).
uint64_t ResidentBytes();

}  // namespace teleop::server::bench
