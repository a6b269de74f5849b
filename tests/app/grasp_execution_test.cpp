// Playing a saved grasp: the trajectory player, the pre-grasp, and the pipeline's execution
// under the joint limits and the e-stop, re-anchored after it ends or is cancelled.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "mapping/safety.h"
#include "mapping/trajectory_player.h"
#include "server/app/config.h"
#include "server/app/grasp_library.h"
#include "server/app/grasp_trajectory.h"
#include "server/app/pipeline.h"
#include "tests/support/grasp_scenario.h"

namespace teleop::server::app {
namespace {

using nlohmann::json;

using server::testing::Bh4GraspConfig;
using server::testing::Bh4Urdf;
using server::testing::GraspScenarioTips;

constexpr int64_t kFrameNs = static_cast<int64_t>(1e9 / vision::kSyntheticFps);

TEST(TrajectoryPlayer, PlaysSmoothStepsFromTheStartThroughEveryPoint) {
  mapping::JointTrajectory t;
  t.positions = {Eigen::Vector2d(1.0, -1.0), Eigen::Vector2d(1.0, 1.0)};
  t.times_s = {2.0, 3.0};
  const mapping::TrajectoryPlayer player(t, Eigen::Vector2d(0.0, 0.0));
  EXPECT_EQ(player.Sample(-1.0), Eigen::Vector2d(0.0, 0.0));
  EXPECT_TRUE(player.Sample(1.0).isApprox(Eigen::Vector2d(0.5, -0.5)));  // 3u^2-2u^3 at 1/2
  // u = 1/4: 3/16 - 2/64 = 0.15625 of the way.
  EXPECT_NEAR(player.Sample(0.5)[0], 0.15625, 1e-12);
  EXPECT_EQ(player.Sample(2.0), Eigen::Vector2d(1.0, -1.0));
  EXPECT_NEAR(player.Sample(2.5)[1], 0.0, 1e-12);
  EXPECT_EQ(player.Sample(9.0), Eigen::Vector2d(1.0, 1.0));
  EXPECT_FALSE(player.Done(2.9));
  EXPECT_TRUE(player.Done(3.0));
  // 1.5 x 2 rad / 1 rad/s = 3 s for the slowest joint.
  EXPECT_DOUBLE_EQ(mapping::SegmentDuration(Eigen::Vector2d(0, 0), Eigen::Vector2d(2, 1),
                                            Eigen::Vector2d(1, 10), 0.2),
                   3.0);

  mapping::JointTrajectory bad = t;
  bad.times_s = {2.0, 2.0};
  EXPECT_THROW(mapping::TrajectoryPlayer(bad, Eigen::Vector2d(0, 0)), std::invalid_argument);
  bad.times_s = {2.0};
  EXPECT_THROW(mapping::TrajectoryPlayer(bad, Eigen::Vector2d(0, 0)), std::invalid_argument);
  EXPECT_THROW(mapping::TrajectoryPlayer(t, Eigen::Vector3d(0, 0, 0)), std::invalid_argument);
  bad = t;
  bad.positions[0][0] = NAN;
  EXPECT_THROW(mapping::TrajectoryPlayer(bad, Eigen::Vector2d(0, 0)), std::invalid_argument);
  EXPECT_THROW(mapping::TrajectoryPlayer({}, Eigen::Vector2d(0, 0)), std::invalid_argument);
}

/// One grasp record made once from the grasp scenario; each test plays it on a pipeline
/// whose operator holds the hand open and still (the scenario's opening frames).
class GraspExecution : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto pipeline = Pipeline::Create(Bh4Urdf(), std::nullopt, LoadConfigFile(Bh4GraspConfig()));
    pipeline->StartInitialization();
    FrameResult held;
    for (int64_t i = 0; i < 90; ++i)  // closed by frame 75, then held
      held = pipeline->ProcessObservations(i, i * kFrameNs, GraspScenarioTips(i));
    GraspSnapshot s;
    s.name = "ball";
    s.model = &pipeline->model();
    s.positions = held.mapping.positions;
    s.geometry = held.mapping.scene.geometry;
    s.state = held.grasp;
    s.k = json::object();
    record_ = new json(MakeGraspRecord(s));
  }
  static void TearDownTestSuite() {
    delete record_;
    record_ = nullptr;
  }

  void SetUp() override {
    pipeline_ = Pipeline::Create(Bh4Urdf(), std::nullopt, DefaultConfig());
    pipeline_->StartInitialization();
    for (int i = 0; i < 30; ++i) Step();  // initialized (15 frames), then home
    ASSERT_TRUE(last_.mapping.hand.initialized);
    const mapping::TeleopMapper& mapper = pipeline_->mapper();
    limits_ = mapping::JointLimiter(pipeline_->model(), mapper.options().safety).velocity_limits();
    planned_ = MakeGraspTrajectory(*record_, pipeline_->model(), mapper.options().ik, limits_,
                                   last_.mapping.positions);
    grasp_ = RecordPositions(*record_, pipeline_->model());
  }

  /// One more frame of the operator's open, still hand (the scenario's still phase).
  const FrameResult& Step() {
    last_ = pipeline_->ProcessObservations(frame_, frame_ * kFrameNs, GraspScenarioTips(0));
    ++frame_;
    return last_;
  }
  /// The largest joint step of `next` from `previous` as a fraction of its velocity limit.
  double StepOverLimit(const Eigen::VectorXd& previous, const Eigen::VectorXd& next) const {
    return ((next - previous).cwiseAbs().array() / (limits_.array() * kFrameNs * 1e-9)).maxCoeff();
  }
  /// The largest fingertip motion between two poses (m).
  double TipMotion(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const {
    const urdf::HandModel& m = pipeline_->model();
    double motion = 0.0;
    for (size_t f = 0; f < m.fingers().size(); ++f)
      motion = std::max(motion, (m.TipInPalm(static_cast<int>(f), m.FullPositions(a)) -
                                 m.TipInPalm(static_cast<int>(f), m.FullPositions(b)))
                                    .norm());
    return motion;
  }

  static json* record_;
  std::unique_ptr<Pipeline> pipeline_;
  FrameResult last_;
  int64_t frame_ = 0;
  Eigen::VectorXd limits_, grasp_;
  GraspTrajectory planned_;
};

json* GraspExecution::record_ = nullptr;

TEST_F(GraspExecution, ThePreGraspOpensEachFingerAlongItsContactNormals) {
  ASSERT_EQ(planned_.trajectory.positions.size(), 2u);
  EXPECT_TRUE(planned_.trajectory.positions[1].isApprox(grasp_));
  const urdf::HandModel& m = pipeline_->model();
  const Eigen::VectorXd pre = m.FullPositions(planned_.trajectory.positions[0]);
  const Eigen::VectorXd held = m.FullPositions(grasp_);
  const json object = (*record_)["object"]["pose"]["position_m"];
  const Eigen::Vector3d centre(object[0], object[1], object[2]);
  // Each finger on the ball moves away from its centre, by at most the 2 cm opening (less
  // where the IK cannot reach the opened target), at least one by most of it.
  std::string gains;
  double most = 0.0;
  for (const char* finger : {"thumb", "index", "middle"}) {
    const int f = m.FingerIndex(finger);
    const double gained =
        (m.TipInPalm(f, pre) - centre).norm() - (m.TipInPalm(f, held) - centre).norm();
    gains += std::string(finger) + " " + std::to_string(gained * 1e3) + " mm; ";
    EXPECT_GT(gained, 0.002) << gains;
    EXPECT_LT(gained, kPreGraspOpenM + 1e-3) << gains;
    most = std::max(most, gained);
  }
  EXPECT_GT(most, 0.015) << gains;
  const int ring = m.FingerIndex("ring");  // not in contact: as in the grasp
  EXPECT_LT((m.TipInPalm(ring, pre) - m.TipInPalm(ring, held)).norm(), 1e-9);
  const json msg = JointTrajectoryJson(planned_, "palm");
  ASSERT_EQ(msg["points"].size(), 2u);
  EXPECT_EQ(msg["joint_names"].size(), static_cast<size_t>(grasp_.size()));
  const double t1 = msg["points"][1]["time_from_start"]["sec"].get<double>() +
                    msg["points"][1]["time_from_start"]["nanosec"].get<double>() * 1e-9;
  EXPECT_NEAR(t1, planned_.trajectory.times_s[1], 1e-9);
}

TEST_F(GraspExecution, PlaysToTheGraspUnderTheLimitsThenReanchorsWithoutAJump) {
  pipeline_->PlayTrajectory(planned_.trajectory);
  const int frames =
      static_cast<int>(std::ceil(planned_.trajectory.times_s[1] * vision::kSyntheticFps)) + 30;
  Eigen::VectorXd previous = last_.mapping.positions;
  int played = 0;
  const mapping::JointLimiter limiter(pipeline_->model(), pipeline_->mapper().options().safety);
  while (pipeline_->mapper().playing() && played < frames) {
    Step();
    ++played;
    EXPECT_LE(StepOverLimit(previous, last_.mapping.positions), 1.0 + 1e-9) << played;
    EXPECT_TRUE((last_.mapping.positions.array() >= limiter.lower().array() - 1e-12).all());
    EXPECT_TRUE((last_.mapping.positions.array() <= limiter.upper().array() + 1e-12).all());
    EXPECT_EQ(last_.mapping.limit_violations, 0);
    previous = last_.mapping.positions;
  }
  EXPECT_FALSE(pipeline_->mapper().playing()) << "still playing after " << played << " frames";
  EXPECT_GE(played, static_cast<int>(planned_.trajectory.times_s[1] * vision::kSyntheticFps) - 1);
  EXPECT_LT((last_.mapping.positions - grasp_).cwiseAbs().maxCoeff(), 1e-9);
  // The operator's hand is open and still: re-anchored, the robot stays at the grasp (the
  // open hand's own mapping would take it back home, centimetres away).
  for (int i = 0; i < 10; ++i) Step();
  EXPECT_LT(TipMotion(last_.mapping.positions, grasp_), 0.0005);
  EXPECT_GT(TipMotion(planned_.trajectory.positions[0], grasp_), 0.015);
}

TEST_F(GraspExecution, EStopFreezesAndEndsItAndCancelHoldsWhereItIs) {
  pipeline_->PlayTrajectory(planned_.trajectory);
  for (int i = 0; i < 10; ++i) Step();
  EXPECT_TRUE(last_.mapping.hand.playing);
  EXPECT_EQ(StatusMsg(last_)["playing"], true);
  pipeline_->EStop();
  const Eigen::VectorXd frozen = Step().mapping.positions;
  for (int i = 0; i < 10; ++i) EXPECT_EQ(Step().mapping.positions, frozen);
  EXPECT_FALSE(pipeline_->mapper().playing());
  pipeline_->Resume();
  for (int i = 0; i < 10; ++i) Step();
  EXPECT_LT(TipMotion(last_.mapping.positions, frozen), 0.0005);  // re-anchored: no jump

  pipeline_->PlayTrajectory(planned_.trajectory);
  for (int i = 0; i < 12; ++i) Step();
  const Eigen::VectorXd cancelled_at = last_.mapping.positions;
  EXPECT_GT(TipMotion(cancelled_at, frozen), 0.002);  // it moved
  pipeline_->CancelTrajectory();
  EXPECT_FALSE(pipeline_->mapper().playing());
  for (int i = 0; i < 10; ++i) Step();
  EXPECT_FALSE(last_.mapping.hand.playing);
  EXPECT_LT(TipMotion(last_.mapping.positions, cancelled_at), 0.0005);
}

TEST_F(GraspExecution, RefusesBadTrajectoriesAndAnUninitializedHand) {
  mapping::JointTrajectory wrong = planned_.trajectory;
  wrong.positions[0] = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(pipeline_->PlayTrajectory(wrong), std::invalid_argument);
  EXPECT_FALSE(pipeline_->mapper().playing());
  auto fresh = Pipeline::Create(Bh4Urdf(), std::nullopt, DefaultConfig());
  EXPECT_THROW(fresh->PlayTrajectory(planned_.trajectory), std::invalid_argument);
  json lacking = *record_;
  lacking["joint_state"]["name"][0] = "no_such_joint";
  EXPECT_THROW(MakeGraspTrajectory(lacking, pipeline_->model(), {}, limits_, grasp_),
               std::invalid_argument);
}

}  // namespace
}  // namespace teleop::server::app
