#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "urdf/hand_model.h"

namespace teleop::urdf {
namespace {

const std::string kData = TELEOP_TEST_DATA_DIR;

std::vector<FingerSpec> AllegroFingers() {
  return {{"thumb", "link_15.0_tip"}, {"index", "link_3.0_tip"}, {"middle", "link_7.0_tip"},
          {"ring", "link_11.0_tip"}};
}

TEST(HandModelAllegro, LoadsSixteenIndependentJointsInDocumentOrder) {
  const HandModel model =
      HandModel::FromFile(kData + "/allegro_hand_right.urdf", AllegroFingers());
  EXPECT_EQ(model.name(), "allegro_right");
  EXPECT_EQ(model.links()[model.root_link()].name, "base_link");
  ASSERT_EQ(model.independent_joints().size(), 16u);
  for (int i = 0; i < 16; ++i) {
    EXPECT_EQ(model.joints()[model.independent_joints()[i]].name,
              "joint_" + std::to_string(i) + ".0");
  }
  ASSERT_EQ(model.fingers().size(), 4u);
  for (const Finger& finger : model.fingers()) EXPECT_EQ(finger.variables.size(), 4u);
  EXPECT_EQ(model.fingers()[1].variables, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(model.fingers()[0].variables, (std::vector<int>{12, 13, 14, 15}));
  // joint_12.0 has limits 0.263 .. 1.396: home clamps 0 up to 0.263.
  EXPECT_DOUBLE_EQ(model.HomePositions()[12], 0.263);
  const Joint& j0 = model.joints()[model.JointIndex("joint_0.0")];
  EXPECT_DOUBLE_EQ(j0.lower, -0.47);
  EXPECT_DOUBLE_EQ(j0.velocity_limit, 3.14);
  // joint_0.0 origin: xyz (0 0.0435 -0.001542), rpy (-0.0873 0 0): a roll about x only.
  EXPECT_NEAR((j0.parent_from_joint.translation() - Eigen::Vector3d(0, 0.0435, -0.001542)).norm(),
              0.0, 1e-12);
  const Eigen::AngleAxisd roll(j0.parent_from_joint.linear());
  EXPECT_NEAR(roll.angle(), 0.08726646255, 1e-9);
  EXPECT_NEAR(std::abs(roll.axis().x()), 1.0, 1e-9);
  // Index at home: joints 1..3 at 0 are straight along the rolled z; lengths by the URDF:
  // 0.054 (joint_1 -> joint_2) + 0.0384 + 0.0387 (tip) above the 0.0164 link_0 offset.
  const Eigen::Vector3d tip = model.TipInPalm(1, model.FullPositions(model.HomePositions()));
  const double along = 0.0164 + 0.054 + 0.0384 + 0.0387;
  const Eigen::Vector3d expected = Eigen::Vector3d(0, 0.0435, -0.001542) +
                                   along * Eigen::Vector3d(0, std::sin(0.08726646255),
                                                           std::cos(0.08726646255));
  EXPECT_NEAR((tip - expected).norm(), 0.0, 1e-6);
  EXPECT_NEAR(model.FingerLength(1), along, 1e-9);
}

TEST(HandModelRedundant, LoadsThreeFingersWithFourIndependentJointsEach) {
  const HandModel model =
      HandModel::FromFile(kData + "/redundant_hand.urdf", {{"thumb", "thumb_tip"},
                                                           {"index", "index_tip"},
                                                           {"middle", "middle_tip"}});
  ASSERT_EQ(model.fingers().size(), 3u);
  EXPECT_EQ(model.independent_joints().size(), 12u);
  for (const Joint& joint : model.joints()) EXPECT_FALSE(joint.mimic.has_value()) << joint.name;
  for (const Finger& finger : model.fingers()) EXPECT_EQ(finger.variables.size(), 4u);
  EXPECT_NEAR(model.FingerLength(model.FingerIndex("middle")), 0.055 + 0.038 + 0.028, 1e-12);
}

/// j_b mimics j_c (listed before its source) which mimics j_a; then a prismatic and a
/// continuous joint. Links in a chain base -> la -> lb -> lc -> slide -> spin.
const char* kMimicChain = R"(<robot name="mimic_chain">
  <link name="base"/><link name="la"/><link name="lb"/><link name="lc"/>
  <link name="slide"/><link name="spin"/>
  <joint name="j_b" type="revolute">
    <parent link="la"/><child link="lb"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="1" effort="1"/>
    <mimic joint="j_c" multiplier="-1" offset="0.05"/>
  </joint>
  <joint name="j_a" type="revolute">
    <parent link="base"/><child link="la"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/>
  </joint>
  <joint name="j_c" type="revolute">
    <parent link="lb"/><child link="lc"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="1" effort="1"/>
    <mimic joint="j_a" multiplier="2" offset="0.1"/>
  </joint>
  <joint name="j_slide" type="prismatic">
    <parent link="lc"/><child link="slide"/><origin xyz="0.1 0 0"/><axis xyz="2 0 0"/>
    <limit lower="0" upper="0.05" velocity="0.1" effort="10"/>
  </joint>
  <joint name="j_spin" type="continuous">
    <parent link="slide"/><child link="spin"/><axis xyz="1 0 0"/>
  </joint>
</robot>)";

TEST(UrdfMimic, ChainedMimicsFollowTheirRulesInAnyDocumentOrder) {
  const HandModel model = HandModel::FromString(kMimicChain, {{"f", "spin"}});
  ASSERT_EQ(model.independent_joints().size(), 3u);  // j_a, j_slide, j_spin
  EXPECT_EQ(model.joints()[model.independent_joints()[0]].name, "j_a");
  EXPECT_EQ(model.fingers()[0].variables, (std::vector<int>{0, 1, 2}));
  Eigen::VectorXd q(3);
  q << 0.3, 0.02, 1.0;
  const Eigen::VectorXd full = model.FullPositions(q);
  EXPECT_DOUBLE_EQ(full[model.JointIndex("j_c")], 2 * 0.3 + 0.1);
  EXPECT_DOUBLE_EQ(full[model.JointIndex("j_b")], -(2 * 0.3 + 0.1) + 0.05);
  // Angles about z add: a = 0.3, then b = -0.65, then c = 0.7 -> the slide is along 0.35.
  const double a = 0.3, ab = 0.3 - 0.65, abc = ab + 0.7;
  const Eigen::Vector3d expected(0.1 * std::cos(a) + 0.1 * std::cos(ab) + 0.12 * std::cos(abc),
                                 0.1 * std::sin(a) + 0.1 * std::sin(ab) + 0.12 * std::sin(abc),
                                 0.0);
  EXPECT_NEAR((model.TipInPalm(0, full) - expected).norm(), 0.0, 1e-12);
  const Joint& spin = model.joints()[model.JointIndex("j_spin")];
  EXPECT_EQ(spin.type, JointType::kContinuous);
  EXPECT_EQ(spin.upper, std::numeric_limits<double>::infinity());
  EXPECT_EQ(spin.lower, -std::numeric_limits<double>::infinity());
  const Joint& slide = model.joints()[model.JointIndex("j_slide")];
  EXPECT_EQ(slide.type, JointType::kPrismatic);
  EXPECT_NEAR((slide.axis - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-15);  // normalised
  Eigen::VectorXd far(3);
  far << 5, 1, 100;
  const Eigen::VectorXd clamped = model.Clamp(far);
  EXPECT_EQ(clamped[0], 1.0);
  EXPECT_EQ(clamped[1], 0.05);
  EXPECT_EQ(clamped[2], 100.0);
}

TEST(UrdfOrigin, RpyIsFixedAxisRollPitchYaw) {
  // R = Rz(yaw) Ry(pitch) Rx(roll). With roll = yaw = pi/2: Rx sends +y to +z, Rz keeps +z,
  // so the child's +y offset lands on +z. (Rx Rz would send it to -x.)
  const char* xml = R"(<robot name="rpy">
    <link name="a"/><link name="b"/><link name="c"/>
    <joint name="turn" type="fixed"><parent link="a"/><child link="b"/>
      <origin xyz="1 2 3" rpy="1.5707963267948966 0 1.5707963267948966"/></joint>
    <joint name="move" type="prismatic"><parent link="b"/><child link="c"/>
      <axis xyz="0 1 0"/><limit lower="0" upper="1" velocity="1" effort="1"/></joint>
  </robot>)";
  const HandModel model = HandModel::FromString(xml, {{"f", "c"}});
  Eigen::VectorXd q(1);
  q << 0.5;
  const Eigen::Vector3d tip = model.TipInPalm(0, model.FullPositions(q));
  EXPECT_NEAR((tip - Eigen::Vector3d(1, 2, 3.5)).norm(), 0.0, 1e-12);
  const auto poses = model.LinkPosesInRoot(model.FullPositions(q));
  EXPECT_NEAR((poses[model.LinkIndex("c")].translation() - tip).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace teleop::urdf
