#include <stdexcept>

#include "server/commands.h"

namespace teleop::server {

int RunRender(const std::vector<std::string>&) {
  throw std::runtime_error("'render' is not built yet (see the vision issue)");
}

}  // namespace teleop::server
