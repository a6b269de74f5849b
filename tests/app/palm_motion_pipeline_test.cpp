#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "server/app/pipeline.h"
#include "vision/synthetic_world.h"

namespace teleop::server::app {
namespace {

/// The synthetic operator's rest fingertips in the camera frame, all moved by `shift_m`.
std::vector<vision::FingertipObservation> Tips(const Eigen::Vector3d& shift_m) {
  const Eigen::Isometry3d camera_from_palm = vision::SyntheticPalmFromCamera().inverse();
  const std::vector<std::pair<std::string, Eigen::Vector3d>> rest = {
      {"thumb", {0.055, 0.080, -0.012}},
      {"index", {0.110, 0.028, 0.0}},
      {"middle", {0.118, 0.0, 0.002}},
      {"ring", {0.108, -0.028, 0.0}}};
  std::vector<vision::FingertipObservation> tips;
  int edges = 3;
  for (const auto& [name, p] : rest) {
    vision::FingertipObservation o;
    o.finger = name;
    o.edges = edges++;
    o.detected = true;
    const Eigen::Vector3d c = camera_from_palm * p + shift_m;
    o.position_m = {c.x(), c.y(), c.z()};
    tips.push_back(o);
  }
  return tips;
}

class PalmMotionPipeline : public ::testing::Test {
 protected:
  void Build(bool auto_clutch) {
    const TeleopConfig config = ApplyConfigJson(
        DefaultConfig(), {{"palm_motion", {{"auto_clutch", auto_clutch}, {"settle_s", 0.2}}}});
    pipeline_ =
        Pipeline::Create(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf", std::nullopt, config);
    pipeline_->StartInitialization();
    for (int i = 0; i < 16; ++i) rest_ = Next({0, 0, 0});
    ASSERT_TRUE(rest_.mapping.hand.initialized);
  }
  FrameResult Next(const Eigen::Vector3d& shift_m) {
    const FrameResult r =
        pipeline_->ProcessObservations(frame_, frame_ * 33'333'333, Tips(shift_m));
    ++frame_;
    return r;
  }
  std::unique_ptr<Pipeline> pipeline_;
  FrameResult rest_;
  int64_t frame_ = 0;
};

TEST_F(PalmMotionPipeline, WarnsOfAWholeHandShiftInTheStatus) {
  Build(false);
  EXPECT_FALSE(StatusMsg(rest_)["palm_motion"]["moved"]);
  FrameResult r = Next({0.01, 0, 0});  // 10 mm: under the 15 mm threshold
  EXPECT_FALSE(StatusMsg(r)["palm_motion"]["moved"]);
  r = Next({0.02, 0, 0});
  EXPECT_TRUE(StatusMsg(r)["palm_motion"]["moved"]);
  EXPECT_NEAR(StatusMsg(r)["palm_motion"]["shift_m"].get<double>(), 0.02, 1e-9);
  EXPECT_FALSE(StatusMsg(r)["clutch"]);  // a warning only: the robot follows
}

TEST_F(PalmMotionPipeline, AutoClutchHoldsTheRobotThenReanchorsWithoutAJump) {
  Build(true);
  Next({0.01, 0, 0});  // 10 mm a frame (0.3 m/s): under the threshold, followed
  const FrameResult clutched = Next({0.02, 0, 0});  // 20 mm: clutched before this frame maps
  EXPECT_TRUE(StatusMsg(clutched)["clutch"]);
  FrameResult r;
  for (int k = 3; k <= 4; ++k) r = Next({0.01 * k, 0, 0});
  EXPECT_TRUE(StatusMsg(r)["clutch"]);
  EXPECT_TRUE(StatusMsg(r)["palm_motion"]["auto_clutch"]);
  EXPECT_TRUE(
      r.mapping.positions.isApprox(clutched.mapping.positions, 1e-9));  // held, not followed
  // Still at +40 mm: settled after 0.2 s (7 frames), then released and re-anchored there.
  for (int k = 0; k < 10; ++k) r = Next({0.04, 0, 0});
  EXPECT_FALSE(StatusMsg(r)["clutch"]);
  EXPECT_FALSE(StatusMsg(r)["palm_motion"]["moved"]);
  // Nothing jumps: the tip filter still settles after the re-anchor (measured 0.46 mrad).
  EXPECT_LT((r.mapping.positions - clutched.mapping.positions).cwiseAbs().maxCoeff(), 1e-3);
  // The new place is the reference: a press of the index now moves the robot.
  std::vector<vision::FingertipObservation> press = Tips({0.04, 0, 0});
  press[1].position_m[2] += 0.02;
  for (int k = 0; k < 5; ++k)
    r = pipeline_->ProcessObservations(frame_, frame_ * 33'333'333, press), ++frame_;
  EXPECT_FALSE(r.mapping.positions.isApprox(clutched.mapping.positions, 1e-3));
}

TEST(PalmMotionConfig, KeysAreCheckedAndRoundTrip) {
  EXPECT_THROW(ApplyConfigJson(DefaultConfig(), {{"palm_motion", {{"threshold_m", 0.0}}}}),
               std::invalid_argument);
  EXPECT_THROW(ApplyConfigJson(DefaultConfig(), {{"palm_motion", {{"bogus", 1}}}}),
               std::invalid_argument);
  EXPECT_THROW(ApplyConfigJson(DefaultConfig(), {{"palm_motion", {{"auto_clutch", 1}}}}),
               std::invalid_argument);
  const TeleopConfig c = ApplyConfigJson(
      DefaultConfig(), {{"palm_motion", {{"threshold_m", 0.02}, {"settle_s", 1.5}}}});
  EXPECT_EQ(c.palm_motion.threshold_m, 0.02);
  EXPECT_EQ(c.palm_motion.settle_ns, 1'500'000'000);
  const TeleopConfig back = ApplyConfigJson(DefaultConfig(), ConfigToJson(c));
  EXPECT_EQ(back.palm_motion.settle_ns, 1'500'000'000);
  EXPECT_FALSE(back.palm_motion.auto_clutch);
}

}  // namespace
}  // namespace teleop::server::app
