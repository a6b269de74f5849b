#pragma once

#include <nlohmann/json.hpp>

namespace teleop::server::bench {

/// Each returns its figures as JSON keys (DESIGN.md §9); a figure it cannot
/// measure yet is null, never made up. Progress goes to stderr.
nlohmann::json BenchIk();
/// The grasp side per frame (link stop, contacts, quality), BH4 with no object (grasp_idle_*) and
/// with one ball (grasp_frame_*, grasp_link_stop_*, grasp_contacts_quality_*), wall and CPU.
nlohmann::json BenchGrasp();
nlohmann::json BenchVision();
nlohmann::json BenchNetwork();
/// The accuracy report of `bench --accuracy`.
nlohmann::json BenchAccuracy();

}  // namespace teleop::server::bench
