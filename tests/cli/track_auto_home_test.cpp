#include <gtest/gtest.h>

#include <string>

#include "tests/cli/track_run.h"
#include "urdf/hand_model.h"

namespace {

using teleop::test::CountAllViolations;
using teleop::test::PinchClosed;
using teleop::test::PressedBy;
using teleop::test::Track;
using teleop::test::TrackRun;

// Third-party hands from the dex-urdf collection, meshes stripped, driven with
// robot.home "auto" and no other tuning than a finger table where the tip names differ.
const std::string kShadow = " --hand " TELEOP_TEST_DATA_DIR
                            "/shadow_hand/shadow_hand_right.urdf --config " TELEOP_TEST_DATA_DIR
                            "/shadow_hand/shadow_config.json";
const std::string kAbility = " --hand " TELEOP_TEST_DATA_DIR
                             "/ability_hand/ability_hand_right.urdf --config " TELEOP_TEST_DATA_DIR
                             "/ability_hand/ability_config.json";

teleop::urdf::HandModel Shadow() {
  return teleop::urdf::HandModel::FromFile(
      TELEOP_TEST_DATA_DIR "/shadow_hand/shadow_hand_right.urdf",
      {{"thumb", "thtip"}, {"index", "fftip"}, {"middle", "mftip"}, {"ring", "rftip"}});
}

teleop::urdf::HandModel Ability() {
  return teleop::urdf::HandModel::FromFile(TELEOP_TEST_DATA_DIR
                                           "/ability_hand/ability_hand_right.urdf",
                                           teleop::urdf::HandModel::DefaultFingers());
}

double ClosestPinch(const TrackRun& run) {
  double closest = 1e9;
  for (const auto& line : run.lines)
    closest = std::min(closest, line["scene"]["pinch"]["distance_m"].get<double>());
  return closest;
}

// The Shadow hand's wrist joints lie on every finger's chain.
TEST(TrackShadowAutoHome, PinchCloses) {
  const TrackRun run = Track("shadow_pinch", "--source synthetic:pinch" + kShadow);
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  ASSERT_EQ(run.lines.size(), 150u);
  EXPECT_GT(run.lines.front()["scene"]["pinch"]["distance_m"].get<double>(), 0.05);
  EXPECT_LT(ClosestPinch(run), 0.015) << run.summary;
  EXPECT_TRUE(PinchClosed(run)) << run.summary;
  EXPECT_EQ(CountAllViolations(run, Shadow()), 0);
  EXPECT_NE(run.summary.find("joint limit violations: 0"), std::string::npos) << run.summary;
}

TEST(TrackShadowAutoHome, ButtonPressed) {
  const TrackRun run = Track("shadow_button", "--source synthetic:button-press" + kShadow);
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  EXPECT_TRUE(PressedBy(run, "index")) << run.summary;
  EXPECT_FALSE(PinchClosed(run)) << run.summary;
  EXPECT_EQ(CountAllViolations(run, Shadow()), 0);
  EXPECT_NE(run.summary.find("joint limit violations: 0"), std::string::npos) << run.summary;
}

// The Ability hand's followers (q2 = 1.0585 q1 + 0.7235) would pass their 2.6586 rad limit
// over the leader's range: the automatic pose and the IK keep them inside.
TEST(TrackAbilityAutoHome, ButtonPressedWithinFollowerLimits) {
  const TrackRun run = Track("ability_button", "--source synthetic:button-press" + kAbility);
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  EXPECT_TRUE(PressedBy(run, "index")) << run.summary;
  EXPECT_EQ(CountAllViolations(run, Ability()), 0);
  EXPECT_NE(run.summary.find("joint limit violations: 0"), std::string::npos) << run.summary;
}

TEST(TrackAbilityAutoHome, PinchStaysWithinFollowerLimits) {
  const TrackRun run = Track("ability_pinch", "--source synthetic:pinch" + kAbility);
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  EXPECT_EQ(CountAllViolations(run, Ability()), 0);
  EXPECT_NE(run.summary.find("joint limit violations: 0"), std::string::npos) << run.summary;
}

}  // namespace
