#include <stdexcept>

#include "server/bench.h"

namespace teleop::server {

nlohmann::json BenchAccuracy() {
  throw std::runtime_error("the accuracy report is not built yet (vision issue)");
}

}  // namespace teleop::server
