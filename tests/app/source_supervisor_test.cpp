#include "server/app/source_supervisor.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace teleop::server::app {
namespace {

TEST(SourceSupervisor, ABadSpecIsRefusedAtOnce) {
  EXPECT_THROW(SourceSupervisor("nonsense:1", {}), std::invalid_argument);
}

TEST(SourceSupervisor, PacesRecordedAndSyntheticSourcesAndReportsOk) {
  SourceSupervisor source("synthetic:idle", {});
  EXPECT_TRUE(source.Paced());
  EXPECT_EQ(source.state(), "starting");
  vision::StereoFrame frame;
  ASSERT_EQ(source.Next(frame), vision::FrameStatus::kFrame);
  EXPECT_EQ(source.state(), "ok");
  EXPECT_GT(source.next_due(), SourceSupervisor::Clock::now() - std::chrono::seconds(1));
  EXPECT_TRUE(source.Json()["error"].is_null());
  EXPECT_EQ(source.Json()["spec"], "synthetic:idle");
}

TEST(SourceSupervisor, AFailedReplaceChangesNothing) {
  SourceSupervisor source("synthetic:idle", {});
  EXPECT_THROW(source.Replace("images:/no/such/folder"), std::exception);
  EXPECT_EQ(source.spec(), "synthetic:idle");
  vision::StereoFrame frame;
  EXPECT_EQ(source.Next(frame), vision::FrameStatus::kFrame);
}

TEST(SourceSupervisor, StampsKeepIncreasingAcrossAChangeOfSource) {
  SourceSupervisor source("synthetic:idle", {});
  vision::StereoFrame frame;
  int64_t last = -1;
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(source.Next(frame), vision::FrameStatus::kFrame);
    EXPECT_GT(frame.stamp_ns, last);
    last = frame.stamp_ns;
  }
  source.Replace("synthetic:pinch");  // its clock starts again at 0
  EXPECT_EQ(source.state(), "starting");
  ASSERT_EQ(source.Next(frame), vision::FrameStatus::kFrame);
  EXPECT_GT(frame.stamp_ns, last);
  EXPECT_LE(frame.stamp_ns - last, 1'000'000'000);  // one frame period later, at most 1 s
}

}  // namespace
}  // namespace teleop::server::app

namespace teleop::server::app {
namespace {

TEST(SourceSupervisor, MeasuresTheCameraSkewAndWarnsAboveAQuarterPeriod) {
  SourceSupervisor skewed("synthetic:fast-tap@320x240?skew_ms=5&exposure_ms=0", {});
  vision::StereoFrame frame;
  EXPECT_TRUE(skewed.SkewJson()["max_abs_ms"].is_null());
  for (int i = 0; i < 3; ++i) ASSERT_EQ(skewed.Next(frame), vision::FrameStatus::kFrame);
  const nlohmann::json skew = skewed.SkewJson();
  EXPECT_NEAR(skew["last_ms"].get<double>(), 5.0, 1e-6);
  EXPECT_NEAR(skew["max_abs_ms"].get<double>(), 5.0, 1e-6);
  EXPECT_NEAR(skew["period_ms"].get<double>(), 1000.0 / 60, 1e-3);
  EXPECT_NEAR(skew["fraction"].get<double>(), 0.3, 1e-3);  // 5 ms of 16.7 ms > 0.25
  ASSERT_TRUE(skew["warning"].is_string());
  EXPECT_NE(skew["warning"].get<std::string>().find("5.0 ms apart"), std::string::npos);

  SourceSupervisor slight("synthetic:fast-tap@320x240?skew_ms=-2&exposure_ms=0", {});
  for (int i = 0; i < 3; ++i) ASSERT_EQ(slight.Next(frame), vision::FrameStatus::kFrame);
  EXPECT_NEAR(slight.SkewJson()["last_ms"].get<double>(), -2.0, 1e-6);
  EXPECT_TRUE(slight.SkewJson()["warning"].is_null());
}

}  // namespace
}  // namespace teleop::server::app
