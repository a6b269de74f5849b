#pragma once

#include <chrono>
#include <cstdint>

namespace teleop::common {

/// The steady clock now, in ns: the clock of every stamp the server compares (frame
/// arrival, publish, write start), shared by the processes of one machine.
inline int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace teleop::common
