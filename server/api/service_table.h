#pragma once

#include <vector>

#include "server/api/services.h"

namespace teleop::server {

/// Every service, in the README's order (services.cpp keeps one copy: Services()).
std::vector<ServiceSpec> BuildServices();
/// Every topic, in hub index order (services.cpp keeps one copy: Topics()).
std::vector<TopicSpec> BuildTopics();

}  // namespace teleop::server
