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
