#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "mapping/ik.h"
#include "mapping/teleop_mapper.h"
#include "urdf/hand_model.h"

namespace teleop::mapping {
namespace {

/// tests/data/wrist_hand.urdf: wrist_flex and wrist_dev lie on all three fingers' chains.
class SharedJoints : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = urdf::HandModel::FromFile(
        std::string(TELEOP_TEST_DATA_DIR) + "/wrist_hand.urdf",
        {{"thumb", "thumb_tip"}, {"index", "index_tip"}, {"middle", "middle_tip"}});
    wrist_ = model_.joints()[model_.JointIndex("wrist_flex")].independent_index;
    deviation_ = model_.joints()[model_.JointIndex("wrist_dev")].independent_index;
  }

  Eigen::Vector3d Tip(int finger, const Eigen::VectorXd& q) const {
    return model_.TipInPalm(finger, model_.FullPositions(q));
  }

  urdf::HandModel model_;
  int wrist_ = -1, deviation_ = -1;
};

TEST_F(SharedJoints, FingerLengthStartsAtTheFirstJointTheFingerOwnsAlone) {
  // index_j0 and index_j1 share an origin; then 0.045 m to index_j2 and 0.035 m to the tip.
  EXPECT_NEAR(model_.FingerLength(1), 0.045 + 0.035, 1e-12);
  EXPECT_NEAR(model_.FingerLength(2), 0.05 + 0.035, 1e-12);
  const std::vector<int> owned = model_.OwnedVariables(1);
  EXPECT_EQ(owned.size(), 3u);
  for (int v : owned) EXPECT_TRUE(v != wrist_ && v != deviation_);
  TeleopMapper mapper(model_, MapperOptions{});
  EXPECT_NEAR(mapper.k()[1], 0.08 / 0.075, 1e-12);
}

TEST_F(SharedJoints, SolveHandMovesOneFingerAndKeepsTheOthersTips) {
  HandIk ik(model_);
  EXPECT_TRUE(ik.has_shared_joints());
  Eigen::VectorXd q = model_.HomePositions();
  std::vector<Eigen::Vector3d> targets = {Tip(0, q), Tip(1, q), Tip(2, q)};
  const Eigen::Vector3d still = targets[2];
  targets[1] += Eigen::Vector3d(-0.01, 0.0, -0.03);
  const std::vector<FingerIkResult> results = ik.SolveHand(targets, q);
  for (const auto& r : results) EXPECT_EQ(r.status, IkStatus::kConverged);
  EXPECT_LT((Tip(1, q) - targets[1]).norm(), 1e-4);
  EXPECT_LT((Tip(2, q) - still).norm(), 1e-4);
  EXPECT_LT((Tip(0, q) - targets[0]).norm(), 1e-4);
}

// Targets made by forward kinematics of seeded random poses within the limits are
// reachable; the group solve started from home reaches every one of them (without sampled
// restarts for the group, 10 of these 120 fingertips ended unconverged).
TEST_F(SharedJoints, ColdGroupSolvesReachReachableTargets) {
  HandIk ik(model_);
  std::mt19937 rng(19);
  int unconverged = 0;
  for (int s = 0; s < 40; ++s) {
    Eigen::VectorXd pose = model_.HomePositions();
    for (Eigen::Index v = 0; v < pose.size(); ++v) {
      const urdf::IndependentBounds& b = model_.independent_bounds()[static_cast<size_t>(v)];
      pose[v] = std::uniform_real_distribution<double>(b.lower, b.upper)(rng);
    }
    const std::vector<Eigen::Vector3d> targets = {Tip(0, pose), Tip(1, pose), Tip(2, pose)};
    Eigen::VectorXd q = model_.HomePositions();
    const std::vector<FingerIkResult> results = ik.SolveHand(targets, q);
    for (size_t f = 0; f < results.size(); ++f) {
      unconverged += results[f].status != IkStatus::kConverged;
      EXPECT_NEAR((Tip(static_cast<int>(f), q) - results[f].tip_in_palm).norm(), 0.0, 1e-12);
    }
  }
  EXPECT_EQ(unconverged, 0);
}

TEST_F(SharedJoints, LockedJointsKeepTheirValue) {
  IkOptions options;
  options.locked_variables = {wrist_, deviation_};
  HandIk ik(model_, options);
  EXPECT_FALSE(ik.has_shared_joints());
  Eigen::VectorXd q = model_.HomePositions();
  q[wrist_] = 0.2;
  std::vector<Eigen::Vector3d> targets = {Tip(0, q), Tip(1, q), Tip(2, q)};
  Eigen::VectorXd bent = q;  // a target the index reaches with its own joints
  bent[model_.joints()[model_.JointIndex("index_j1")].independent_index] = 0.5;
  bent[model_.joints()[model_.JointIndex("index_j2")].independent_index] = 0.4;
  targets[1] = Tip(1, bent);
  ik.SolveHand(targets, q);
  EXPECT_EQ(q[wrist_], 0.2);
  EXPECT_EQ(q[deviation_], 0.0);
  EXPECT_LT((Tip(1, q) - targets[1]).norm(), 1e-4);  // the finger's own joints reach it
  Eigen::VectorXd alone = model_.HomePositions();
  ik.SolveFinger(1, targets[1], alone);
  EXPECT_EQ(alone[wrist_], 0.0);
  options.locked_variables = {99};
  EXPECT_THROW(HandIk(model_, options), std::invalid_argument);
}

TEST_F(SharedJoints, MapperMovesTheIndexWhileTheStillMiddleTipStays) {
  MapperOptions o;
  o.filter.enabled = false;
  o.init.frames = 2;
  TeleopMapper mapper(model_, o);
  const std::vector<Eigen::Vector3d> rest = {
      {0.05, 0.05, -0.01}, {0.11, 0.02, 0.0}, {0.12, 0.0, 0.0}};
  int64_t stamp = 0;
  const auto observe = [&](const std::vector<Eigen::Vector3d>& tips) {
    HandObservation obs;
    obs.stamp_ns = stamp;
    stamp += 33'333'333;
    for (const auto& t : tips) obs.tips.push_back({true, t});
    return mapper.Update(obs);
  };
  mapper.StartInitialization();
  for (int i = 0; i < 3; ++i) observe(rest);
  ASSERT_TRUE(mapper.last().hand.initialized);
  const Eigen::Vector3d middle0 = mapper.last().fingers[2].tip_in_palm;
  const Eigen::Vector3d index0 = mapper.last().fingers[1].tip_in_palm;
  double drift = 0.0;
  MapperOutput out;
  for (int i = 1; i <= 25; ++i) {
    std::vector<Eigen::Vector3d> tips = rest;
    tips[1] += Eigen::Vector3d(-0.0004, 0.0, -0.0012) * i;
    out = observe(tips);
    drift = std::max(drift, (out.fingers[2].tip_in_palm - middle0).norm());
    EXPECT_EQ(out.limit_violations, 0);
  }
  EXPECT_GT((out.fingers[1].tip_in_palm - index0).norm(), 0.025);  // the index did move
  EXPECT_LT(drift, 0.001);
}

}  // namespace
}  // namespace teleop::mapping
