#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "tests/cli/track_run.h"
#include "urdf/hand_model.h"

namespace {

using teleop::test::CountAllViolations;
using teleop::test::PinchClosed;
using teleop::test::PinchOpensWhileHeld;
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

// Closest pinch while the hand follows the operator (not while it initializes or returns
// to the chosen pose: the straight joint path home can pass the tips close by).
double ClosestPinch(const TrackRun& run) {
  double closest = 1e9;
  for (const auto& line : run.lines) {
    if (!line["status"]["hold_reason"].is_null()) continue;
    closest = std::min(closest, line["scene"]["pinch"]["distance_m"].get<double>());
  }
  return closest;
}

// A pinch run that starts open, closes under the 15 mm threshold, stays closed while the
// operator holds the pinch and keeps every joint (followers included) inside its limits.
void ExpectPinchClosesWithinLimits(const TrackRun& run, const teleop::urdf::HandModel& hand) {
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  ASSERT_EQ(run.lines.size(), 150u);
  EXPECT_GT(run.lines.front()["scene"]["pinch"]["distance_m"].get<double>(), 0.05);
  EXPECT_LT(ClosestPinch(run), 0.015) << run.summary;
  EXPECT_TRUE(PinchClosed(run)) << run.summary;
  EXPECT_EQ(PinchOpensWhileHeld(run), std::vector<int>{}) << "frames the pinch opened while held";
  EXPECT_EQ(CountAllViolations(run, hand), 0);
  EXPECT_NE(run.summary.find("joint limit violations: 0"), std::string::npos) << run.summary;
}

// A button-press run in which the index presses the button and every joint (followers
// included) stays inside its limits.
void ExpectIndexPressesWithinLimits(const TrackRun& run, const teleop::urdf::HandModel& hand) {
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  EXPECT_TRUE(PressedBy(run, "index")) << run.summary;
  EXPECT_EQ(CountAllViolations(run, hand), 0);
  EXPECT_NE(run.summary.find("joint limit violations: 0"), std::string::npos) << run.summary;
}

// The Shadow hand's wrist joints lie on every finger's chain.
TEST(TrackShadowAutoHome, PinchCloses) {
  ExpectPinchClosesWithinLimits(Track("shadow_pinch", "--source synthetic:pinch" + kShadow),
                                Shadow());
}

TEST(TrackShadowAutoHome, ButtonPressed) {
  const TrackRun run = Track("shadow_button", "--source synthetic:button-press" + kShadow);
  ExpectIndexPressesWithinLimits(run, Shadow());
  EXPECT_FALSE(PinchClosed(run)) << run.summary;
}

// The Ability hand's followers (q2 = 1.0585 q1 + 0.7235) would pass their 2.6586 rad limit
// over the leader's range: the automatic pose and the IK keep them inside.
TEST(TrackAbilityAutoHome, ButtonPressedWithinFollowerLimits) {
  ExpectIndexPressesWithinLimits(
      Track("ability_button", "--source synthetic:button-press" + kAbility), Ability());
}

// The Ability's index has one joint: the pinch assist draws the closing targets to a point
// the index curve and the thumb both reach. Its meeting point once slid, while the operator
// held the pinch, to one where the thumb stops at its rotator's limit 32 mm away: the
// robot's pinch sprang open (7.7 -> 47.8 mm in one frame) and stayed open.
TEST(TrackAbilityAutoHome, PinchClosesWithinFollowerLimits) {
  ExpectPinchClosesWithinLimits(Track("ability_pinch", "--source synthetic:pinch" + kAbility),
                                Ability());
}

// The Inspire hand (one-joint fingers with followers, 0.5 rad/s joints) configured as
// `hand check` says: its suggested R_RH, and robot.home "auto". The start pose must leave the
// index extended enough to press along the mapped press (+x of its palm) yet close enough to
// the thumb for the velocity limits to close the pinch while the operator's stays closed.
const std::string kInspire = " --hand " TELEOP_TEST_DATA_DIR
                             "/inspire_hand/inspire_hand_right.urdf --config " TELEOP_TEST_DATA_DIR
                             "/inspire_hand/inspire_config.json";

teleop::urdf::HandModel Inspire() {
  return teleop::urdf::HandModel::FromFile(TELEOP_TEST_DATA_DIR
                                           "/inspire_hand/inspire_hand_right.urdf",
                                           teleop::urdf::HandModel::DefaultFingers());
}

TEST(TrackInspireAutoHome, PinchClosesWithinLimits) {
  ExpectPinchClosesWithinLimits(Track("inspire_pinch", "--source synthetic:pinch" + kInspire),
                                Inspire());
}

TEST(TrackInspireAutoHome, ButtonPressedWithinLimits) {
  const TrackRun run = Track("inspire_button", "--source synthetic:button-press" + kInspire);
  ExpectIndexPressesWithinLimits(run, Inspire());
  EXPECT_FALSE(PinchClosed(run)) << run.summary;
}

// The Allegro with "auto" and no scene.button.push_axis: the button is pushed along the
// mapped press, R_RH (-z of H), so the press it is placed for is the one the operator makes.
const std::string kAllegroAuto =
    " --hand " TELEOP_TEST_DATA_DIR "/allegro_hand_right.urdf --config " TELEOP_TEST_DATA_DIR
    "/allegro_auto_config.json";

teleop::urdf::HandModel Allegro() {
  return teleop::urdf::HandModel::FromFile(TELEOP_TEST_DATA_DIR "/allegro_hand_right.urdf",
                                           {{"thumb", "link_15.0_tip"},
                                            {"index", "link_3.0_tip"},
                                            {"middle", "link_7.0_tip"},
                                            {"ring", "link_11.0_tip"}});
}

TEST(TrackAllegroAutoHome, ButtonPressedWithoutPushAxis) {
  const TrackRun run = Track("allegro_button", "--source synthetic:button-press" + kAllegroAuto);
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  EXPECT_TRUE(PressedBy(run, "index")) << run.summary;
  EXPECT_FALSE(PinchClosed(run)) << run.summary;
  EXPECT_EQ(CountAllViolations(run, Allegro()), 0);
}

TEST(TrackAllegroAutoHome, PinchCloses) {
  const TrackRun run = Track("allegro_pinch", "--source synthetic:pinch" + kAllegroAuto);
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  EXPECT_LT(ClosestPinch(run), 0.015) << run.summary;
  EXPECT_EQ(CountAllViolations(run, Allegro()), 0);
}

// The BH4 itself with "auto" (no other configuration).
TEST(TrackBh4AutoHome, PinchClosesAndButtonPressed) {
  const std::string config = ::testing::TempDir() + "bh4_auto.json";
  std::FILE* f = std::fopen(config.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("{\"robot\": {\"home\": \"auto\"}}", f);
  std::fclose(f);
  const TrackRun pinch = Track("bh4_auto_pinch", "--source synthetic:pinch --config " + config);
  ASSERT_EQ(pinch.exit_code, 0) << pinch.summary;
  EXPECT_LT(ClosestPinch(pinch), 0.015) << pinch.summary;
  const TrackRun press =
      Track("bh4_auto_button", "--source synthetic:button-press --config " + config);
  ASSERT_EQ(press.exit_code, 0) << press.summary;
  EXPECT_TRUE(PressedBy(press, "index")) << press.summary;
  const teleop::urdf::HandModel bh4 = teleop::urdf::HandModel::FromFile(
      TELEOP_SOURCE_DIR "/urdf/bh4.urdf", teleop::urdf::HandModel::DefaultFingers());
  EXPECT_EQ(CountAllViolations(pinch, bh4) + CountAllViolations(press, bh4), 0);
  std::remove(config.c_str());
}

}  // namespace
