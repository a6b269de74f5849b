#include <gtest/gtest.h>

#include "mapping/safety.h"
#include "tests/mapping/mapping_fixture.h"

namespace teleop::mapping {
namespace {

using SafetyMapper = MapperFixture;

TEST_F(SafetyMapper, LimiterBoundsStepAndPosition) {
  SafetyOptions o;
  JointLimiter limiter(model_, o);
  const Eigen::VectorXd home = model_.HomePositions();
  const Eigen::VectorXd far = Eigen::VectorXd::Constant(home.size(), 10.0);
  const Eigen::VectorXd step = limiter.Step(home, far, 0.01);
  for (Eigen::Index i = 0; i < home.size(); ++i) {
    EXPECT_NEAR(step[i] - home[i], limiter.velocity_limits()[i] * 0.01, 1e-12);
  }
  // dt is capped at max_dt_s; positions stay within limits.
  Eigen::VectorXd q = home;
  for (int i = 0; i < 100; ++i) q = limiter.Step(q, far, 5.0);
  for (Eigen::Index i = 0; i < q.size(); ++i) EXPECT_DOUBLE_EQ(q[i], limiter.upper()[i]);
  const Eigen::VectorXd capped = limiter.Step(home, far, 5.0);
  EXPECT_NEAR(capped[1] - home[1], limiter.velocity_limits()[1] * o.max_dt_s, 1e-12);
  EXPECT_TRUE(limiter.Step(home, far, -1.0).isApprox(home));
  o.velocity_scale = 0;
  EXPECT_THROW(JointLimiter(model_, o), std::invalid_argument);
}

TEST_F(SafetyMapper, LostFingerHoldsThenIsReportedLostAndReturnsWithoutJump) {
  TeleopMapper mapper(model_, Options());
  Initialize(mapper);
  MapperOutput held;
  for (int i = 0; i < 30; ++i) held = mapper.Update(Observe(Moved(1, {0, 0, -0.01})));
  MapperOutput out;
  for (int i = 0; i < 10; ++i) {  // 0.33 s unseen: held
    out = mapper.Update(Observe(Moved(1, {0, 0, -0.03}), {true, false, true, true}));
    EXPECT_EQ(out.fingers[1].state, FingerState::kHeld);
  }
  EXPECT_TRUE(out.positions.isApprox(held.positions, 1e-9));
  for (int i = 0; i < 10; ++i) out = mapper.Update(Observe(Moved(1, {0, 0, -0.03}), {true, false, true, true}));
  EXPECT_EQ(out.fingers[1].state, FingerState::kLost);
  EXPECT_EQ(out.fingers[0].state, FingerState::kTracked);
  EXPECT_TRUE(out.positions.isApprox(held.positions, 1e-9));
  // Back 20 mm away from where it was lost: re-anchored, no jump.
  const MapperOutput back = mapper.Update(Observe(Moved(1, {0, 0, -0.03})));
  EXPECT_EQ(back.fingers[1].state, FingerState::kTracked);
  EXPECT_LT((back.positions - held.positions).cwiseAbs().maxCoeff(), 1e-6);
}

TEST_F(SafetyMapper, NoFrameFor100MsHoldsTheHandAndSaysWhy) {
  TeleopMapper mapper(model_, Options());
  Initialize(mapper);
  const MapperOutput last = mapper.Update(Observe(rest_));
  MapperOutput tick = mapper.Tick(last.stamp_ns + 50000000);
  EXPECT_FALSE(tick.hand.stale);
  tick = mapper.Tick(last.stamp_ns + 150000000);
  EXPECT_TRUE(tick.hand.stale);
  EXPECT_EQ(tick.hand.hold_reason, "no frame for more than 100 ms");
  EXPECT_TRUE(tick.positions.isApprox(last.positions));
  for (const auto& f : tick.fingers) EXPECT_NE(f.state, FingerState::kTracked);
  // Frames return with the hand elsewhere: re-anchored, no jump.
  frame_ += 5;
  const MapperOutput back = mapper.Update(Observe(Moved(1, {0, 0, -0.02})));
  EXPECT_FALSE(back.hand.stale);
  EXPECT_LT((back.positions - last.positions).cwiseAbs().maxCoeff(), 1e-6);
}

TEST_F(SafetyMapper, EStopFreezesUntilResumeThenNoJump) {
  TeleopMapper mapper(model_, Options());
  Initialize(mapper);
  const MapperOutput before = mapper.Update(Observe(rest_));
  mapper.EStop();
  MapperOutput out;
  for (int i = 0; i < 20; ++i) {
    out = mapper.Update(Observe(Moved(1, {0, 0, -0.001 * i})));
    EXPECT_TRUE(out.positions.isApprox(before.positions));
    EXPECT_TRUE(out.hand.estop);
    EXPECT_EQ(out.hand.hold_reason, "e-stop");
  }
  mapper.Resume();
  const MapperOutput resumed = mapper.Update(Observe(Moved(1, {0, 0, -0.02})));
  EXPECT_FALSE(resumed.hand.estop);
  EXPECT_LT((resumed.positions - before.positions).cwiseAbs().maxCoeff(), 1e-6);
  // Then it follows again, relative to the resume pose.
  for (int i = 0; i < 20; ++i) out = mapper.Update(Observe(Moved(1, {0, 0, -0.025})));
  EXPECT_GT((out.fingers[1].tip_in_palm - resumed.fingers[1].tip_in_palm).norm(), 0.005);
}

TEST_F(SafetyMapper, ClutchPausesAndResumesFromTheNewPose) {
  TeleopMapper mapper(model_, Options());
  Initialize(mapper);
  const MapperOutput before = mapper.Update(Observe(rest_));
  mapper.SetClutch(true);
  MapperOutput out;
  for (int i = 0; i < 15; ++i) out = mapper.Update(Observe(Moved(1, {0, 0, -0.0015 * i})));
  EXPECT_TRUE(out.hand.clutch);
  EXPECT_TRUE(out.positions.isApprox(before.positions));
  mapper.SetClutch(false);
  const MapperOutput released = mapper.Update(Observe(Moved(1, {0, 0, -0.021})));
  EXPECT_LT((released.positions - before.positions).cwiseAbs().maxCoeff(), 1e-6);
  for (int i = 0; i < 20; ++i) out = mapper.Update(Observe(Moved(1, {0, 0, -0.031})));
  const Eigen::Vector3d expected = before.fingers[1].tip_in_palm + mapper.k()[1] * Eigen::Vector3d(0, 0, -0.010);
  EXPECT_LT((out.fingers[1].target_in_palm - expected).norm(), 1e-9);
}

TEST_F(SafetyMapper, ReinitializationRampsHomeWithBoundedSteps) {
  TeleopMapper mapper(model_, Options());
  Initialize(mapper);
  MapperOutput prev;
  for (int i = 0; i < 30; ++i) prev = mapper.Update(Observe(Moved(1, {0, 0, -0.03})));
  ASSERT_GT((prev.positions - model_.HomePositions()).cwiseAbs().maxCoeff(), 0.3);
  mapper.StartInitialization();
  for (int i = 0; i < 60; ++i) {
    const MapperOutput out = mapper.Update(Observe(Moved(1, {0, 0, -0.03})));
    ASSERT_LE(StepRatio(prev, out), 1.0 + 1e-9) << "frame " << i;
    prev = out;
  }
  EXPECT_TRUE(prev.hand.initialized);
  EXPECT_TRUE(prev.hand.hold_reason.empty()) << prev.hand.hold_reason;
  EXPECT_LT((prev.fingers[1].tip_in_palm - prev.fingers[1].target_in_palm).norm(), 1e-4);
}

}  // namespace
}  // namespace teleop::mapping
