#include "server/net/metrics.h"

#include <gtest/gtest.h>

#include <string>

namespace teleop::server::net {
namespace {

using nlohmann::json;

TEST(Metrics, HistogramsRenderCumulativeBucketsSumAndCount) {
  const json stats = {
      {"frames", 7},
      {"histograms",
       {{"stage_latency_seconds",
         {{"detect",
           {{"le", {0.001, 0.0025}}, {"buckets", {2, 5}}, {"count", 7}, {"sum", 0.0123}}}}},
        {"truth_error_meters",
         {{"le", {0.0001, 0.0005}}, {"buckets", {0, 3}}, {"count", 3}, {"sum", 0.0009}}}}}};
  const std::string text = Metrics().Render(json::object(), stats);
  EXPECT_NE(text.find("# TYPE teleop_frames_total counter\nteleop_frames_total 7\n"),
            std::string::npos);
  EXPECT_NE(text.find("# TYPE teleop_stage_latency_seconds histogram\n"
                      "teleop_stage_latency_seconds_bucket{stage=\"detect\",le=\"0.001\"} 2\n"
                      "teleop_stage_latency_seconds_bucket{stage=\"detect\",le=\"0.0025\"} 5\n"
                      "teleop_stage_latency_seconds_bucket{stage=\"detect\",le=\"+Inf\"} 7\n"
                      "teleop_stage_latency_seconds_sum{stage=\"detect\"} 0.0123\n"
                      "teleop_stage_latency_seconds_count{stage=\"detect\"} 7\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("# TYPE teleop_truth_error_meters histogram\n"
                      "teleop_truth_error_meters_bucket{le=\"0.0001\"} 0\n"
                      "teleop_truth_error_meters_bucket{le=\"0.0005\"} 3\n"
                      "teleop_truth_error_meters_bucket{le=\"+Inf\"} 3\n"
                      "teleop_truth_error_meters_sum 0.0009\n"
                      "teleop_truth_error_meters_count 3\n"),
            std::string::npos)
      << text;
}

TEST(Metrics, MalformedHistogramsGiveNoLines) {
  const json stats = {
      {"histograms",
       {{"stage_latency_seconds",
         {{"ik", {{"le", {0.001}}, {"buckets", {1, 2}}, {"count", 2}, {"sum", 0.1}}},
          {"map", {{"le", {"x"}}, {"buckets", {1}}, {"count", 1}, {"sum", 0.1}}},
          {"match", "nope"}}},
        {"truth_error_meters", {{"le", {0.001}}, {"buckets", {1}}}}}}};
  const std::string text = Metrics().Render(json::object(), stats);
  EXPECT_EQ(text.find("_bucket{"), std::string::npos) << text;
  EXPECT_EQ(text.find("_count"), std::string::npos) << text;
}

}  // namespace
}  // namespace teleop::server::net
