#include <gtest/gtest.h>

#include <random>

#include "mapping/palm_frame.h"
#include "tests/mapping/mapping_fixture.h"

namespace teleop::mapping {
namespace {

using MappingTeleop = MapperFixture;

TEST_F(MappingTeleop, HoldsHomeUntilInitialized) {
  TeleopMapper mapper(model_, Options());
  const MapperOutput out = mapper.Update(Observe(Moved(1, {0, 0, -0.02})));
  EXPECT_TRUE(out.positions.isApprox(model_.HomePositions()));
  EXPECT_FALSE(out.hand.initialized);
  EXPECT_EQ(out.hand.hold_reason, "not initialized");
}

TEST_F(MappingTeleop, InitializationReportsProgressThenSucceeds) {
  TeleopMapper mapper(model_, Options());
  mapper.StartInitialization();
  MapperOutput out = mapper.Update(Observe(rest_));
  EXPECT_TRUE(out.hand.initializing);
  EXPECT_NEAR(out.hand.init_progress, 1.0 / 15, 1e-9);
  for (int i = 1; i < 15; ++i) out = mapper.Update(Observe(rest_));
  EXPECT_TRUE(out.hand.initialized);
  EXPECT_FALSE(out.hand.initializing);
  EXPECT_TRUE(out.hand.hold_reason.empty());
  for (const auto& f : out.fingers) EXPECT_EQ(f.state, FingerState::kTracked) << f.name;
}

TEST_F(MappingTeleop, InitializationRefusalIsReported) {
  TeleopMapper mapper(model_, Options());
  mapper.StartInitialization();
  const MapperOutput out = mapper.Update(Observe(rest_, {true, true, false, true}));
  EXPECT_FALSE(out.hand.initialized);
  EXPECT_EQ(out.hand.init_refusal, "finger missing: middle");
  EXPECT_NE(out.hand.hold_reason.find("finger missing: middle"), std::string::npos);
}

TEST_F(MappingTeleop, DefaultKIsRobotOverHumanLength) {
  TeleopMapper mapper(model_, Options());
  const auto k = mapper.k();
  EXPECT_NEAR(k[0], model_.FingerLength(0) / 0.060, 1e-12);
  EXPECT_NEAR(k[1], model_.FingerLength(1) / 0.075, 1e-12);
  EXPECT_NEAR(k[2], model_.FingerLength(2) / 0.080, 1e-12);
  EXPECT_NEAR(k[3], model_.FingerLength(3) / 0.075, 1e-12);
}

TEST_F(MappingTeleop, MapsDisplacementScaledByKAndRotated) {
  MapperOptions o = Options();
  o.robot_from_human = RotationFromRpy(0, 0, 0.3);
  TeleopMapper mapper(model_, o);
  Initialize(mapper);
  const Eigen::Vector3d home_tip = model_.TipInPalm(1, model_.FullPositions(model_.HomePositions()));
  // A reachable robot target (FK of a bent index), turned back into a human displacement.
  Eigen::VectorXd bent = model_.HomePositions();
  for (int v : model_.fingers()[1].variables) bent[v] += 0.25;
  const Eigen::Vector3d reachable = model_.TipInPalm(1, model_.FullPositions(bent));
  const Eigen::Vector3d delta = o.robot_from_human.transpose() * (reachable - home_tip) / mapper.k()[1];
  MapperOutput out;
  for (int i = 0; i < 30; ++i) out = mapper.Update(Observe(Moved(1, delta)));
  const Eigen::Vector3d expected = home_tip + mapper.k()[1] * o.robot_from_human * delta;
  EXPECT_LT((out.fingers[1].target_in_palm - expected).norm(), 1e-12);
  EXPECT_LT((out.fingers[1].tip_in_palm - expected).norm(), 1e-4);
  EXPECT_EQ(out.fingers[1].state, FingerState::kTracked);
}

TEST_F(MappingTeleop, UnreachableTargetIsClampedAndFlagged) {
  TeleopMapper mapper(model_, Options());
  Initialize(mapper);
  MapperOutput out;
  for (int i = 0; i < 30; ++i) out = mapper.Update(Observe(Moved(1, {0.05, 0, 0})));  // beyond a straight finger
  EXPECT_EQ(out.fingers[1].state, FingerState::kOutOfWorkspace);
  EXPECT_TRUE(out.fingers[1].out_of_workspace);
  EXPECT_GT(out.fingers[1].clamp_distance_m, 0.05);
  EXPECT_TRUE(WithinLimits(out));
}

TEST_F(MappingTeleop, LimitsHoldUnderWildInput) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  std::bernoulli_distribution seen(0.8);
  TeleopMapper mapper(model_, Options());
  MapperOutput prev = Initialize(mapper);
  for (int i = 0; i < 300; ++i) {
    std::vector<Eigen::Vector3d> tips = rest_;
    for (auto& t : tips) t += Eigen::Vector3d(u(rng), u(rng), u(rng));
    const MapperOutput out = mapper.Update(Observe(tips, {seen(rng), seen(rng), seen(rng), seen(rng)}));
    ASSERT_TRUE(WithinLimits(out)) << "frame " << i;
    ASSERT_LE(StepRatio(prev, out), 1.0 + 1e-9) << "frame " << i;
    ASSERT_TRUE(out.positions.allFinite());
    prev = out;
  }
}

TEST_F(MappingTeleop, EditingKWhileRunningDoesNotJump) {
  TeleopMapper mapper(model_, Options());
  Initialize(mapper);
  MapperOutput before;
  for (int i = 0; i < 30; ++i) before = mapper.Update(Observe(Moved(1, {0, 0, -0.01})));
  mapper.SetK(1, 3.0);
  const MapperOutput after = mapper.Update(Observe(Moved(1, {0, 0, -0.01})));
  EXPECT_LT((after.positions - before.positions).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_DOUBLE_EQ(after.fingers[1].k, 3.0);
  // Further motion now uses the new ratio from the re-anchored point.
  MapperOutput out;
  for (int i = 0; i < 30; ++i) out = mapper.Update(Observe(Moved(1, {0, 0, -0.012})));
  const Eigen::Vector3d expected = before.fingers[1].tip_in_palm + 3.0 * Eigen::Vector3d(0, 0, -0.002);
  EXPECT_LT((out.fingers[1].target_in_palm - expected).norm(), 1e-9);
  EXPECT_THROW(mapper.SetK(1, 0.0), std::invalid_argument);
  EXPECT_THROW(mapper.SetK(9, 1.0), std::invalid_argument);
}

TEST_F(MappingTeleop, RejectsBadOptions) {
  MapperOptions o = Options();
  o.fingers = {{0.06, -1.0}};
  EXPECT_THROW(TeleopMapper(model_, o), std::invalid_argument);
  o = Options();
  o.robot_from_human = Eigen::Matrix3d::Identity() * 2.0;
  EXPECT_THROW(TeleopMapper(model_, o), std::invalid_argument);
  o = Options();
  o.safety.max_dt_s = 0;
  EXPECT_THROW(TeleopMapper(model_, o), std::invalid_argument);
}

TEST(MappingPalmFrame, RpyRoundTripsAndBoardFrameFacesTheCamera) {
  const Eigen::Matrix3d r = RotationFromRpy(0.1, -0.4, 2.0);
  const Eigen::Vector3d rpy = RpyFromRotation(r);
  EXPECT_TRUE(RotationFromRpy(rpy[0], rpy[1], rpy[2]).isApprox(r, 1e-12));
  Eigen::Isometry3d camera_from_board = Eigen::Isometry3d::Identity();
  camera_from_board.translation() = Eigen::Vector3d(0, 0, 0.5);  // board facing the camera
  const Eigen::Isometry3d palm_from_camera = PalmFromBoardPose(camera_from_board);
  // The camera centre is in front of the board: +z of the palm frame.
  EXPECT_NEAR((palm_from_camera * Eigen::Vector3d::Zero()).z(), 0.5, 1e-12);
  EXPECT_THROW(CheckRotation(Eigen::Matrix3d::Zero(), "R"), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::mapping
