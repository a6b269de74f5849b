#include "server/bench.h"

namespace teleop::server {

nlohmann::json BenchIk() {
  return {{"ik_hand_warm_us_median", nullptr}, {"ik_hand_cold_us_median", nullptr}};
}

}  // namespace teleop::server
