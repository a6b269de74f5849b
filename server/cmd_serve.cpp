#include <stdexcept>

#include "server/commands.h"

namespace teleop::server {

int RunServe(const std::vector<std::string>&) {
  throw std::runtime_error("'serve' is not built yet (see the server issue)");
}

}  // namespace teleop::server
