#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "urdf/hand_model.h"

namespace teleop::urdf {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// Two revolute joints about z (0.3 m and 0.2 m links) in the x-y plane, then a tip link.
const char* kPlanarArm = R"(<?xml version="1.0"?>
<robot name="planar">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" velocity="4" effort="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="lower"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" velocity="5" effort="1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="lower"/><child link="tip"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
</robot>)";

HandModel Planar() { return HandModel::FromString(kPlanarArm, {{"arm", "tip"}}); }

Eigen::VectorXd Vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) v[i++] = x;
  return v;
}

TEST(UrdfPlanarFk, LoadsStructureInDocumentOrder) {
  const HandModel model = Planar();
  EXPECT_EQ(model.name(), "planar");
  ASSERT_EQ(model.links().size(), 4u);
  ASSERT_EQ(model.joints().size(), 3u);
  EXPECT_EQ(model.links()[model.root_link()].name, "base");
  EXPECT_EQ(model.JointIndex("elbow"), 1);
  EXPECT_EQ(model.LinkIndex("nope"), -1);
  ASSERT_EQ(model.independent_joints(), (std::vector<int>{0, 1}));
  const Joint& elbow = model.joints()[1];
  EXPECT_EQ(elbow.type, JointType::kRevolute);
  EXPECT_DOUBLE_EQ(elbow.lower, -2.5);
  EXPECT_DOUBLE_EQ(elbow.upper, 2.5);
  EXPECT_DOUBLE_EQ(elbow.velocity_limit, 5.0);
  EXPECT_EQ(elbow.independent_index, 1);
  EXPECT_EQ(model.joints()[2].independent_index, -1);
  EXPECT_EQ(model.links()[model.LinkIndex("lower")].parent_joint, 1);
  ASSERT_EQ(model.fingers().size(), 1u);
  EXPECT_EQ(model.fingers()[0].chain, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(model.fingers()[0].variables, (std::vector<int>{0, 1}));
  EXPECT_EQ(model.FingerIndex("arm"), 0);
}

TEST(UrdfPlanarFk, TipMatchesHandComputedPositions) {
  const HandModel model = Planar();
  const double cases[][2] = {{0, 0}, {kPi / 2, 0}, {kPi / 2, -kPi / 2}, {0.3, 0.7}, {-1.1, 2.0}};
  for (const auto& q : cases) {
    const Eigen::Vector3d expected(0.3 * std::cos(q[0]) + 0.2 * std::cos(q[0] + q[1]),
                                   0.3 * std::sin(q[0]) + 0.2 * std::sin(q[0] + q[1]), 0.0);
    const Eigen::VectorXd full = model.FullPositions(Vec({q[0], q[1]}));
    const Eigen::Vector3d tip = model.TipInPalm(0, full);
    EXPECT_NEAR((tip - expected).norm(), 0.0, 1e-12) << q[0] << " " << q[1];
    const auto poses = model.LinkPosesInRoot(full);
    EXPECT_NEAR((poses[model.LinkIndex("tip")].translation() - expected).norm(), 0.0, 1e-12);
  }
  // At (pi/2, -pi/2) by hand: upper points along +y, lower along +x: tip (0.2, 0.3, 0).
  const Eigen::Vector3d tip = model.TipInPalm(0, model.FullPositions(Vec({kPi / 2, -kPi / 2})));
  EXPECT_NEAR(tip.x(), 0.2, 1e-12);
  EXPECT_NEAR(tip.y(), 0.3, 1e-12);
}

TEST(UrdfPlanarFk, HomeClampAndLength) {
  const HandModel model = Planar();
  EXPECT_EQ(model.HomePositions(), Vec({0, 0}));
  EXPECT_EQ(model.Clamp(Vec({3, -3})), Vec({2, -2.5}));
  EXPECT_NEAR(model.FingerLength(0), 0.5, 1e-12);
  EXPECT_THROW(model.FullPositions(Vec({1})), std::invalid_argument);
  EXPECT_THROW(model.TipInPalm(0, Vec({1, 2})), std::invalid_argument);
  EXPECT_THROW(model.TipInPalm(3, Vec({1, 2, 0})), std::out_of_range);
}

}  // namespace
}  // namespace teleop::urdf
