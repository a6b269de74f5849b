#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/cli/track_run.h"
#include "urdf/hand_model.h"

namespace {

using nlohmann::json;
using teleop::test::CheckLimits;
using teleop::test::PinchClosed;
using teleop::test::PinchOpensWhileHeld;
using teleop::test::PressedBy;
using teleop::test::Track;
using teleop::test::TrackRun;

teleop::urdf::HandModel Bh4() {
  return teleop::urdf::HandModel::FromFile(std::string(TELEOP_SOURCE_DIR) + "/urdf/bh4.urdf",
                                           teleop::urdf::HandModel::DefaultFingers());
}

teleop::urdf::HandModel Allegro() {
  return teleop::urdf::HandModel::FromFile(
      std::string(TELEOP_TEST_DATA_DIR) + "/allegro_hand_right.urdf", {{"thumb", "link_15.0_tip"},
                                                                       {"index", "link_3.0_tip"},
                                                                       {"middle", "link_7.0_tip"},
                                                                       {"ring", "link_11.0_tip"}});
}

const std::string kAllegro = std::string(" --hand ") + TELEOP_TEST_DATA_DIR +
                             "/allegro_hand_right.urdf --config " + TELEOP_TEST_DATA_DIR +
                             "/allegro_config.json";

TEST(TrackBh4, ButtonPressIsPressedByTheIndex) {
  const TrackRun run = Track("bh4_button", "--source synthetic:button-press");
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  ASSERT_EQ(run.lines.size(), 150u);
  EXPECT_TRUE(PressedBy(run, "index")) << run.summary;
  EXPECT_GT(CheckLimits(run, Bh4()), 0u);
  EXPECT_NE(run.summary.find("known calibration"), std::string::npos) << run.summary;
  EXPECT_NE(run.summary.find("button pressed: by index"), std::string::npos) << run.summary;
  EXPECT_FALSE(PinchClosed(run));
}

TEST(TrackBh4, PinchCloses) {
  const TrackRun run = Track("bh4_pinch", "--source synthetic:pinch");
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  EXPECT_TRUE(PinchClosed(run)) << run.summary;
  EXPECT_EQ(PinchOpensWhileHeld(run), std::vector<int>{}) << "frames the pinch opened while held";
  EXPECT_GT(CheckLimits(run, Bh4()), 0u);
}

TEST(TrackAllegro, ButtonPressByConfigurationAlone) {
  const TrackRun run = Track("allegro_button", "--source synthetic:button-press" + kAllegro);
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  EXPECT_TRUE(PressedBy(run, "index")) << run.summary;
  EXPECT_NE(run.summary.find("button pressed: by index"), std::string::npos) << run.summary;
  EXPECT_FALSE(PinchClosed(run)) << run.summary;
  EXPECT_GT(CheckLimits(run, Allegro()), 0u);
  EXPECT_NE(run.summary.find("joint limit violations: 0"), std::string::npos) << run.summary;
}

// robot.home in allegro_config.json starts the thumb where the operator's mapped closure
// (k_i * R_RH * delta r_iH) brings it onto the index: the pinch closes on the Allegro.
TEST(TrackAllegro, PinchCloses) {
  const TrackRun run = Track("allegro_pinch", "--source synthetic:pinch" + kAllegro);
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  ASSERT_EQ(run.lines.size(), 150u);
  double closest = 1e9;
  for (const auto& line : run.lines)
    closest = std::min(closest, line["scene"]["pinch"]["distance_m"].get<double>());
  EXPECT_LT(closest, 0.015) << run.summary;  // the scene's default pinch threshold
  EXPECT_TRUE(PinchClosed(run)) << run.summary;
  EXPECT_NE(run.summary.find("pinch closed: yes"), std::string::npos) << run.summary;
  EXPECT_EQ(PinchOpensWhileHeld(run), std::vector<int>{}) << "frames the pinch opened while held";
  EXPECT_GT(CheckLimits(run, Allegro()), 0u);
  EXPECT_NE(run.summary.find("joint limit violations: 0"), std::string::npos) << run.summary;
  // It starts apart: the closure is the mapping's doing.
  EXPECT_GT(run.lines.front()["scene"]["pinch"]["distance_m"].get<double>(), 0.1) << run.summary;
}

TEST(TrackErrors, BadArgumentsFailCleanly) {
  EXPECT_NE(Track("bad_source", "--source nothing:here").exit_code, 0);
  const TrackRun bad_config =
      Track("bad_config", "--source synthetic:idle --config /nonexistent.json");
  EXPECT_NE(bad_config.exit_code, 0);
  EXPECT_NE(bad_config.summary.find("/nonexistent.json"), std::string::npos) << bad_config.summary;
  const TrackRun bad_robot =
      Track("bad_robot", "--source synthetic:idle --robot foxglove:127.0.0.1:8765/commands");
  EXPECT_NE(bad_robot.exit_code, 0);
  EXPECT_NE(bad_robot.summary.find("foxglove:ws://HOST:PORT/TOPIC"), std::string::npos)
      << bad_robot.summary;
  const std::string config = ::testing::TempDir() + "/bad_robot_output.json";
  std::ofstream(config) << R"({"robot_output":{"joints":["index_proximal","wrist"]}})";
  const TrackRun bad_joint = Track("bad_joint", "--source synthetic:idle --config " + config +
                                                    " --robot rosbridge:ws://127.0.0.1:9/t");
  EXPECT_NE(bad_joint.exit_code, 0);
  EXPECT_NE(bad_joint.summary.find("robot_output.joints[1] 'wrist'"), std::string::npos)
      << bad_joint.summary;
}

}  // namespace

namespace {

// The last line's quality of the grasp scenario's one object.
json LastQuality(const TrackRun& run) {
  if (run.lines.empty() || !run.lines.back()["scene"].contains("quality")) return json();
  return run.lines.back()["scene"]["quality"][0];
}

}  // namespace

// synthetic:grasp closes thumb, index and middle around the ball of bh4_grasp_config.json.
TEST(TrackBh4, GraspReachesForceClosure) {
  const TrackRun run = Track("bh4_grasp", "--source synthetic:grasp --config " TELEOP_TEST_DATA_DIR
                                          "/bh4_grasp_config.json");
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  const json q = LastQuality(run);
  ASSERT_TRUE(q.is_object()) << run.summary;
  EXPECT_TRUE(q["force_closure"].get<bool>()) << q.dump();
  EXPECT_GT(q["epsilon"].get<double>(), 0.05) << q.dump();
  EXPECT_GE(q["contacts"].get<int>(), 3) << q.dump();
  // Open hand at the start: no force closure before the fingers close.
  EXPECT_FALSE(run.lines.front()["scene"]["quality"][0]["force_closure"].get<bool>());
  EXPECT_NE(run.summary.find("force closure: at frame"), std::string::npos) << run.summary;
  EXPECT_GT(CheckLimits(run, Bh4()), 0u);
  EXPECT_NE(run.summary.find("joint limit violations: 0"), std::string::npos) << run.summary;
}

TEST(TrackAllegro, GraspReachesForceClosure) {
  const TrackRun run =
      Track("allegro_grasp",
            "--source synthetic:grasp --hand " TELEOP_TEST_DATA_DIR
            "/allegro_hand_right.urdf --config " TELEOP_TEST_DATA_DIR "/allegro_grasp_config.json");
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  const json q = LastQuality(run);
  ASSERT_TRUE(q.is_object()) << run.summary;
  EXPECT_TRUE(q["force_closure"].get<bool>()) << q.dump();
  EXPECT_GT(q["epsilon"].get<double>(), 0.05) << q.dump();
  EXPECT_NE(run.summary.find("joint limit violations: 0"), std::string::npos) << run.summary;
}

// Without objects nothing grasp-related is computed or printed (button and pinch scenes).
TEST(TrackBh4, NoObjectsNoGraspOutput) {
  const TrackRun run = Track("bh4_grasp_none", "--source synthetic:grasp");
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  ASSERT_FALSE(run.lines.empty());
  EXPECT_FALSE(run.lines.back()["scene"].contains("quality"));
  EXPECT_EQ(run.summary.find("force closure"), std::string::npos) << run.summary;
}

namespace {

TEST(TrackFast, ATapAtNormalSpeedPressesTheButton) {
  // fast-tap: the index presses and comes back in 150 ms (60 fps, 8 ms exposure blur).
  const TrackRun run = Track("bh4_fast_tap", "--source synthetic:fast-tap@640x480");
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  ASSERT_EQ(run.lines.size(), 84u);
  EXPECT_TRUE(PressedBy(run, "index")) << run.summary;
  EXPECT_GT(CheckLimits(run, Bh4()), 0u);
  EXPECT_NE(run.summary.find("joint limit violations: 0"), std::string::npos) << run.summary;
}

TEST(TrackFast, RenderedSkewedTapReplaysWithItsStamps) {
  // render writes each camera's stamps; track reads them back and carries the skew across.
  const std::string dir = ::testing::TempDir() + "render_fast_tap_skew";
  std::filesystem::remove_all(dir);
  const std::string render = std::string(TELEOP_BINARY) +
                             " render --scenario fast-tap --size 640x480 --frames 34 --skew-ms 5 "
                             "--output " +
                             dir + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(render.c_str()), 0);
  const TrackRun run = Track("bh4_fast_tap_skew", "--source images:" + dir);
  std::filesystem::remove_all(dir);
  ASSERT_EQ(run.exit_code, 0) << run.summary;
  ASSERT_EQ(run.lines.size(), 34u);
  const json& line = run.lines[30];
  EXPECT_EQ(line.at("left_stamp_ns").get<int64_t>(), 500'000'000);  // frame 30 at 60 fps
  EXPECT_EQ(line.at("right_stamp_ns").get<int64_t>(), 505'000'000);
  EXPECT_EQ(line.at("stamp_ns").get<int64_t>(), 505'000'000);
  EXPECT_TRUE(PressedBy(run, "index")) << run.summary;
  EXPECT_NE(run.summary.find("detection 100.0%"), std::string::npos) << run.summary;
}

}  // namespace
