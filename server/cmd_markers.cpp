#include <stdexcept>

#include "server/commands.h"

namespace teleop::server {

int RunMarkers(const std::vector<std::string>&) {
  throw std::runtime_error("'markers' is not built yet (see the vision issue)");
}

}  // namespace teleop::server
