#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "mapping/ik.h"
#include "mapping/teleop_mapper.h"
#include "urdf/hand_model.h"

namespace teleop::mapping {
namespace {

/// tests/data/mimic_hand.urdf: index_j2 = 1.5 index_j1, limits [0, 1.2] and 1 rad/s, while
/// index_j1 alone allows [0, 1.5] and 2 rad/s: the follower binds at index_j1 = 0.8.
class MimicLimits : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = urdf::HandModel::FromFile(std::string(TELEOP_TEST_DATA_DIR) + "/mimic_hand.urdf",
                                       {{"thumb", "thumb_tip"}, {"index", "index_tip"}});
    leader_ = model_.joints()[model_.JointIndex("index_j1")].independent_index;
    ASSERT_GE(leader_, 0);
  }

  /// The index tip of the planar chain for leader angle a, worked out by hand:
  /// base (0.03, 0), link 0.05 at angle a, link 0.04 at angle a + 1.5 a.
  static Eigen::Vector3d IndexTip(double a) {
    return {0.03 + 0.05 * std::cos(a) + 0.04 * std::cos(2.5 * a),
            0.05 * std::sin(a) + 0.04 * std::sin(2.5 * a), 0.0};
  }

  double Follower(const Eigen::VectorXd& q) const {
    return model_.FullPositions(q)[model_.JointIndex("index_j2")];
  }

  urdf::HandModel model_;
  int leader_ = -1;
};

TEST_F(MimicLimits, LeaderBoundsIncludeTheFollowersPositionAndVelocityLimits) {
  const urdf::IndependentBounds& b = model_.independent_bounds()[leader_];
  EXPECT_DOUBLE_EQ(b.lower, 0.0);
  EXPECT_NEAR(b.upper, 1.2 / 1.5, 1e-12);
  EXPECT_EQ(b.upper_by, "index_j2");
  EXPECT_NEAR(b.velocity_limit, 1.0 / 1.5, 1e-12);
  EXPECT_EQ(b.velocity_by, "index_j2");
  Eigen::VectorXd q = Eigen::VectorXd::Zero(2);
  q[leader_] = 1.4;
  EXPECT_NEAR(model_.Clamp(q)[leader_], 0.8, 1e-12);
}

TEST_F(MimicLimits, IkStopsTheLeaderWhereTheFollowerReachesItsLimit) {
  HandIk ik(model_);
  Eigen::VectorXd q = model_.HomePositions();
  // Reaching this target needs index_j1 = 1.3, i.e. index_j2 = 1.95 > 1.2.
  const FingerIkResult r = ik.SolveFinger(1, IndexTip(1.3), q);
  EXPECT_EQ(r.status, IkStatus::kClamped);
  EXPECT_NEAR(q[leader_], 0.8, 1e-6);
  EXPECT_LE(Follower(q), 1.2 + 1e-12);
  EXPECT_NEAR(Follower(q), 1.2, 1.5e-6);
  EXPECT_LT((r.tip_in_palm - IndexTip(0.8)).norm(), 1e-6);
  EXPECT_EQ(model_.CountLimitViolations(q, Eigen::VectorXd()), 0);
}

TEST_F(MimicLimits, CountsFollowerPositionAndVelocityViolations) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(2);
  q[leader_] = 1.0;  // follower at 1.5 > 1.2; the leader itself is inside [0, 1.5]
  EXPECT_EQ(model_.CountLimitViolations(q, Eigen::VectorXd()), 1);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(2);
  v[leader_] = 0.8;  // follower at 1.2 rad/s > 1 rad/s; the leader's 2 rad/s is not exceeded
  q[leader_] = 0.5;
  EXPECT_EQ(model_.CountLimitViolations(q, v), 1);
  v[leader_] = 0.6;
  EXPECT_EQ(model_.CountLimitViolations(q, v), 0);
  EXPECT_THROW(model_.CountLimitViolations(q, Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

TEST_F(MimicLimits, HomeThatPushesAFollowerOutIsRefusedNamingIt) {
  MapperOptions o;
  o.home = Eigen::VectorXd::Zero(2);
  o.home[leader_] = 1.0;
  try {
    TeleopMapper mapper(model_, o);
    FAIL() << "home accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("index_j2"), std::string::npos) << e.what();
  }
  TeleopMapper mapper(model_, MapperOptions{});
  EXPECT_THROW(mapper.SetHome(o.home), std::invalid_argument);
}

TEST_F(MimicLimits, MapperKeepsTheFollowerWithinItsVelocityLimit) {
  MapperOptions o;
  o.filter.enabled = false;
  o.init.frames = 2;
  TeleopMapper mapper(model_, o);
  const Eigen::Vector3d thumb(0.05, 0.06, 0.0), index(0.1, 0.0, 0.0);
  constexpr int64_t kPeriodNs = 20'000'000;
  int64_t stamp = 0;
  const auto observe = [&](const Eigen::Vector3d& index_tip) {
    HandObservation obs;
    obs.stamp_ns = stamp;
    stamp += kPeriodNs;
    obs.tips = {{true, thumb}, {true, index_tip}};
    return mapper.Update(obs);
  };
  mapper.StartInitialization();
  for (int i = 0; i < 4; ++i) observe(index);
  ASSERT_TRUE(mapper.last().hand.initialized);
  double previous = Follower(mapper.last().positions);
  double fastest = 0.0;
  int violations = 0;
  for (int i = 0; i < 20; ++i) {
    const MapperOutput out = observe(index + Eigen::Vector3d(-0.03, 0.06, 0.0));
    const double follower = Follower(out.positions);
    fastest = std::max(fastest, std::abs(follower - previous) / (kPeriodNs * 1e-9));
    previous = follower;
    violations += out.limit_violations;
  }
  EXPECT_EQ(violations, 0);
  EXPECT_LE(fastest, 1.0 + 1e-9);
  EXPECT_GT(fastest, 0.9);  // it moved as fast as allowed, not slower
  EXPECT_LE(previous, 1.2 + 1e-12);
}

}  // namespace
}  // namespace teleop::mapping
