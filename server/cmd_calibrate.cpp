#include <stdexcept>

#include "server/commands.h"

namespace teleop::server {

int RunCalibrate(const std::vector<std::string>&) {
  throw std::runtime_error("'calibrate' is not built yet (see the vision issue)");
}

}  // namespace teleop::server
