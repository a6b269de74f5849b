// The hub's list of sessions while sessions come and go on several threads at once.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <future>
#include <thread>

#include "server/net/http_server.h"
#include "server/net/websocket_connection.h"
#include "tests/support/http_client_test.h"

namespace teleop::server::net {
namespace {

using testing::FakeServed;

// Sessions die on two threads at once, each thread holding references to the other's.
// Hub::Leave used to lock every other session's weak reference; when the other thread
// dropped its reference meanwhile, Leave's was the last, that session's destructor ran
// inside Leave and locked the hub's mutex again on the same thread: a deadlock of the
// io thread and of every caller of the hub.
TEST(HubSessions, SessionsDestroyedOnTwoThreadsAtOnceNeverDeadlock) {
  FakeServed served{ServerOptions{}};
  Hub& hub = served.hub();
  const auto context = served.server().context();
  boost::asio::io_context io;
  constexpr int kRounds = 300;
  constexpr int kPerThread = 64;
  auto stress = std::async(std::launch::async, [&] {
    for (int round = 0; round < kRounds; ++round) {
      std::vector<std::shared_ptr<WebsocketSession>> first, second;
      for (int i = 0; i < kPerThread; ++i) {
        for (auto* sessions : {&first, &second}) {
          sessions->push_back(
              MakePlainWebsocketSession(boost::asio::ip::tcp::socket(io), context, false));
          hub.Join(sessions->back());
        }
      }
      // Each thread drops its own sessions and holds a second reference to the other
      // thread's, dropped one by one while that thread's sessions are leaving.
      std::atomic<int> ready{0};
      auto drop = [&ready](std::vector<std::shared_ptr<WebsocketSession>>& own,
                           std::vector<std::shared_ptr<WebsocketSession>> other) {
        ++ready;
        while (ready.load() < 2) {
        }
        for (size_t i = 0; i < own.size(); ++i) {
          own[i].reset();
          other[i].reset();
        }
      };
      std::thread one(drop, std::ref(first), second);
      std::thread two(drop, std::ref(second), first);
      one.join();
      two.join();
      // The server's stall sweep (every second) may hold the last reference of a session
      // for a moment: wait for it to let go.
      if (!served.WaitClients(0)) return false;
    }
    return true;
  });
  if (stress.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
    // The threads are deadlocked and cannot be joined: end the test binary with the reason.
    std::fprintf(stderr, "deadlock: sessions leaving the hub on two threads blocked\n");
    std::abort();
  }
  EXPECT_TRUE(stress.get());
  EXPECT_EQ(hub.ClientCount(), 0u);
}

}  // namespace
}  // namespace teleop::server::net
