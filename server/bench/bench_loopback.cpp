// The floor under the WebSocket figures: the same fan-out without a server, plain
// non-blocking send()s to loopback TCP sockets read by one epoll thread.
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "server/bench/bench_network.h"
#include "common/steady_clock.h"

namespace teleop::server::bench {

nlohmann::json RunLoopbackFloor(int sockets, int frames, size_t bytes) {
  namespace asio = boost::asio;
  using tcp = asio::ip::tcp;
  asio::io_context io;
  tcp::acceptor acceptor(io, tcp::endpoint(asio::ip::address_v4::loopback(), 0));
  std::vector<tcp::socket> senders, receivers;
  for (int i = 0; i < sockets; ++i) {
    receivers.emplace_back(io).connect(acceptor.local_endpoint());
    senders.push_back(acceptor.accept());
    senders.back().set_option(tcp::no_delay(true));
  }
  const int poll = ::epoll_create1(0);
  for (auto& receiver : receivers) {
    epoll_event event{};
    event.events = EPOLLIN;
    event.data.fd = receiver.native_handle();
    ::epoll_ctl(poll, EPOLL_CTL_ADD, event.data.fd, &event);
  }
  std::atomic<bool> stop{false};
  std::thread reader([&] {
    std::vector<char> chunk(64 * 1024);
    std::array<epoll_event, 256> events{};
    while (!stop.load(std::memory_order_relaxed)) {
      const int ready = ::epoll_wait(poll, events.data(), static_cast<int>(events.size()), 50);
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
    const int64_t start = common::SteadyNowNs();
    for (auto& sender : senders) {
      (void)!::send(sender.native_handle(), message.data(), message.size(),
                    MSG_DONTWAIT | MSG_NOSIGNAL);
      if (&sender == &senders.front()) first.Add(common::SteadyNowNs() - start);
    }
    last.Add(common::SteadyNowNs() - start);
  }
  stop = true;
  reader.join();
  ::close(poll);
  return {{"first_p50", first.QuantileMs(0.5)},
          {"first_p99", first.QuantileMs(0.99)},
          {"last_p50", last.QuantileMs(0.5)},
          {"last_p99", last.QuantileMs(0.99)}};
}

}  // namespace teleop::server::bench
