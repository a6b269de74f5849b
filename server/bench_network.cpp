#include "server/bench.h"

namespace teleop::server {

nlohmann::json BenchNetwork() {
  return {{"ws_latency_ms_p99_observers_1", nullptr}, {"ws_latency_ms_p99_observers_100", nullptr}};
}

}  // namespace teleop::server
