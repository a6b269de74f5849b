#include "common/progress.h"

#include <gtest/gtest.h>

#include <sstream>

namespace teleop::common {
namespace {

TEST(ProgressFormat, CountPercentRateAndTimeLeft) {
  EXPECT_EQ(Progress::Format("track", 120, 390, "frames", 4.0),
            "track: 120/390 frames (30.8%), 30.0 frames/s, 9 s left");
  EXPECT_EQ(Progress::Format("bench stereo", 250, 500, "", 0.5), "bench stereo: 250/500 (50.0%), 500/s, 1 s left");
  EXPECT_EQ(Progress::Format("render", 10, 410, "pairs", 5.0), "render: 10/410 pairs (2.4%), 2.0 pairs/s, 3:20 left");
}

TEST(ProgressFormat, UnknownTotalShowsCountAndRateOnly) {
  EXPECT_EQ(Progress::Format("track", 90, 0, "frames", 3.0), "track: 90 frames, 30.0 frames/s");
  EXPECT_EQ(Progress::Format("track", 90, -1, "", 3.0), "track: 90, 30.0/s");
}

TEST(ProgressFormat, NothingDoneYetHasNoRateAndFinishedShowsTheTimeTaken) {
  EXPECT_EQ(Progress::Format("calibrate", 0, 20, "pairs", 1.0), "calibrate: 0/20 pairs (0.0%)");
  EXPECT_EQ(Progress::Format("calibrate", 3, 20, "pairs", 0.0), "calibrate: 3/20 pairs (15.0%)");
  EXPECT_EQ(Progress::Format("calibrate", 20, 20, "pairs", 75.4), "calibrate: 20/20 pairs (100.0%), took 1:15");
}

TEST(ProgressFormat, Durations) {
  EXPECT_EQ(Progress::FormatDuration(0.0), "0 s");
  EXPECT_EQ(Progress::FormatDuration(59.4), "59 s");
  EXPECT_EQ(Progress::FormatDuration(65.0), "1:05");
  EXPECT_EQ(Progress::FormatDuration(3723.0), "1:02:03");
  EXPECT_EQ(Progress::FormatDuration(-3.0), "0 s");
}

TEST(Progress, OnATerminalDrawsInPlaceAndEndsTheLine) {
  std::ostringstream out;
  {
    Progress progress("track", 3, "frames", out, true);
    EXPECT_TRUE(progress.shown());
    progress.Step();
    EXPECT_EQ(out.str().rfind("\rtrack: 1/3 frames (33.3%)", 0), 0u) << out.str();
    progress.Update(3);  // the last item is always drawn
    EXPECT_NE(out.str().find("\rtrack: 3/3 frames (100.0%), took "), std::string::npos) << out.str();
    EXPECT_EQ(progress.done(), 3);
  }
  EXPECT_EQ(out.str().back(), '\n');  // the destructor ended the line
  EXPECT_EQ(out.str().find('\n'), out.str().size() - 1);
}

TEST(Progress, ClearLineErasesForAnotherMessageAndTheNextUpdateRedraws) {
  std::ostringstream out;
  Progress progress("track", 0, "frames", out, true);
  progress.Step();
  out.str("");
  progress.ClearLine();
  EXPECT_EQ(out.str(), "\r\x1b[K");
  out.str("");
  progress.Step();  // drawn at once, however soon
  EXPECT_EQ(out.str().rfind("\rtrack: 2 frames", 0), 0u) << out.str();
}

TEST(Progress, QuietWhenNotATerminal) {
  std::ostringstream out;
  {
    Progress progress("track", 3, "frames", out, false);
    EXPECT_FALSE(progress.shown());
    for (int i = 0; i < 3; ++i) progress.Step();
    progress.ClearLine();
    EXPECT_EQ(progress.done(), 3);
    progress.Finish();
  }
  EXPECT_TRUE(out.str().empty()) << out.str();
}

TEST(Progress, FinishIsIdempotentAndNothingDrawnMeansNothingWritten) {
  std::ostringstream out;
  Progress untouched("render", 10, "pairs", out, true);
  untouched.Finish();
  EXPECT_TRUE(out.str().empty()) << out.str();
  Progress progress("render", 10, "pairs", out, true);
  progress.Step();
  progress.Finish();
  const std::string once = out.str();
  progress.Finish();
  progress.Step();  // after Finish: counted, not drawn
  EXPECT_EQ(out.str(), once);
  EXPECT_EQ(progress.done(), 2);
}

}  // namespace
}  // namespace teleop::common
