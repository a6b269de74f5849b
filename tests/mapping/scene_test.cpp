#include <gtest/gtest.h>

#include "mapping/scene.h"
#include "tests/mapping/mapping_fixture.h"

namespace teleop::mapping {
namespace {

using SceneBh4 = MapperFixture;

std::vector<Eigen::Vector3d> HomeTips(const urdf::HandModel& model) {
  const Eigen::VectorXd full = model.FullPositions(model.HomePositions());
  std::vector<Eigen::Vector3d> tips;
  for (size_t i = 0; i < model.fingers().size(); ++i) tips.push_back(model.TipInPalm(static_cast<int>(i), full));
  return tips;
}

TEST_F(SceneBh4, ButtonSitsJustUnderTheHomeIndexTip) {
  Scene scene(model_, {});
  const auto tips = HomeTips(model_);
  const ButtonGeometry& b = scene.button();
  EXPECT_NEAR((b.top_center_m - tips[1]).norm(), 0.005, 1e-12);
  // BH4 flexion curls toward the palm side (-z of the palm frame).
  EXPECT_LT(b.push_axis.z(), -0.99);
  const SceneState state = scene.Evaluate(tips);
  EXPECT_FALSE(state.button.pressed);
  EXPECT_DOUBLE_EQ(state.button.depression_m, 0.0);
}

TEST_F(SceneBh4, IndexPushingPastTheThresholdPressesIt) {
  Scene scene(model_, {});
  auto tips = HomeTips(model_);
  const Eigen::Vector3d top = scene.button().top_center_m, axis = scene.button().push_axis;
  tips[1] = top + 0.004 * axis;
  SceneState s = scene.Evaluate(tips);
  EXPECT_FALSE(s.button.pressed);
  EXPECT_EQ(s.button.by, "index");  // touching, not yet pressed
  EXPECT_NEAR(s.button.depression_m, 0.004, 1e-12);
  tips[1] = top + 0.006 * axis;
  s = scene.Evaluate(tips);
  EXPECT_TRUE(s.button.pressed);
  EXPECT_EQ(s.button.by, "index");
  tips[1] = top + 0.020 * axis;  // the spring stops at its travel
  EXPECT_NEAR(scene.Evaluate(tips).button.depression_m, 0.008, 1e-12);
  // Beside the button: nothing.
  tips[1] = top + 0.006 * axis + Eigen::Vector3d(0, 0.03, 0);
  EXPECT_FALSE(scene.Evaluate(tips).button.pressed);
}

TEST_F(SceneBh4, PinchClosesBelowTheThreshold) {
  Scene scene(model_, {});
  auto tips = HomeTips(model_);
  SceneState s = scene.Evaluate(tips);
  EXPECT_FALSE(s.pinch.closed);
  EXPECT_NEAR(s.pinch.distance_m, (tips[0] - tips[1]).norm(), 1e-12);
  tips[0] = tips[1] + Eigen::Vector3d(0, 0, -0.012);
  s = scene.Evaluate(tips);
  EXPECT_TRUE(s.pinch.closed);
  EXPECT_NEAR(s.pinch.distance_m, 0.012, 1e-12);
}

TEST_F(SceneBh4, ConfiguredButtonAndBadOptions) {
  SceneOptions o;
  o.button.top_center_m = Eigen::Vector3d(0.1, 0.0, -0.05);
  o.button.push_axis = Eigen::Vector3d(0, 0, -2);
  Scene scene(model_, o);
  EXPECT_TRUE(scene.button().push_axis.isApprox(Eigen::Vector3d(0, 0, -1)));
  EXPECT_TRUE(scene.button().top_center_m.isApprox(Eigen::Vector3d(0.1, 0.0, -0.05)));
  o.button.finger = "pinky";
  EXPECT_THROW(Scene(model_, o), std::invalid_argument);
  o = {};
  o.button.threshold_m = 0.01;  // beyond the travel
  EXPECT_THROW(Scene(model_, o), std::invalid_argument);
  o = {};
  o.pinch.finger_b = "nope";
  EXPECT_THROW(Scene(model_, o), std::invalid_argument);
}


TEST_F(SceneBh4, EveryStateCarriesTheGeometryItWasEvaluatedAgainst) {
  Eigen::VectorXd bent = model_.HomePositions();
  for (int v : model_.fingers()[1].variables) bent[v] += 0.3;
  bent = model_.Clamp(bent);
  const Scene scene(model_, {}, bent);
  const SceneGeometry& g = *scene.geometry();
  EXPECT_EQ(g.home, bent);
  ASSERT_EQ(g.home_joint_names.size(), model_.independent_joints().size());
  EXPECT_EQ(g.home_joint_names[0], model_.joints()[model_.independent_joints()[0]].name);
  EXPECT_EQ(g.button.placed_for, "index");
  const Eigen::Vector3d tip = model_.TipInPalm(1, model_.FullPositions(bent));
  EXPECT_NEAR((g.button.top_center_m - tip).norm(), 0.005, 1e-12);
  EXPECT_EQ(g.pinch_finger_a, "thumb");
  EXPECT_EQ(g.pinch_finger_b, "index");
  EXPECT_DOUBLE_EQ(g.pinch_threshold_m, 0.015);
  EXPECT_EQ(scene.Evaluate(HomeTips(model_)).geometry, scene.geometry());
  SceneOptions o;
  o.button.top_center_m = Eigen::Vector3d(0.1, 0.0, -0.05);
  EXPECT_TRUE(Scene(model_, o).geometry()->button.placed_for.empty());
}

}  // namespace
}  // namespace teleop::mapping
