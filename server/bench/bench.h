#pragma once

#include <nlohmann/json.hpp>

namespace teleop::server::bench {

/// Each returns its figures as JSON keys (DESIGN.md §9); a figure it cannot
/// measure yet is null, never made up. Progress goes to stderr.
nlohmann::json BenchIk();
/// Contacts + grasp quality per frame, BH4 and one ball: grasp_contacts_quality_us_median, _p99,
/// grasp_contacts_per_frame_mean, grasp_force_closure_frames.
nlohmann::json BenchGrasp();
nlohmann::json BenchVision();
nlohmann::json BenchNetwork();
/// The accuracy report of `bench --accuracy`.
nlohmann::json BenchAccuracy();

}  // namespace teleop::server::bench
