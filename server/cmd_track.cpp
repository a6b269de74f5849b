#include <stdexcept>

#include "server/commands.h"

namespace teleop::server {

int RunTrack(const std::vector<std::string>&) {
  throw std::runtime_error("'track' is not built yet (see the vision issue)");
}

}  // namespace teleop::server
