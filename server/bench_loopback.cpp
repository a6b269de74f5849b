// The floor under the WebSocket figures: the same fan-out without a server, plain
// non-blocking send()s to loopback TCP sockets read by one epoll thread.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "server/bench_network.h"

namespace teleop::server {

namespace {

/// A descriptor closed with its owner.
struct Fd {
  explicit Fd(int fd = -1) : fd(fd) {}
  Fd(Fd&& other) noexcept : fd(other.fd) { other.fd = -1; }
  Fd(const Fd&) = delete;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
  int fd;
};

/// `count` connected loopback TCP pairs: {sending side, receiving side}.
std::vector<std::pair<Fd, Fd>> LoopbackPairs(int count) {
  Fd listener(::socket(AF_INET, SOCK_STREAM, 0));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof address;
  if (listener.fd < 0 || ::bind(listener.fd, reinterpret_cast<sockaddr*>(&address), length) != 0 ||
      ::listen(listener.fd, count) != 0 ||
      ::getsockname(listener.fd, reinterpret_cast<sockaddr*>(&address), &length) != 0)
    throw std::runtime_error("loopback floor: cannot listen on 127.0.0.1");
  std::vector<std::pair<Fd, Fd>> pairs;
  for (int i = 0; i < count; ++i) {
    Fd receiver(::socket(AF_INET, SOCK_STREAM, 0));
    if (receiver.fd < 0 ||
        ::connect(receiver.fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0)
      throw std::runtime_error("loopback floor: cannot connect");
    Fd sender(::accept(listener.fd, nullptr, nullptr));
    if (sender.fd < 0) throw std::runtime_error("loopback floor: cannot accept");
    const int on = 1;
    ::setsockopt(sender.fd, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
    pairs.emplace_back(std::move(sender), std::move(receiver));
  }
  return pairs;
}

}  // namespace

nlohmann::json RunLoopbackFloor(int sockets, int frames, size_t bytes) {
  auto pairs = LoopbackPairs(sockets);
  Fd poll(::epoll_create1(0));
  for (int i = 0; i < sockets; ++i) {
    epoll_event event{};
    event.events = EPOLLIN;
    event.data.fd = pairs[static_cast<size_t>(i)].second.fd;
    ::epoll_ctl(poll.fd, EPOLL_CTL_ADD, event.data.fd, &event);
  }
  std::atomic<bool> stop{false};
  std::thread reader([&] {
    std::vector<char> chunk(64 * 1024);
    std::array<epoll_event, 256> events{};
    while (!stop.load(std::memory_order_relaxed)) {
      const int ready = ::epoll_wait(poll.fd, events.data(), static_cast<int>(events.size()), 50);
      for (int e = 0; e < ready; ++e)
        (void)!::read(events[static_cast<size_t>(e)].data.fd, chunk.data(), chunk.size());
    }
  });
  const std::string message(bytes, 'x');
  LatencyHistogram first, last;
  auto next = std::chrono::steady_clock::now();
  for (int frame = 0; frame < frames; ++frame) {
    next += std::chrono::microseconds(16667);
    std::this_thread::sleep_until(next);
    const int64_t start = SteadyNowNs();
    for (int i = 0; i < sockets; ++i) {
      (void)!::send(pairs[static_cast<size_t>(i)].first.fd, message.data(), message.size(),
                    MSG_DONTWAIT | MSG_NOSIGNAL);
      if (i == 0) first.Add(SteadyNowNs() - start);
    }
    last.Add(SteadyNowNs() - start);
  }
  stop = true;
  reader.join();
  return {{"first_p50", first.QuantileMs(0.5)},
          {"first_p99", first.QuantileMs(0.99)},
          {"last_p50", last.QuantileMs(0.5)},
          {"last_p99", last.QuantileMs(0.99)}};
}

}  // namespace teleop::server
