#include "server/app/histogram.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace teleop::server::app {
namespace {

TEST(Histogram, CountsEachValueInTheFirstBucketAtOrAboveIt) {
  Histogram h({1.0, 2.0, 5.0});
  for (double v : {0.5, 1.0, 1.5, 2.0, 4.0, 7.0, 100.0}) h.Observe(v);
  h.Observe(std::nan(""));  // ignored
  const nlohmann::json j = h.Json();
  EXPECT_EQ(j["le"], nlohmann::json({1.0, 2.0, 5.0}));
  // <= 1: 0.5, 1.0; <= 2: + 1.5, 2.0; <= 5: + 4.0; 7 and 100 only in +Inf (the count).
  EXPECT_EQ(j["buckets"], nlohmann::json({2, 4, 5}));
  EXPECT_EQ(j["count"], 7);
  EXPECT_DOUBLE_EQ(j["sum"].get<double>(), 116.0);
}

TEST(Histogram, BucketsForMillisecondLatenciesAndMillimetreErrors) {
  const auto& latency = StageLatencyBucketsSeconds();
  EXPECT_DOUBLE_EQ(latency.front(), 25e-6);
  EXPECT_DOUBLE_EQ(latency.back(), 0.25);
  EXPECT_NE(std::find(latency.begin(), latency.end(), 1e-3), latency.end());
  EXPECT_DOUBLE_EQ(TruthErrorBucketsMeters().front(), 0.1e-3);
  EXPECT_DOUBLE_EQ(TruthErrorBucketsMeters().back(), 20e-3);
  EXPECT_NO_THROW(Histogram{latency});
}

TEST(Histogram, RefusesBoundsThatAreNotIncreasingOrNotFinite) {
  EXPECT_THROW(Histogram({1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(Histogram({2.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(Histogram({1.0, std::numeric_limits<double>::infinity()}), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::server::app
