#pragma once

#include <nlohmann/json.hpp>

namespace teleop::server::bench {

/// Each returns its figures as JSON keys (DESIGN.md §9); a figure it cannot
/// measure yet is null, never made up. Progress goes to stderr.
nlohmann::json BenchIk();
nlohmann::json BenchVision();
nlohmann::json BenchNetwork();
/// The accuracy report of `bench --accuracy`.
nlohmann::json BenchAccuracy();

}  // namespace teleop::server::bench
