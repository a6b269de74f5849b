#pragma once

// Waiting in the server suites: on the condition a test needs, never a fixed sleep.

#include <chrono>
#include <thread>

namespace teleop::server::testing {

/// Polls `condition` every 5 ms until it holds or `timeout` passes (checked once more at
/// the deadline); true once it held. The default is generous: a loaded 2-core CI machine
/// under sanitizers must not time out, and a passing test returns as soon as it holds.
template <class Condition>
bool WaitFor(Condition condition, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return condition();
}

}  // namespace teleop::server::testing
