#include "mapping/pinch_assist.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "mapping/palm_frame.h"
#include "mapping/teleop_mapper.h"
#include "urdf/hand_model.h"

namespace teleop::mapping {
namespace {

urdf::HandModel Bh4() {
  return urdf::HandModel::FromFile(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf",
                                   urdf::HandModel::DefaultFingers());
}

urdf::HandModel Ability() {
  return urdf::HandModel::FromFile(
      std::string(TELEOP_TEST_DATA_DIR) + "/ability_hand/ability_hand_right.urdf",
      urdf::HandModel::DefaultFingers());
}

TEST(PinchAssist, ClosureIsLinearBetweenStartAndClosedGap) {
  EXPECT_DOUBLE_EQ(PinchAssist::Closure(0.08, 0.08, 0.02), 0.0);
  EXPECT_DOUBLE_EQ(PinchAssist::Closure(0.08, 0.05, 0.02), 0.5);
  EXPECT_DOUBLE_EQ(PinchAssist::Closure(0.08, 0.02, 0.02), 1.0);
  EXPECT_DOUBLE_EQ(PinchAssist::Closure(0.08, 0.01, 0.02), 1.0);   // closer than closed
  EXPECT_DOUBLE_EQ(PinchAssist::Closure(0.08, 0.10, 0.02), 0.0);   // opening
  EXPECT_DOUBLE_EQ(PinchAssist::Closure(0.022, 0.01, 0.02), 0.0);  // started closed
}

TEST(PinchAssist, RefusesBadFingersAndGap) {
  const urdf::HandModel model = Bh4();
  EXPECT_THROW(PinchAssist(model, 0, 0, {}, 0.02), std::invalid_argument);
  EXPECT_THROW(PinchAssist(model, 0, 9, {}, 0.02), std::invalid_argument);
  EXPECT_THROW(PinchAssist(model, 0, 1, {}, -0.01), std::invalid_argument);
}

// The Ability's index has one joint (its tip follows a curve); its thumb two. The meeting
// point found from a point between them lies on both workspaces: each finger, solved alone
// by a fresh solver, reaches it within 1 mm (checked by forward kinematics).
TEST(PinchAssist, MeetingPointIsReachedByBothFingers) {
  const urdf::HandModel model = Ability();
  PinchAssist assist(model, 0, 1, {}, 0.02);
  const Eigen::VectorXd home = model.HomePositions();
  const Eigen::VectorXd full = model.FullPositions(home);
  const Eigen::Vector3d between = 0.5 * (model.TipInPalm(0, full) + model.TipInPalm(1, full));
  const Eigen::Vector3d meet = assist.MeetingPoint(between, home);
  HandIk ik(model);
  for (int finger : {0, 1}) {
    Eigen::VectorXd q = home;
    ik.SolveFinger(finger, meet, q);
    EXPECT_LT((model.TipInPalm(finger, model.FullPositions(q)) - meet).norm(), 0.001) << finger;
  }
}

// A closed human pinch brings both mapped targets to the meeting point; an open one leaves
// them where the mapping put them.
TEST(PinchAssist, ClosedPinchMovesBothTargetsToOnePoint) {
  const urdf::HandModel model = Ability();
  PinchAssist assist(model, 0, 1, {}, 0.02);
  const Eigen::VectorXd home = model.HomePositions();
  const Eigen::Vector3d start_a(0.055, 0.080, -0.012), start_b(0.110, 0.028, 0.0);
  const Eigen::Vector3d ta(0.0, 0.1, 0.07), tb(0.0, 0.03, 0.17);
  Eigen::Vector3d a = ta, b = tb;
  EXPECT_DOUBLE_EQ(assist.Apply(start_a, start_b, start_a, start_b, home, a, b), 0.0);
  EXPECT_EQ(a, ta);
  EXPECT_EQ(b, tb);
  const Eigen::Vector3d mid = 0.5 * (start_a + start_b);
  const Eigen::Vector3d half_gap = 0.01 * (start_a - start_b).normalized();
  EXPECT_NEAR(assist.Apply(start_a, start_b, mid + half_gap, mid - half_gap, home, a, b), 1.0,
              1e-9);
  EXPECT_LT((a - b).norm(), 1e-9);
}

// robot.home "auto" without scene.button.push_axis: the button is pushed along the mapped
// press, R_RH (0, 0, -1), also after a scene change; without "auto" along the index's
// flexion at home (here not that direction).
TEST(MapperAutoHomeButton, PushedAlongTheMappedPress) {
  const urdf::HandModel model = Bh4();
  MapperOptions o;
  o.robot_from_human = RotationFromRpy(0.0, 0.4, 0.2);
  const Eigen::Vector3d mapped = o.robot_from_human * Eigen::Vector3d(0.0, 0.0, -1.0);
  o.auto_home = true;
  TeleopMapper mapper(model, o);
  EXPECT_LT((mapper.scene().button().push_axis - mapped).norm(), 1e-12);
  SceneOptions wider = o.scene;
  wider.button.half_width_m = 0.02;
  mapper.SetSceneOptions(wider);
  EXPECT_LT((mapper.scene().button().push_axis - mapped).norm(), 1e-12);
  EXPECT_FALSE(mapper.options().scene.button.push_axis.has_value());  // the option stays unset
  o.auto_home = false;
  const TeleopMapper fixed(model, o);
  EXPECT_GT((fixed.scene().button().push_axis - mapped).norm(), 0.1);
}

// R_RH read off the model: identity for the BH4 (its palm frame has the human axes) and
// the rotation the Allegro's README configuration gives by hand, rpy [0, -pi/2, 0].
TEST(RobotFromHumanOf, MatchesTheHandsKnownPalmAxes) {
  const urdf::HandModel bh4 = Bh4();
  EXPECT_LT((RobotFromHumanOf(bh4, bh4.HomePositions()) - Eigen::Matrix3d::Identity()).norm(),
            1e-6);
  const urdf::HandModel allegro = urdf::HandModel::FromFile(
      std::string(TELEOP_TEST_DATA_DIR) + "/allegro_hand_right.urdf", {{"thumb", "link_15.0_tip"},
                                                                       {"index", "link_3.0_tip"},
                                                                       {"middle", "link_7.0_tip"},
                                                                       {"ring", "link_11.0_tip"}});
  EXPECT_LT(
      (RobotFromHumanOf(allegro, allegro.HomePositions()) - RotationFromRpy(0.0, -M_PI / 2, 0.0))
          .norm(),
      1e-3);
}

}  // namespace
}  // namespace teleop::mapping
