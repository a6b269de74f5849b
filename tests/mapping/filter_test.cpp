#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mapping/one_euro_filter.h"

namespace teleop::mapping {
namespace {

constexpr int64_t kPeriodNs = 33333333;  // 30 Hz

TEST(FilterOneEuro, FirstSamplePassesThrough) {
  OneEuroFilter3 filter;
  const Eigen::Vector3d p(0.1, -0.2, 0.5);
  EXPECT_TRUE(filter.Filter(p, 0).isApprox(p));
}

TEST(FilterOneEuro, ReducesJitterOfStillHand) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.0005);
  OneEuroFilter3 filter;
  double raw_sq = 0, out_sq = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d raw(noise(rng), noise(rng), noise(rng));
    const Eigen::Vector3d out = filter.Filter(raw, i * kPeriodNs);
    if (i >= 30) {
      raw_sq += raw.squaredNorm();
      out_sq += out.squaredNorm();
    }
  }
  EXPECT_LT(std::sqrt(out_sq), 0.5 * std::sqrt(raw_sq));
}

TEST(FilterOneEuro, FollowsAMoveAndSettles) {
  OneEuroFilter3 filter;
  Eigen::Vector3d out;
  for (int i = 0; i <= 60; ++i) {
    const double x = std::min(i, 15) * 0.002;  // 30 mm in 0.5 s, then still
    out = filter.Filter({x, 0, 0}, i * kPeriodNs);
  }
  EXPECT_NEAR(out.x(), 0.030, 0.0005);
}

TEST(FilterOneEuro, DisabledAndResetPassThrough) {
  OneEuroFilter3 filter;
  filter.Filter({0, 0, 0}, 0);
  filter.Reset();
  EXPECT_TRUE(filter.Filter({1, 2, 3}, kPeriodNs).isApprox(Eigen::Vector3d(1, 2, 3)));
  FilterOptions off;
  off.enabled = false;
  filter.set_options(off);
  EXPECT_TRUE(filter.Filter({4, 5, 6}, 2 * kPeriodNs).isApprox(Eigen::Vector3d(4, 5, 6)));
}

TEST(FilterOneEuro, RepeatedStampKeepsOutput) {
  OneEuroFilter3 filter;
  filter.Filter({0, 0, 0}, 0);
  const Eigen::Vector3d a = filter.Filter({0.01, 0, 0}, kPeriodNs);
  const Eigen::Vector3d b = filter.Filter({0.5, 0, 0}, kPeriodNs);
  EXPECT_TRUE(a.isApprox(b));
}

}  // namespace
}  // namespace teleop::mapping
