#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "server/api/services.h"
#include "server/app/teleop_system.h"

namespace teleop::server::app {
namespace {

// The network's own services (lease, audit, sessions) are answered in server/net.
TEST(ServiceHandlers, EveryTableEntryHasAHandlerAndEveryHandlerAnEntry) {
  std::vector<std::string> table;
  for (const auto& spec : Services())
    if (!spec.network) table.push_back(spec.name);
  std::sort(table.begin(), table.end());
  const std::vector<std::string> handled = TeleopSystem::HandledServices();
  EXPECT_TRUE(std::is_sorted(handled.begin(), handled.end()));
  EXPECT_EQ(handled, table);
}

}  // namespace
}  // namespace teleop::server::app
