#include <gtest/gtest.h>

#include <stdexcept>

#include "mapping/ik.h"
#include "tests/mapping/mapping_fixture.h"

namespace teleop::mapping {
namespace {

/// safety.workspace_tolerance_m: a clamped target is flagged only beyond the tolerance.
class WorkspaceTolerance : public MapperFixture {
 protected:
  static constexpr int kIndex = 1;

  void SetUp() override {
    MapperFixture::SetUp();
    home_tip_ = model_.TipInPalm(kIndex, model_.FullPositions(model_.HomePositions()));
    // The reach boundary in front of the index: the IK's nearest reachable point to a far
    // target. Every point between it and the far target has the same nearest point.
    HandIk ik(model_);
    Eigen::VectorXd q = model_.HomePositions();
    const Eigen::Vector3d far = home_tip_ + Eigen::Vector3d(0.2, 0.0, 0.0);
    const FingerIkResult r = ik.SolveFinger(kIndex, far, q);
    ASSERT_EQ(r.status, IkStatus::kClamped);
    boundary_ = r.tip_in_palm;
    outward_ = (far - boundary_).normalized();
  }

  /// Drives the index target to `target` (robot palm frame) and holds it for 60 frames.
  MapperOutput Reach(TeleopMapper& mapper, const Eigen::Vector3d& target) {
    Initialize(mapper);
    const double k = mapper.k()[kIndex];  // R_RH = identity: human delta = robot delta / k
    MapperOutput out;
    for (int i = 0; i < 60; ++i)
      out = mapper.Update(Observe(Moved(kIndex, (target - home_tip_) / k)));
    return out;
  }

  Eigen::Vector3d home_tip_, boundary_, outward_;
};

TEST_F(WorkspaceTolerance, JustBeyondReachWithinToleranceIsNotFlagged) {
  MapperOptions o = Options();
  o.safety.workspace_tolerance_m = 0.002;
  TeleopMapper mapper(model_, o);
  const MapperOutput out = Reach(mapper, boundary_ + 0.001 * outward_);
  const FingerStatus& f = out.fingers[kIndex];
  EXPECT_FALSE(f.out_of_workspace);
  EXPECT_EQ(f.state, FingerState::kTracked);
  EXPECT_EQ(f.clamp_distance_m, 0.0);
  EXPECT_NEAR((f.tip_in_palm - f.target_in_palm).norm(), 0.001, 3e-4);  // really 1 mm short
  EXPECT_TRUE(WithinLimits(out));
}

TEST_F(WorkspaceTolerance, ZeroToleranceFlagsTheSameTarget) {
  MapperOptions o = Options();
  o.safety.workspace_tolerance_m = 0.0;
  TeleopMapper mapper(model_, o);
  const MapperOutput out = Reach(mapper, boundary_ + 0.001 * outward_);
  EXPECT_TRUE(out.fingers[kIndex].out_of_workspace);
  EXPECT_EQ(out.fingers[kIndex].state, FingerState::kOutOfWorkspace);
}

TEST_F(WorkspaceTolerance, BeyondToleranceIsFlaggedAtTheNearestReachablePoint) {
  MapperOptions o = Options();
  o.safety.workspace_tolerance_m = 0.002;
  TeleopMapper mapper(model_, o);
  const MapperOutput out = Reach(mapper, boundary_ + 0.012 * outward_);
  const FingerStatus& f = out.fingers[kIndex];
  EXPECT_TRUE(f.out_of_workspace);
  EXPECT_EQ(f.state, FingerState::kOutOfWorkspace);
  EXPECT_NEAR(f.clamp_distance_m, 0.012, 5e-4);
  EXPECT_LT((f.tip_in_palm - boundary_).norm(), 5e-4) << f.tip_in_palm.transpose();
  // The other fingers did not move and are not flagged.
  for (int i = 0; i < 4; ++i) {
    if (i == kIndex) continue;
    EXPECT_FALSE(out.fingers[i].out_of_workspace) << out.fingers[i].name;
  }
  EXPECT_TRUE(WithinLimits(out));
}

TEST_F(WorkspaceTolerance, NegativeToleranceIsRefused) {
  MapperOptions o = Options();
  o.safety.workspace_tolerance_m = -0.001;
  try {
    TeleopMapper mapper(model_, o);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "safety.workspace_tolerance_m must be >= 0");
  }
  TeleopMapper mapper(model_, Options());
  SafetyOptions bad;
  bad.workspace_tolerance_m = -1e-6;
  EXPECT_THROW(mapper.SetSafetyOptions(bad), std::invalid_argument);
  EXPECT_DOUBLE_EQ(mapper.options().safety.workspace_tolerance_m, 0.002);  // unchanged
}

}  // namespace
}  // namespace teleop::mapping
