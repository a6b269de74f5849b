// The grasp quality on its worker thread is the quality computed in the frame loop, one
// handover later; the frame loop never waits for it.

#include "server/app/grasp_quality_worker.h"

#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "server/app/config.h"
#include "server/app/grasp_monitor.h"
#include "server/app/pipeline.h"
#include "tests/support/grasp_scenario.h"

namespace teleop::server::app {
namespace {

using server::testing::Bh4GraspConfig;
using server::testing::Bh4Urdf;
using server::testing::GraspScenarioTips;
using server::testing::SyntheticStampNs;

TEST(GraspQualityWorker, GivesTheSynchronousQualityOfTheContactsHandedOver) {
  // The poses of the grasp scenario (thumb, index and middle close around the ball of
  // bh4_grasp_config.json), each frame's synchronous quality the pipeline computed.
  auto pipeline = Pipeline::Create(Bh4Urdf(), std::nullopt, LoadConfigFile(Bh4GraspConfig()));
  pipeline->StartInitialization();
  GraspMonitor async(pipeline->collision(), pipeline->model());
  async.SetAsynchronous(true);
  ASSERT_NE(async.worker(), nullptr);
  int closures = 0, compared = 0;
  for (int64_t i = 0; i < 90; ++i) {
    const FrameResult r =
        pipeline->ProcessObservations(i, SyntheticStampNs(i), GraspScenarioTips(i));
    if (i < 40 || i % 3 != 0) continue;
    const GraspState handed = async.Evaluate(r.mapping.scene.geometry, r.mapping.positions);
    EXPECT_EQ(handed.contacts.size(), r.grasp.contacts.size());
    ++compared;
    ASSERT_TRUE(async.worker()->WaitFor(compared, std::chrono::seconds(5)));
    const auto result = async.worker()->Latest();
    ASSERT_TRUE(result.has_value());
    EXPECT_EQ(result->sequence, compared);
    ASSERT_EQ(result->quality.size(), 1u);
    EXPECT_EQ(result->quality[0].force_closure, r.grasp.quality[0].force_closure) << i;
    EXPECT_EQ(result->quality[0].epsilon, r.grasp.quality[0].epsilon) << i;
    EXPECT_GE(result->latency_us, result->compute_us);
    closures += r.grasp.quality[0].force_closure;
  }
  EXPECT_GT(closures, 0);  // the comparison covered force-closure grasps
  // The next state carries that last result: one handover old (or its own, if done already).
  const GraspState next =
      async.Evaluate(pipeline->mapper().last().scene.geometry, pipeline->model().HomePositions());
  EXPECT_LE(next.quality_age, 1);
  async.SetAsynchronous(false);
  EXPECT_EQ(async.worker(), nullptr);
  EXPECT_EQ(
      async.Evaluate(pipeline->mapper().last().scene.geometry, pipeline->model().HomePositions())
          .quality_age,
      0);
}

TEST(GraspQualityWorker, GetsNothingToDoWithoutObjects) {
  // `serve` without objects: no contacts, no handover, the worker never wakes.
  auto pipeline = Pipeline::Create(Bh4Urdf(), std::nullopt, DefaultConfig());
  GraspMonitor async(pipeline->collision(), pipeline->model());
  async.SetAsynchronous(true);
  for (int i = 0; i < 3; ++i) {
    const GraspState state =
        async.Evaluate(pipeline->mapper().last().scene.geometry, pipeline->model().HomePositions());
    EXPECT_FALSE(state.active);
    EXPECT_TRUE(state.contacts.empty());
    EXPECT_EQ(state.us, 0.0);
  }
  EXPECT_FALSE(async.worker()->Latest().has_value());
  EXPECT_FALSE(async.worker()->WaitFor(1, std::chrono::milliseconds(0)));
}

}  // namespace
}  // namespace teleop::server::app
