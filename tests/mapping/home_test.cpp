#include <gtest/gtest.h>

#include <stdexcept>

#include "tests/mapping/mapping_fixture.h"

namespace teleop::mapping {
namespace {

/// MapperOptions::home: the configured robot start pose replaces the URDF home everywhere.
class MapperHome : public MapperFixture {
 protected:
  void SetUp() override {
    MapperFixture::SetUp();
    bent_ = model_.HomePositions();
    for (int v : model_.fingers()[1].variables) bent_[v] = model_.Clamp(bent_)[v] + 0.3;
    bent_ = model_.Clamp(bent_);
    ASSERT_GT((bent_ - model_.HomePositions()).norm(), 0.2);
  }

  Eigen::Vector3d Tip(int finger, const Eigen::VectorXd& q) const {
    return model_.TipInPalm(finger, model_.FullPositions(q));
  }

  Eigen::VectorXd bent_;
};

TEST_F(MapperHome, EmptyHomeIsTheUrdfHome) {
  TeleopMapper mapper(model_, Options());
  EXPECT_EQ(mapper.options().home, model_.HomePositions());
  EXPECT_TRUE(mapper.last().positions.isApprox(model_.HomePositions()));
}

TEST_F(MapperHome, StartsAnchorsAndPlacesTheSceneAtTheConfiguredHome) {
  MapperOptions o = Options();
  o.home = bent_;
  TeleopMapper mapper(model_, o);
  EXPECT_TRUE(mapper.last().positions.isApprox(bent_));
  const MapperOutput init = Initialize(mapper);
  EXPECT_TRUE(init.positions.isApprox(bent_));
  // r_iR(0) is the configured home tip: a human move maps from there.
  const Eigen::Vector3d delta(0.0, 0.0, -0.004);
  MapperOutput out;
  for (int i = 0; i < 30; ++i) out = mapper.Update(Observe(Moved(1, delta)));
  const Eigen::Vector3d expected = Tip(1, bent_) + mapper.k()[1] * delta;
  EXPECT_LT((out.fingers[1].target_in_palm - expected).norm(), 1e-9);
  // The button sits offset_m beyond the configured home index tip, along its flexion there.
  const ButtonGeometry& b = mapper.scene().button();
  const Eigen::Vector3d axis = FlexionDirection(model_, 1, bent_);
  EXPECT_LT((b.top_center_m - (Tip(1, bent_) + o.scene.button.offset_m * axis)).norm(), 1e-12);
  EXPECT_GT((axis - FlexionDirection(model_, 1)).norm(), 1e-3);  // differs from the URDF home's
}

TEST_F(MapperHome, ReinitializationReturnsToTheConfiguredHome) {
  MapperOptions o = Options();
  o.home = bent_;
  TeleopMapper mapper(model_, o);
  Initialize(mapper);
  for (int i = 0; i < 30; ++i) mapper.Update(Observe(Moved(1, {0.0, 0.0, -0.01})));
  ASSERT_GT((mapper.last().positions - bent_).norm(), 0.05);
  MapperOutput out = Initialize(mapper);
  for (int i = 0; i < 60 && out.hand.hold_reason == "returning home after initialization"; ++i)
    out = mapper.Update(Observe(rest_));
  EXPECT_TRUE(out.positions.isApprox(bent_)) << out.positions.transpose();
}

TEST_F(MapperHome, SetHomeMovesTheStartPose) {
  TeleopMapper mapper(model_, Options());
  Initialize(mapper);
  mapper.SetHome(bent_);
  EXPECT_EQ(mapper.options().home, bent_);
  MapperOutput prev = mapper.last();
  MapperOutput out = mapper.Update(Observe(rest_));
  EXPECT_EQ(out.hand.hold_reason, "returning home after initialization");
  for (int i = 0; i < 60 && !out.hand.hold_reason.empty(); ++i) {
    EXPECT_LE(StepRatio(prev, out), 1.0 + 1e-9);  // velocity-limited, no jump
    prev = out;
    out = mapper.Update(Observe(rest_));
  }
  EXPECT_TRUE(out.positions.isApprox(bent_));
  EXPECT_LT((mapper.scene().button().top_center_m - Tip(1, bent_)).norm(), 0.01);
}

TEST_F(MapperHome, BadHomeIsRefused) {
  MapperOptions o = Options();
  o.home = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(TeleopMapper(model_, o), std::invalid_argument);
  o.home = model_.HomePositions();
  const int v = model_.fingers()[1].variables.back();
  o.home[v] = model_.joints()[model_.independent_joints()[v]].upper + 0.1;
  try {
    TeleopMapper mapper(model_, o);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(model_.joints()[model_.independent_joints()[v]].name),
              std::string::npos)
        << e.what();
  }
  TeleopMapper mapper(model_, Options());
  EXPECT_THROW(mapper.SetHome(o.home), std::invalid_argument);
  EXPECT_EQ(mapper.options().home, model_.HomePositions());
}

}  // namespace
}  // namespace teleop::mapping
